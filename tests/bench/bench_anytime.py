"""`mintet solve --time` at any n, old and new in one run: the memetic islands against one timed anneal.

    python tests/bench/bench_anytime.py [--sizes 500 1000 2000 5000 10000] [--budgets 30]
                                        [--seeds 0 1] [--delaunay-max 10000] [--workers 1]

For each sphere set (``sphere(n, 1)``), budget and seed, in this process one
after the other (so both meet the same load): MEMETIC, the memetic islands
under the budget as ``solve`` ran them before the timed anneal (the explicit
default ``MemeticConfig`` keeps them), and ANNEAL, one anneal over the budget
(:func:`mintet.anytime.timed_anneal` from the max-degree pulling; with
``--workers K`` both on a private Ray: the islands as actors, and K chains,
one in this process); ``solve``'s
default now runs the one :func:`mintet.islands.solve.one_chain` picks (the
last column), so OLD is the MEMETIC column and NEW the picked one.  Beside them the max-degree pulling and scipy's
Delaunay (Qhull; up to ``--delaunay-max`` points: on cospherical points it is
slow at 10,000).  Every count is of a verified tetrahedralization, in
tetrahedra.  The load average is printed before and after.  Plain text; not
collected by pytest (figures, never timed tests).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from types import SimpleNamespace

from mintet.anytime import timed_anneal
from mintet.chromosome import chromosome
from mintet.initializers import pulling
from mintet.islands.solve import TOTAL_POPULATION, _chains, one_chain, solve
from mintet.memetic import MemeticConfig
from mintet.points import sphere
from mintet.problem import prepare
from mintet.reference.verify import verify


def delaunay_tets(problem) -> tuple[int | None, float]:
    """Qhull's Delaunay tetrahedra on the points, if they verify exactly, and its seconds."""
    from scipy.spatial import Delaunay

    t = time.perf_counter()
    tets = Delaunay(problem.points).simplices
    dt = time.perf_counter() - t
    return (len(tets) if verify(problem, tets) else None), dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000, 5000, 10000])
    ap.add_argument("--budgets", type=float, nargs="+", default=[30.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--islands", type=int, default=3)
    ap.add_argument("--workers", type=int, default=1,
                    help="Ray workers: the islands as actors, and one chain per worker [1: in-process]")
    ap.add_argument("--delaunay-max", type=int, default=10000)
    a = ap.parse_args(argv)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} cpus)")
    where = "in-process" if a.workers == 1 else f"{a.workers} Ray workers (a private Ray started per run)"
    print("sphere(n, 1); tetrahedra of verified results; MEMETIC = the memetic islands under the budget (solve "
          f"before), ANNEAL = the timed anneal(s); {where}, one after the other")
    head = f"{'n':>6} {'budget s':>8} {'seed':>4} {'pulling':>8} {'Delaunay':>8} {'MEMETIC':>7} {'s':>6} " \
           f"{'ANNEAL':>7} {'s':>6}  solve runs"
    print(head)
    print("-" * len(head))
    old_cfg = MemeticConfig(population=max(1, TOTAL_POPULATION // a.islands))
    sums: dict = {}
    for n in a.sizes:
        problem = prepare(sphere(n, 1))
        dl, dls = delaunay_tets(problem) if n <= a.delaunay_max else (None, float("nan"))
        for budget in a.budgets:
            for seed in a.seeds:
                old = solve(problem, seed=seed, seconds=budget, islands=a.islands, workers=a.workers, prove="no",
                            memetic=replace(old_cfg))
                if a.workers == 1:
                    new = timed_anneal(problem, budget, seed)
                else:  # one chain in this process, the others on Ray, as solve runs them
                    t = time.perf_counter()
                    chains = _chains(problem, pulling(problem), budget, seed, a.workers, None, time.monotonic() + budget,
                                     lambda row: None)
                    e, best, _, _ = min(chains, key=lambda c: c[0])
                    if not hasattr(best, "tet_array"):
                        best = chromosome(problem, best)
                    new = SimpleNamespace(best=best, seconds=time.perf_counter() - t)
                ran = "ANNEAL" if one_chain(n, budget) else "MEMETIC"
                for r in (old, new):
                    assert verify(problem, r.best.tet_array())
                pull = old.pulling + n - 3
                dtxt = f"{dl:>8}" if dl is not None else f"{'-':>8}"
                print(f"{n:>6} {budget:>8g} {seed:>4} {pull:>8} {dtxt} {old.best.tetrahedra:>7} {old.seconds:>6.1f} "
                      f"{new.best.tetrahedra:>7} {new.seconds:>6.1f}  {ran}", flush=True)
                s = sums.setdefault((n, budget), [0, 0, 0])
                s[0] += old.best.tetrahedra
                s[1] += new.best.tetrahedra
                s[2] += 1
        if n <= a.delaunay_max:
            print(f"{'':>6} Delaunay (Qhull) at n = {n}: {dls:.2f} s{'' if dl is not None else ', fails verify'}")
    print("mean tetrahedra, MEMETIC (old) / ANNEAL; what solve runs now:")
    for (n, budget), (o, w, k) in sums.items():
        print(f"  n = {n}, {budget:g} s: {o / k:.1f} / {w / k:.1f}; {'ANNEAL' if one_chain(n, budget) else 'MEMETIC'}")
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
