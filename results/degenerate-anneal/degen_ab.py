"""Default solve search (prove no) on degenerate solids, 5 seeds: the best tetrahedra per seed."""
import sys, time, json
from mintet.solids import solid, SOLIDS
from mintet.islands.solve import solve
cases = [(k, None) for k, (b, sized) in SOLIDS.items() if not sized]
cases += [("prism", 2 * k) for k in (7, 9, 11, 15, 20, 25, 30, 35, 40)]
cases += [("antiprism", 2 * k) for k in (8, 12, 16, 20, 30)]
out = {}
for name, n in cases:
    pts = solid(name, n)
    t0 = time.perf_counter()
    res = [solve(pts, seed=s, prove="no").best.internal_edges + len(pts) - 3 for s in range(5)]
    out[f"{name}{n or ''}"] = res
    print(f"{name}{n or ''}", res, f"{(time.perf_counter()-t0)/5:.2f} s/run", flush=True)
json.dump(out, open(sys.argv[1], "w"))
