"""The ``mintet`` command: thin click commands that parse, call one function, print.

Every failure is one line on stderr and a non-zero exit: 2 for bad input or
usage, 1 for an invalid tetrahedralization (``verify``), 130 on Ctrl-C.
"""

from __future__ import annotations

import sys
import time

import click

from mintet.errors import InputError

EXIT_INVALID = 1
EXIT_INPUT = 2


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="mintet")
def cli() -> None:
    """Minimum tetrahedralizations of convex polyhedra (exact geometry, GA, Ray islands)."""


def _load(points_path: str):
    from mintet.points import read_points
    from mintet.problem import prepare

    return prepare(read_points(points_path))


@cli.command()
@click.argument("kind")
@click.option("--n", "n", type=click.IntRange(min=1), help="number of points (solids: fixed, prisms: 2k)")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--perturb", type=click.FloatRange(min=0, min_open=True), help="move coordinates by up to this fraction of the size")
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
@click.option("--seed", type=int, default=0, show_default=True, help="seed of random peeling")
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False), help="result JSON")
def baseline(points: str, method: str, seed: int, out: str | None) -> None:
    """Tetrahedralize POINTS by one classical method and report its size."""
    from mintet.initializers import baseline as run_baseline
    from mintet.results import result_dict, write_json

    problem = _load(points)
    t0 = time.perf_counter()
    T = run_baseline(problem, method, seed)
    dt = time.perf_counter() - t0
    verdict = T.verify()
    if not verdict:  # never report an unverified tetrahedralization
        raise InputError(f"{method} produced an invalid tetrahedralization: {verdict.reason}")
    note = "  (on cospherical points Delaunay's count is a round-off artefact)" if method == "delaunay" else ""
    click.echo(f"{method}: n={problem.n}  tetrahedra={T.tetrahedra}  internal_edges={T.internal_edges}  ({dt:.3f} s, verified){note}")
    if out:
        write_json(out, result_dict(T, method, seed if method == "rp" else None, seconds=dt))


@cli.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.argument("result", type=click.Path(dir_okay=False))
def verify(points: str, result: str) -> None:
    """Check RESULT.json against POINTS with the exact certificate (exit 1 if invalid).

    When RESULT.json carries an LP-dual certificate (``mintet exact``), its
    lower bound is re-derived independently by an exact scan over every
    4-subset (:mod:`mintet.certificate`); a certificate that does not check
    exits 1 too.
    """
    from mintet.certificate import check
    from mintet.results import read_result_file
    from mintet.tetra import edge_count, verify as certify

    problem = _load(points)
    tets, data = read_result_file(result, problem)
    verdict = certify(problem, tets)
    if not verdict:
        click.echo(f"invalid: {verdict.reason}", err=True)
        sys.exit(EXIT_INVALID)
    t = len(tets)
    e = edge_count(tets) - problem.hull_edges
    click.echo(f"valid: {t} tetrahedra, {e} internal edges (n={problem.n})")
    if "certificate" in data:
        c = check(problem.points, data["certificate"], t)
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
@click.option("--init", type=click.Choice(["rp", "op", "pulling", "islands"]), default="rp", show_default=True,
              help="initializer of the population, or the three-island archipelago")
@click.option("--mutation", type=click.Choice(["random", "ranking"]), default="random", show_default=True)
@click.option("--population", type=click.IntRange(min=1), help="population size [40 if n <= 15, else 50]")
@click.option("--generations", type=click.IntRange(min=0), help="generation budget [20 n]")
@click.option("--crossover-rate", type=click.FloatRange(0, 1), default=0.05, show_default=True)
@click.option("--elitism", type=click.IntRange(min=0), default=1, show_default=True)
@click.option("--mutation-rate", type=click.FloatRange(0, 1), default=0.7, show_default=True)
@click.option("--flip-rate", type=click.FloatRange(0, 1), default=0.5, show_default=True, help="P(3-2 flip) per mutation")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False), help="result JSON")
def solve(points, init, mutation, population, generations, crossover_rate, elitism, mutation_rate, flip_rate, seed, out) -> None:
    """Run the genetic algorithm on POINTS and report the best tetrahedralization."""
    from mintet.ga import GAConfig, evolve
    from mintet.results import result_dict, write_json

    problem = _load(points)
    cfg = GAConfig(
        generations=generations, population=population, crossover_rate=crossover_rate, elitism=elitism,
        mutation_rate=mutation_rate, flip_rate=flip_rate, mutation=mutation, init="rp" if init == "islands" else init,
    ).resolved(problem.n)
    progress = _Progress(cfg.generations, "solve")
    try:
        if init == "islands":
            from islands.archipelago import ArchipelagoConfig, run_archipelago

            r = run_archipelago(problem, ArchipelagoConfig(generations=cfg.generations, population=population, ga=cfg),
                                seed, executor="local", on_generation=progress)
        else:
            r = evolve(problem, cfg, seed, callback=progress)
    finally:
        progress.close()
    n = problem.n
    click.echo(f"initial best: {r.initial_best} internal edges ({r.initial_best + n - 3} tetrahedra)")
    click.echo(f"final best:   {r.internal_edges} internal edges ({r.tetrahedra} tetrahedra), "
               f"first reached in generation {r.best_generation} of {r.generations}")
    click.echo(f"time: {r.seconds:.2f} s  (n={n}, {init}, {mutation} mutation, seed {seed}; verified)")
    if out:
        write_json(out, result_dict(r.best, f"ga_{init}_{mutation}", seed, initial_best=r.initial_best,
                                    best_generation=r.best_generation, generations=r.generations,
                                    seconds=r.seconds, config=cfg.to_dict()))


from cli.run import run as _run  # noqa: E402
cli.add_command(_run)

from cli.analysis import table as _table, plot as _plot, show as _show  # noqa: E402
for _c in (_table, _plot, _show): cli.add_command(_c)

from cli.exact import exact as _exact  # noqa: E402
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
