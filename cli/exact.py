"""``mintet exact``: a minimum tetrahedralization by integer programming, with its proof status."""

from __future__ import annotations

import math

import click


@click.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.option("--time-limit", type=click.FloatRange(min=0), default=60.0, show_default=True,
              help="seconds for the whole solve ('inf' for none)")
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False),
              help="result JSON (with the LP-dual certificate that `mintet verify` re-checks)")
@click.option("--verbose", is_flag=True, help="print each round's proven bound and the incumbent")
def exact(points: str, time_limit: float, out: str | None, verbose: bool) -> None:
    """Solve POINTS exactly; the status says what is proven.

    certified: an exact LP-dual bound (or Euler) proves the count optimal;
    optimal: HiGHS's MIP proved it; time limit: the best found, with the best
    lower bound proven so far and the gap between them.
    """
    from mintet.certificate import to_json
    from mintet.exact import solve_exact
    from mintet.points import read_points
    from mintet.problem import prepare
    from mintet.results import result_dict, write_json

    problem = prepare(read_points(points))
    r = solve_exact(problem, time_limit=None if math.isinf(time_limit) else time_limit, verbose=verbose)
    lp = "n/a" if math.isnan(r.lp_bound) else f"{r.lp_bound:.4f}"
    gap = r.tetrahedra - r.lower_bound
    click.echo(f"exact: {r.status}  tetrahedra={r.tetrahedra}  internal_edges={r.internal_edges}  (n={problem.n}, verified)")
    how = "" if r.lower_bound == r.exact_lower_bound else f", exact part {r.exact_lower_bound} (the rest HiGHS's MIP bound)"
    click.echo(f"lower_bound={r.lower_bound} tetrahedra{how}  gap={gap} (tetrahedra = internal edges)  "
               f"lp_bound={lp}  time={r.seconds:.2f} s")
    if out:
        extra = dict(status=r.status, lower_bound=r.lower_bound, exact_lower_bound=r.exact_lower_bound, gap=gap,
                     lp_bound=None if math.isnan(r.lp_bound) else r.lp_bound, seconds=r.seconds)
        if r.certificate is not None:
            extra["certificate"] = to_json(r.certificate)
        write_json(out, result_dict(r.tetrahedralization, "exact", None, **extra), compact=r.certificate is not None)
