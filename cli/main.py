"""The ``mintet`` command: thin click commands that parse, call one function, print.

Every failure is one line on stderr and a non-zero exit: 2 for bad input or
usage, 1 for an invalid tetrahedralization (``verify``), 130 on Ctrl-C.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import click

from mintet.errors import InputError, NotConvexError

if TYPE_CHECKING:
    import numpy as np

    from mintet.problem import Problem

EXIT_INVALID = 1
EXIT_INPUT = 2


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="mintet")
def cli() -> None:
    """Minimum tetrahedralizations of convex polyhedra (exact geometry, GA, Ray islands)."""


@dataclass(frozen=True)
class _Input:
    """The problem a command works on and, after ``--hull`` dropped points, how it maps to the input."""

    problem: Problem
    points: np.ndarray | None = None  # the input's points (only when corners is set)
    corners: np.ndarray | None = None  # the input's indices of problem.points, or None when they are the input

    def mapping(self) -> dict:
        """result_dict's and read_result_file's keywords: results hold the input's points and indices."""
        return {} if self.corners is None else {"corners": self.corners, "points": self.points}


def _note(text: str) -> None:
    click.echo(f"mintet: note: {text}", err=True)


def _load(points_path: str, hull: bool = False) -> _Input:
    """Read POINTS (saying what was merged); with ``hull`` keep only the corners of their hull."""
    from mintet.formats import load
    from mintet.problem import prepare

    pf = load(points_path)
    if pf.note:
        _note(f"{points_path}: {pf.note}")
    if not hull:
        try:
            return _Input(prepare(pf.points))
        except NotConvexError as exc:
            raise NotConvexError(f"{exc}; --hull takes the corners of their hull instead") from None
    from mintet.corners import hull_corners

    P = pf.points
    corners = hull_corners(P)
    if len(corners) == len(P):
        return _Input(prepare(P))
    dropped = len(P) - len(corners)
    _note(f"--hull: dropped {dropped} of {len(P)} points (inside the hull or on it without being a corner); "
          f"the result keeps the input's points and indices")
    return _Input(prepare(P[corners]), P, corners)


_HULL = click.option("--hull", is_flag=True,
                     help="take the corners of the points' hull (drop points inside it); indices stay the input's")


@cli.command()
@click.argument("kind")
@click.option("--n", "n", type=click.IntRange(min=1), help="number of points (solids: fixed, prisms: 2k)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--perturb", type=click.FloatRange(min=0, max=1, min_open=True),
              help="move coordinates by up to this fraction of the size")
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), help=".csv, .npy, .json or .off")
def gen(kind: str, n: int | None, seed: int, perturb: float | None, out: str) -> None:
    """Generate a point set of KIND and write it.

    KIND: sphere, stacked, bi-umbrella, or a solid: cube, octahedron, prism,
    antiprism, cuboctahedron, truncated-tetrahedron, truncated-octahedron,
    rhombic-dodecahedron, icosahedron, dodecahedron.
    """
    from mintet.points import generate, write_points

    pts = generate(kind, n, seed, perturb)
    write_points(out, pts)
    click.echo(f"{kind}: {len(pts)} points (seed {seed}) -> {out}")


@cli.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(["rp", "op", "pulling", "delaunay"]), default="pulling", show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="seed of random peeling")
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False), help="result JSON")
@_HULL
def baseline(points: str, method: str, seed: int, out: str | None, hull: bool) -> None:
    """Tetrahedralize POINTS by one classical method and report its size."""
    from mintet.initializers import baseline as run_baseline
    from mintet.reference.verify import verify as certify
    from mintet.results import prepare_output, result_dict, write_json

    if out:
        prepare_output(out)
    inp = _load(points, hull)
    problem = inp.problem
    t0 = time.perf_counter()
    T = run_baseline(problem, method, seed)
    dt = time.perf_counter() - t0
    verdict = certify(problem, T.tet_array())
    if not verdict:  # never report an unverified tetrahedralization
        raise InputError(f"{method} produced an invalid tetrahedralization: {verdict.reason}")
    note = "  (on cospherical points Delaunay's count is a round-off artefact)" if method == "delaunay" else ""
    click.echo(f"{method}: n={problem.n}  tetrahedra={T.tetrahedra}  internal_edges={T.internal_edges}  ({dt:.3f} s, verified){note}")
    if out:
        write_json(out, result_dict(T, method, seed if method == "rp" else None, seconds=dt, **inp.mapping()))


