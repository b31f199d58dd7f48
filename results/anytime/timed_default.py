"""Under --time, the default (one timed chain where one_chain says) against 3 memetic islands in-process."""
import sys, time, os
from mintet.islands.solve import solve, one_chain
from mintet.points import sphere
n = int(sys.argv[1]); B = float(sys.argv[2]); seeds = [int(s) for s in sys.argv[3].split(",")]
for s in seeds:
    P = sphere(n, s)
    out = []
    for islands in (None, 3):
        t0 = time.perf_counter()
        r = solve(P, "memetic", seed=s, seconds=B, islands=islands, prove="no")
        out.append(f"{'default' if islands is None else 'islands=3'} {r.best.internal_edges} "
                   f"({'chain' if 'anneal' in r.details else 'islands'}, {time.perf_counter()-t0:.1f} s)")
    print(f"n={n} seed={s} budget {B:g}: one_chain={one_chain(n, B)} | " + " | ".join(out),
          f"load {os.getloadavg()[0]:.1f}", flush=True)
