"""``mintet table``, ``mintet plot``, ``mintet show``: thin wrappers over :mod:`mintet.islands.tables`,
:mod:`mintet.islands.verification`, :mod:`mintet.islands.plots` and :mod:`mintet.render`.

Bad input (a folder without runs, a corrupt part file, runs of another
layout, an unreadable result) raises :class:`mintet.errors.InputError`, which
``cli.main.main`` prints as one line and exits 2.  ``table --verify`` exits 1,
one line per problem on stderr, when a stored result fails re-verification.
"""

from __future__ import annotations

import sys

import click

EXIT_INVALID = 1


@click.command()
@click.argument("folder", metavar="DIR", type=click.Path(file_okay=False))
@click.option("--format", "fmt", type=click.Choice(["markdown", "csv"]), default="markdown", show_default=True)
@click.option("--unit", type=click.Choice(["edges", "tets"]), default="edges", show_default=True,
              help="internal edges e, or tetrahedra t = e + n - 3")
@click.option("--baseline", type=click.Choice(["best", "one", "suite"]), default="suite", show_default=True,
              help="baseline figure shown: best of the initial population, one draw, or as each suite method reports")
@click.option("--verify", "check", is_flag=True, help="re-verify every stored tetrahedralization first (exit 1 if any fails)")
def table(folder: str, fmt: str, unit: str, baseline: str, check: bool) -> None:
    """The result table of a suite run folder DIR (the paper's layout for paper-table)."""
    from mintet.islands.frames import load_runs
    from mintet.islands.tables import render, table as make_table
    from mintet.islands.verification import verify_runs

    runs = load_runs(folder)
    if check:
        problems = verify_runs(runs)
        if problems:
            for p in problems:
                click.echo(f"invalid: {p}", err=True)
            sys.exit(EXIT_INVALID)
        click.echo(f"verified: {int((runs['status'] == 'ok').sum())} stored tetrahedralizations", err=True)
    text = render(make_table(runs, unit=unit, baseline=baseline), fmt)
    click.echo(text if text.endswith("\n") else text + "\n", nl=False)


@click.command()
@click.argument("folder", metavar="DIR", type=click.Path(file_okay=False))
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), help="figure file (.png, .pdf, .svg)")
def plot(folder: str, out: str) -> None:
    """The figure of a suite run folder DIR: Figure 2 for paper-fig2, convergence otherwise."""
    from mintet.islands.plots import plot as make_plot

    click.echo(make_plot(folder, out))


@click.command()
@click.argument("result", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), help="picture (.png, .pdf, .svg)")
@click.option("--mesh", "--vtu", "mesh", type=click.Path(dir_okay=False),
              help="also write the tets as a volume mesh: .vtu or .vtk (ParaView), .msh (Gmsh), .xdmf, "
                   ".node or .ele (TetGen: both files)  [--vtu: the same]")
def show(result: str, out: str, mesh: str | None) -> None:
    """Draw RESULT.json (points read from it): hull grey, internal edges red."""
    from mintet.render import show_result

    s = show_result(result, out, mesh)
    state = "verified" if s["valid"] else f"INVALID: {s['reason']}"
    extra = f" and {' + '.join(s['mesh_files'])}" if mesh else ""
    click.echo(f"n={s['n']}  tetrahedra={s['tetrahedra']}  internal_edges={s['internal_edges']}  ({state}) -> {out}{extra}")