@cli.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.argument("result", type=click.Path(dir_okay=False))
@_HULL
def verify(points: str, result: str, hull: bool) -> None:
    """Check RESULT.json against POINTS with the exact certificate (exit 1 if invalid).

    When RESULT.json carries an LP-dual certificate (``mintet exact``), its
    lower bound is re-derived by the compiled exact scan over every 4-subset
    (rows parsed and checked by :mod:`mintet.certificate`, whose own scan is
    the independent reference); a certificate that does not check exits 1 too.
    ``--hull`` checks a result of ``solve --hull`` against the corners of
    POINTS' hull, computed again.
    """
    from mintet.certificate import check
    from mintet.results import read_result_file
    from mintet.reference.verify import edge_count, verify as certify

    inp = _load(points, hull)
    problem = inp.problem
    tets, data = read_result_file(result, problem, **inp.mapping())
    verdict = certify(problem, tets)
    if not verdict:
        click.echo(f"invalid: {verdict.reason}", err=True)
        sys.exit(EXIT_INVALID)
    t = len(tets)
    e = edge_count(tets) - problem.hull_edges
    click.echo(f"valid: {t} tetrahedra, {e} internal edges (n={problem.n})")
    if "certificate" in data:
        from pathlib import Path

        from mintet.exact.pricing import certificate_bound  # the compiled scan; mintet.certificate's is the reference

        c = check(problem.points, data["certificate"], t, base=Path(result).parent, bound_of=certificate_bound)
        if not c.ok:
            click.echo(f"certificate does not check: {c.reason}", err=True)
            sys.exit(EXIT_INVALID)
        if c.lower_bound >= t:
            click.echo(f"optimal (certificate checks): every tetrahedralization has at least {c.lower_bound} "
                       f"tetrahedra (LP-dual bound {float(c.bound):.6f})")
        else:
            click.echo(f"lower bound {c.lower_bound} tetrahedra (certificate checks; LP-dual bound "
                       f"{float(c.bound):.6f}); gap {t - c.lower_bound} to this result, not proven optimal")
    elif e == 0:
        click.echo(f"optimal: no internal edge, so t = n - 3 = {t}, the least possible")


class _GADefault(click.Option):
    """A GA option left unset here (GAConfig's default applies); its help shows GAConfig's value.

    The defaults live once, in the compiled GAParams (ARCHITECTURE.md); they are read only when the
    help is printed, so a plain command does not import the core to parse its options.
    """

    def get_help_extra(self, ctx: click.Context):
        from mintet.ga import GAConfig

        extra = super().get_help_extra(ctx)
        extra["default"] = str(getattr(GAConfig, self.name))
        return extra


class _Progress:
    """A one-line progress display on stderr, only when stderr is a terminal."""

    def __init__(self, total: int, label: str):
        self.total, self.label = total, label
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, row: dict) -> None:
        now = time.monotonic()
        if self.tty and now - self.last > 0.2:
            self.last = now
            click.echo(f"\r{self.label}: generation {row['generation']}/{self.total}  best {row['best']}   ", err=True, nl=False)

    def close(self) -> None:
        if self.tty and self.last:
            click.echo("\r" + " " * 60 + "\r", err=True, nl=False)


@cli.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(["memetic", "islands", "ga", "local-search"]), default="memetic",
              show_default=True, help="memetic islands (the strongest search), the paper's GA as islands, the "
              "paper's GA, or descent with kicks")
@click.option("--time", "seconds", type=click.FloatRange(min=0, min_open=True),
              help="anytime budget in seconds (memetic, islands): search until then, printing each improvement")
@click.option("--islands", "islands", type=click.IntRange(min=1), default=None,
              help="number of islands (memetic, islands; initializers cycle pulling, rp, op)  [default: 3, or "
                   "anneals on 500 points or more, or where a population cannot pay under --time; a number "
                   "given keeps the islands]")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="run the islands as Ray actors on a private local Ray with this many CPUs (1: in-process)")
