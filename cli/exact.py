"""``mintet exact``: a minimum tetrahedralization by integer programming, with its proof status."""

from __future__ import annotations

import math
from pathlib import Path

import click


def side_file(out: str) -> Path:
    """Where the certificate's triangle rows go beside the result file OUT (README "Certificates")."""
    return Path(out).with_name(Path(out).name + ".dual.npz")


def write_exact_result(out: str, r, method: str = "exact", **fields) -> None:
    """The result JSON of an exact (or bound) run, its certificate as a mintet-lp-dual/2 header + side file."""
    from mintet.certificate import write_compact
    from mintet.results import result_dict, write_json

    gap = r.tetrahedra - r.lower_bound
    extra = dict(status=r.status, lower_bound=r.lower_bound, exact_lower_bound=r.exact_lower_bound, gap=gap,
                 lp_bound=None if math.isnan(r.lp_bound) else r.lp_bound, seconds=r.seconds, **fields)
    if r.interrupted:
        extra["interrupted"] = True
    if r.certificate is not None:
        extra["certificate"] = write_compact(r.certificate, side_file(out))  # the side file first, then its header
    write_json(out, result_dict(r.tetrahedralization, method, None, **extra), compact=True)


def start_bound(problem, bound: bool | None, seconds: float | None, workers: int):
    """``solve --bound``: a :class:`mintet.exact.bound.Bounder` beside the search, or None.

    Default (``bound`` None): on when a time budget is given, n > BOUND_MIN_N (40) and the exact
    model takes the input (mintet.exact.model.check_supported: up to 1000 points, facets of up to
    64 corners); an explicit ``--bound`` on an input it does not take is an InputError.
    """
    from mintet.errors import InputError
    from mintet.exact.bound import BOUND_MIN_N, Bounder
    from mintet.exact.model import check_supported

    on = bound if bound is not None else (seconds is not None and problem.n > BOUND_MIN_N)
    if not on:
        return None
    if seconds is None:
        raise InputError("--bound needs a time budget (--time SECONDS): the bound runs beside the search until then")
    try:
        check_supported(problem)
    except InputError as e:
        if bound is None:
            return None
        raise InputError(f"--bound: {e}") from None
    return Bounder(problem, seconds, search_cores=workers)


def bound_lines(report: dict, tetrahedra: int) -> list[str]:
    """What ``solve --bound`` prints: the bound's history and 'lower bound L, gap G (g %)'."""
    from mintet.exact.bound import gap_text

    lines = [f"{t:8.2f} s  bound {b:.4f} (exact LP-dual bound)" for t, b, _ in report["history"]]
    stopped = ", interrupted" if report["interrupted"] else ""
    lines.append(f"{gap_text(tetrahedra, report['lower_bound'])}  (LP-dual bound after {report['seconds']:.1f} s, "
                 f"{report['threads']} thread(s){stopped})")
    return lines


def write_bound_certificate(out: str, bounder, report: dict) -> dict:
    """The bound's certificate beside a solve result (mintet-lp-dual/2), for the result's ``certificate`` key."""
    from mintet.certificate import write_compact

    if bounder is None or bounder.certificate is None:
        return {}
    return {"certificate": write_compact(bounder.certificate, side_file(out))}


@click.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.option("--time-limit", type=click.FloatRange(min=0), default=60.0, show_default=True,
              help="seconds for the whole solve ('inf' for none)")
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False),
              help="result JSON, with the LP-dual certificate that `mintet verify` re-checks (its rows in "
                   "OUTPUT.dual.npz beside it)")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="threads of the pricing scan  [default: the cores of this process]")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="price on a local Ray of this many CPUs (the scan split by first vertex)")
@click.option("--address", default=None, help="price on the Ray cluster at ADDR (e.g. HOST:6379 or auto)")
@click.option("--verbose", is_flag=True, help="print each round's proven bound and the incumbent")
@click.option("--hull", is_flag=True,
              help="take the corners of the points' hull (drop points inside it); indices stay the input's")
def exact(points: str, time_limit: float, out: str | None, threads: int | None, workers: int | None,
          address: str | None, verbose: bool, hull: bool) -> None:
    """Solve POINTS exactly; the status says what is proven.

    certified: an exact LP-dual bound (or Euler) proves the count optimal;
    optimal: HiGHS's MIP proved it; time limit: the best found, with the best
    lower bound proven so far and the gap between them.  Ctrl-C stops the
    solve and still reports (and with -o writes) the best bound so far.
    """
    from mintet.cli.main import _load  # the merge note and --hull of every command that reads POINTS
    from mintet.exact import solve_exact
    from mintet.results import prepare_output

    if out:
        prepare_output(out)
    inp = _load(points, hull)
    problem = inp.problem
    pool = None
    if workers is not None or address is not None:
        from mintet.exact.distributed import RayPricing

        pool = RayPricing(address=address, workers=workers)
    try:
        r = solve_exact(problem, time_limit=None if math.isinf(time_limit) else time_limit, verbose=verbose,
                        threads=threads, executor=pool)
    finally:
        if pool is not None:
            pool.close()
    lp = "n/a" if math.isnan(r.lp_bound) else f"{r.lp_bound:.4f}"
    gap = r.tetrahedra - r.lower_bound
    stopped = "  (interrupted)" if r.interrupted else ""
    click.echo(f"exact: {r.status}  tetrahedra={r.tetrahedra}  internal_edges={r.internal_edges}  "
               f"(n={problem.n}, verified){stopped}")
    how = "" if r.lower_bound == r.exact_lower_bound else f", exact part {r.exact_lower_bound} (the rest HiGHS's MIP bound)"
    click.echo(f"lower_bound={r.lower_bound} tetrahedra{how}  gap={gap} (tetrahedra = internal edges)  "
               f"lp_bound={lp}  time={r.seconds:.2f} s")
    if out:
        write_exact_result(out, r, **inp.mapping())
