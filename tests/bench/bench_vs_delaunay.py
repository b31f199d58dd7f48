"""What a user would pick instead, side by side: mintet's default solve, scipy's Delaunay (Qhull), TetGen.

For sphere sets of n = 50 ... 10,000 points and the solids, the number of
tetrahedra and the wall time of: ``mintet solve`` as its command runs by
default (the memetic search, in-process, the exact proof where it is cheap:
n <= 40), with a time budget above ``--budget-above`` points; scipy's Delaunay
tetrahedralization (Qhull); and TetGen (the ``tetgen`` package) on the exact
hull's triangles with ``-pYQ`` (the boundary kept, no Steiner point on it,
no quality refinement, so none inside either: checked).  Every answer is
re-checked with mintet's exact verify.  On cospherical points (the sphere
sets, the Platonic solids) every tetrahedralization is nearly Delaunay, so
Qhull's and TetGen's counts there follow round-off, not a property of
Delaunay.

Prints one markdown table; writes it with the command, the budgets and the
machine's load into DIR/README.md only with ``--out DIR``, keeping that file's
hand-written reading of the figures (from its heading ``## What the table
shows`` on) for whoever rewrites it against the new table.

    python tests/bench/bench_vs_delaunay.py                       # every size, every solid
    python tests/bench/bench_vs_delaunay.py --sizes 50 100 --no-solids
    python tests/bench/bench_vs_delaunay.py --out results/vs-delaunay
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from pathlib import Path

import numpy as np

import mintet
from mintet.islands.solve import solve
from mintet.points import sphere
from mintet.problem import prepare
from mintet.solids import SOLIDS, solid

SIZES = (50, 100, 200, 500, 1000, 2000, 5000, 10000)
SOLID_SIZES = {"prism": 10, "antiprism": 12}
_NOTES = "## What the table shows"  # the report's hand-written part, kept when --out rewrites the table


def _load() -> str:
    return " / ".join(f"{x:.1f}" for x in os.getloadavg())


@contextlib.contextmanager
def _quiet_fd1():
    """TetGen's C++ prints on file descriptor 1 even with -Q: keep it out of the table."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def run_mintet(problem, budget: float | None) -> dict:
    t0 = time.perf_counter()
    r = solve(problem, seconds=budget)
    dt = time.perf_counter() - t0
    return {"t": r.best.tetrahedra, "s": dt, "ok": bool(mintet.verify(problem.points, r.best.tet_array())), "proven": r.proven}


def run_delaunay(problem) -> dict:
    from scipy.spatial import Delaunay, QhullError

    t0 = time.perf_counter()
    try:
        simplices = Delaunay(problem.points).simplices
    except QhullError:
        return {"t": None, "s": time.perf_counter() - t0, "ok": False}
    dt = time.perf_counter() - t0
    return {"t": len(simplices), "s": dt, "ok": bool(mintet.verify(problem.points, simplices))}


def run_tetgen(problem) -> dict | None:
    try:
        import tetgen
    except ImportError:
        return None
    tg = tetgen.TetGen(problem.points, problem.hull.facets.astype(np.int32))
    t0 = time.perf_counter()
    with _quiet_fd1():
        nodes, elems = tg.tetrahedralize(switches="pYQ")[:2]
    dt = time.perf_counter() - t0
    steiner = len(nodes) - problem.n
    ok = steiner == 0 and np.array_equal(nodes, problem.points) and bool(mintet.verify(problem.points, elems))
    return {"t": len(elems), "s": dt, "ok": ok, "steiner": steiner}


def _cell(r: dict | None) -> str:
    if r is None:
        return "– | –"
    t = "–" if r["t"] is None else str(r["t"])
    if not r["ok"]:
        k = r.get("steiner", 0)
        t += " (fails verify)" if k == 0 else f" ({k} Steiner point{'s' if k > 1 else ''})"
    return f"{t} | {r['s']:.3f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES), help="sphere set sizes")
    ap.add_argument("--seed", type=int, default=1, help="seed of the sphere sets")
    ap.add_argument("--no-solids", action="store_true")
    ap.add_argument("--budget", type=float, default=60.0, help="mintet solve --time above --budget-above points")
    ap.add_argument("--budget-above", type=int, default=500, help="up to this n, solve runs to convergence")
    ap.add_argument("--out", type=Path, help="write DIR/README.md (the table, the command, the load)")
    args = ap.parse_args(argv)
    try:
        import tetgen  # noqa: F401

        tg_name = f"TetGen {tetgen.__version__} (-pYQ)"
        tg_source = f"the `tetgen` package {tetgen.__version__} from PyPI (`pip install tetgen`: a binary wheel)"
    except ImportError:
        tg_name = "TetGen (not installed: pip install tetgen)"
        tg_source = "the `tetgen` package, not installed in this run (`pip install tetgen`)"
    cases = [(f"sphere n = {n}", lambda n=n: sphere(n, args.seed), n) for n in args.sizes]
    if not args.no_solids:
        cases += [(name, lambda name=name: solid(name, SOLID_SIZES.get(name)), None) for name in SOLIDS]
    head = (f"| instance | n | mintet t | mintet s | budget | proven | Delaunay t | Delaunay s | {tg_name} t | "
            f"TetGen s | load |\n| --- | " + " | ".join(["---:"] * 10) + " |")
    rows = []
    print(head, flush=True)
    started = time.strftime("%Y-%m-%d %H:%M")
    for label, make, n in cases:
        problem = prepare(make())
        budget = args.budget if problem.n > args.budget_above else None
        load = _load()
        m, d, g = run_mintet(problem, budget), run_delaunay(problem), run_tetgen(problem)
        proven = {True: "yes", False: "no", None: "–"}[m["proven"]]
        row = (f"| {label} | {problem.n} | {m['t']}{'' if m['ok'] else ' (fails verify)'} | {m['s']:.2f} | "
               f"{'–' if budget is None else f'{budget:g} s'} | {proven} | {_cell(d)} | {_cell(g)} | {load} |")
        rows.append(row)
        print(row, flush=True)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        cmd = "python tests/bench/bench_vs_delaunay.py " + " ".join(argv if argv is not None else sys.argv[1:])
        text = [
            "# mintet's default solve beside scipy's Delaunay (Qhull) and TetGen, without Steiner points",
            "",
            f"Regenerate: `{cmd.strip()}` (started {started}; about the machine below).",
            "",
            f"t = tetrahedra, s = wall seconds. mintet: `mintet solve`'s defaults (memetic islands, in-process; "
            f"the exact proof where n <= 40, its time included), with `--time {args.budget:g}` above n = "
            f"{args.budget_above}. Delaunay: `scipy.spatial.Delaunay(points).simplices`. TetGen: {tg_source}, "
            "on the exact hull's triangles with `-pYQ`; not a dependency of mintet. Every count is of a tetrahedralization that "
            "passes mintet's exact verify unless the cell says otherwise. The load column is the machine's "
            "1 / 5 / 15-minute load average when the row started (2 cores, shared).",
            "",
            head,
            *rows,
            "",
        ]
        report = args.out / "README.md"
        old = report.read_text() if report.exists() else ""
        notes = old[old.index(_NOTES):] if _NOTES in old else ""
        report.write_text("\n".join(text) + ("\n" + notes if notes else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