@click.option("--address", default=None,
              help="run the islands on the Ray cluster at ADDR (HOST:PORT or auto; without it $RAY_ADDRESS, "
                   "else a private local Ray when --workers > 1)")
@click.option("--async", "asynchronous", is_flag=True,
              help="memetic, islands: the asynchronous archipelago on Ray (no barrier between islands; "
                   "not reproducible: the same seed may give another result)")
@click.option("--prove", type=click.Choice(["auto", "yes", "no"]), default="auto", show_default=True,
              help="check optimality with the exact solver (auto: n <= 40)")
@click.option("--init", type=click.Choice(["rp", "op", "pulling", "islands"]), default="rp", show_default=True,
              help="ga / local-search: the initializer (islands: the same as --method islands)")
@click.option("--mutation", type=click.Choice(["random", "ranking"]), cls=_GADefault)
@click.option("--population", type=click.IntRange(min=1), help="ga: population size [40 if n <= 15, else 50]")
@click.option("--generations", type=click.IntRange(min=0), help="ga: generation budget [20 n]")
@click.option("--crossover-rate", type=click.FloatRange(0, 1), cls=_GADefault)
@click.option("--elitism", type=click.IntRange(min=0), cls=_GADefault)
@click.option("--mutation-rate", type=click.FloatRange(0, 1), cls=_GADefault)
@click.option("--flip-rate", type=click.FloatRange(0, 1), cls=_GADefault, help="P(3-2 flip) per mutation")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False), help="result JSON")
@click.option("--bound/--no-bound", "bound", default=None,
              help="prove a lower bound (exact LP dual) beside the search within --time and print the gap "
                   "[default: on for n > 40 when --time is given and the exact model takes the input]")
