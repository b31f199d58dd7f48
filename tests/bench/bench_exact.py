"""Benchmark of the exact solver on random sphere sets: prints status, bound, incumbent and time per set.

    python tests/bench_exact.py --n 80 100 --seeds 1201 1202 1203 1204 1205 --time-limit 600

Figures depend on the machine's load; the script prints the process's CPU
seconds and ``os.getloadavg()`` with each row.  It asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import time

from mintet.exact import solve_exact
from mintet.points import sphere


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[50, 80])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1201, 1202, 1203])
    ap.add_argument("--time-limit", type=float, default=600.0)
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args()
    print("n,seed,status,tetrahedra,internal_edges,lower_bound,exact_lower_bound,gap_edges,lp_bound,seconds,"
          "seed_s,lp_s,mip_s,rounds,master_columns,cpu_s,load1")
    for n in a.n:
        for s in a.seeds:
            t0, c0 = time.perf_counter(), time.process_time()
            r = solve_exact(sphere(n, s), time_limit=a.time_limit, verbose=a.verbose)
            tm = r.timings
            print(f"{n},{s},{r.status},{r.tetrahedra},{r.internal_edges},{r.lower_bound},{r.exact_lower_bound},"
                  f"{r.tetrahedra - r.lower_bound},{r.lp_bound:.4f},{time.perf_counter() - t0:.1f},"
                  f"{tm.get('seed', 0):.1f},{tm.get('lp', 0):.1f},{tm.get('mip', 0):.1f},{r.lp_rounds},{r.columns},"
                  f"{time.process_time() - c0:.1f},{os.getloadavg()[0]:.1f}", flush=True)


if __name__ == "__main__":
    main()
