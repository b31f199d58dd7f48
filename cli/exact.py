"""``mintet exact``: the proven minimum tetrahedralization by integer programming."""

from __future__ import annotations

import click


@click.command()
@click.argument("points", type=click.Path(dir_okay=False))
@click.option("--time-limit", type=click.FloatRange(min=0), default=60.0, show_default=True, help="seconds for the LP and MIP phases")
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False), help="result JSON")
def exact(points: str, time_limit: float, out: str | None) -> None:
    """Solve POINTS exactly: status certified / optimal / time limit, with the bound."""
    from mintet.exact import solve_exact
    from mintet.points import read_points
    from mintet.results import result_dict, write_json

    r = solve_exact(read_points(points), time_limit=time_limit)
    click.echo(f"{r.status}: {r.tetrahedra} tetrahedra, {r.internal_edges} internal edges (n={len(r.tetrahedralization.problem.points)}; verified)")
    click.echo(f"lower bound {r.lower_bound} tetrahedra, LP bound {r.lp_bound:.4f}; {r.columns} of {r.total_columns} columns; {r.seconds:.2f} s")
    if out:
        write_json(out, result_dict(r.tetrahedralization, "exact", None, status=r.status, lower_bound=r.lower_bound,
                                    lp_bound=r.lp_bound, seconds=r.seconds))