@_HULL
def solve(points, method, seconds, islands, workers, address, asynchronous, prove, init, mutation, population, generations, crossover_rate,
          elitism, mutation_rate, flip_rate, seed, out, bound, hull) -> None:
    """Find a tetrahedralization of POINTS with few tetrahedra (never worse than the max-degree pulling by default)."""
    from mintet.anytime import CHAIN_STEPS_PER_POINT
    from mintet.islands.solve import solve as run_solve
    from mintet.ga import GAConfig
    from mintet.results import prepare_output, result_dict, write_json

    if out:
        prepare_output(out)
    if init == "islands":
        method, init = "islands", "rp"
    inp = _load(points, hull)
    problem = inp.problem
    given = dict(generations=generations, population=population, crossover_rate=crossover_rate, elitism=elitism,
                 mutation_rate=mutation_rate, flip_rate=flip_rate, mutation=mutation)
    ga = GAConfig(init=init, **{k: v for k, v in given.items() if v is not None})
    ga.resolved(problem.n)  # validates before anything runs
    n = problem.n

    def improved(t: float, e: int, island: int) -> None:
        if seconds is not None:
            click.echo(f"{t:8.2f} s  best {e} internal edges ({e + n - 3} tetrahedra)  [island {island}]")

    from mintet.cli.exact import bound_lines, start_bound, write_bound_certificate  # --bound (mintet.exact.bound)

    from mintet.cli.interrupt import FirstInterrupt

    bounder = start_bound(problem, bound, seconds, workers)
    stop = FirstInterrupt()  # the island methods end with their best so far on the first Ctrl-C
    try:
        with stop:
            r = run_solve(problem, method, seed, seconds, islands, workers, ga, prove, on_improvement=improved,
                          bound=bounder, asynchronous=asynchronous, address=address,
                          stop=stop if method in ("memetic", "islands") else None)
    except KeyboardInterrupt:
        if bounder is None:
            raise
        report = bounder.finish(None, grace=0)  # the bound's own best tets and the bound so far
        for line in bound_lines(report, len(bounder.tets)):
            click.echo(line)
        if out:
            from mintet.reference.tetra import Tetrahedralization

            write_json(out, result_dict(Tetrahedralization(problem, bounder.tets), "bound", seed, interrupted=True,
                                        bound=report, **inp.mapping(),
                                        **write_bound_certificate(out, bounder, report)), compact=True)
        sys.exit(130)
    e, t = r.best.internal_edges, r.best.tetrahedra
    interrupted = bool(r.details.get("interrupted"))
    click.echo(f"{method}: n={n}  tetrahedra={t}  internal_edges={e}  ({r.seconds:.2f} s, seed {seed}, verified)")
    click.echo(f"initial best {r.initial_best + n - 3} tetrahedra; max-degree pulling {r.pulling + n - 3}")
    if "anneal" in r.details:
        a = r.details["anneal"]
        cut = ", cut by Ctrl-C" if interrupted else ", cut by the deadline"
        if a["timed"]:
            click.echo(f"one anneal over the budget ({n} points are too many for a population in {seconds:g} s; "
                       f"--islands K runs islands): {a['steps']} steps{'' if a['completed'] else cut}")
        else:
            click.echo(f"{a['chains']} anneals of {CHAIN_STEPS_PER_POINT} steps a point, the best kept (on {n} points "
                       f"they beat a population; --islands K runs islands): {a['steps']} steps in all"
                       f"{'' if a['completed'] else ', cut by Ctrl-C'}")
    if r.details.get("proof") == "euler":
        click.echo(f"proven optimal: no internal edge, so t = n - 3 = {t}, the least possible")
    elif r.details.get("proof") == "bound":
        when = "the search stopped there" if r.details.get("stopped_by_bound") else "at the budget's end"
        click.echo(f"proven optimal: the LP-dual bound beside the search reached {r.lower_bound} tetrahedra ({when})")
    elif r.proven is True:
        click.echo(f"proven optimal: every tetrahedralization has at least {r.lower_bound} tetrahedra (exact solver, "
                   f"{r.details['prove_seconds']:.2f} s)")
    elif r.proven is False:
        click.echo(f"not proven: the exact solver's lower bound is {r.lower_bound} tetrahedra "
                   f"(gap {t - r.lower_bound})")
    elif bounder is None and not interrupted:
        click.echo("not proven optimal (no proof attempted; --prove yes runs the exact solver)")
    if bounder is not None:
        for line in bound_lines(r.details["bound"], t):
            click.echo(line)
    if r.details.get("best_from") == "bound":
        click.echo(f"the best is the bound's own incumbent (the search's best had "
                   f"{r.details['search_tetrahedra']} tetrahedra)")
    if interrupted:
        click.echo("interrupted (Ctrl-C): the best found until then, verified; no proof was started")
    if out:
        cert = write_bound_certificate(out, bounder, r.details.get("bound"))
        write_json(out, result_dict(r.best, method, seed, seconds=r.seconds, initial_best=r.initial_best,
                                    pulling=r.pulling, proven=r.proven, lower_bound=r.lower_bound,
                                    generations=r.generations, **{k: v for k, v in r.details.items()
                                                                   if k != "config"}, config=r.details.get("config"),
                                    **inp.mapping(), **cert), compact=bool(cert))
    if interrupted:
        sys.exit(130)


from mintet.cli.run import compact as _compact, run as _run  # noqa: E402
cli.add_command(_run)
cli.add_command(_compact)

from mintet.cli.analysis import table as _table, plot as _plot, show as _show  # noqa: E402
for _c in (_table, _plot, _show): cli.add_command(_c)

from mintet.cli.exact import exact as _exact  # noqa: E402
cli.add_command(_exact)


def main(argv=None) -> None:
    """Entry point: run the group, turning every expected failure into one line."""
    try:
        cli.main(args=argv, prog_name="mintet", standalone_mode=False)
    except InputError as exc:
        click.echo(f"mintet: error: {exc}", err=True)
        sys.exit(EXIT_INPUT)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.Abort:
        click.echo("mintet: interrupted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        click.echo(f"mintet: error: {exc.format_message()}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        click.echo("mintet: interrupted", err=True)
        sys.exit(130)
    except OSError as exc:
        click.echo(f"mintet: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), err=True)
        sys.exit(EXIT_INPUT)


if __name__ == "__main__":
    main()
