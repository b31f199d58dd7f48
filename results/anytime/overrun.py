"""solve --time B --islands 3 in-process (and 2 asynchronous islands on 2 Ray workers): internal edges and the whole call's seconds."""
import sys, time, os
from mintet.islands.solve import solve
from mintet.points import sphere
n = int(sys.argv[1]); B = float(sys.argv[2]); seeds = [int(s) for s in sys.argv[3].split(",")]; mode = sys.argv[4]
for s in seeds:
    t0 = time.perf_counter()
    if mode == "async":
        r = solve(sphere(n, s), "memetic", seed=s, seconds=B, islands=2, workers=2, asynchronous=True, prove="no")
    else:
        r = solve(sphere(n, s), "memetic", seed=s, seconds=B, islands=3, prove="no")
    print(f"n={n} seed={s} budget {B:g} {mode}: {r.best.internal_edges} in {time.perf_counter()-t0:.1f} s  load {os.getloadavg()[0]:.1f}", flush=True)
