"""Default solve's search on prisms over regular k-gons, with MemeticConfig variants (experiment)."""
import sys, time
from mintet.solids import prism
from mintet.memetic import MemeticConfig
from mintet.islands.solve import solve
variant = eval(sys.argv[1])
ks = [int(x) for x in sys.argv[2].split(",")]
seeds = range(int(sys.argv[3]) if len(sys.argv) > 3 else 5)
for k in ks:
    opt = 5 * k // 2 - 5 if k % 2 == 0 else None
    res = []
    t0 = time.perf_counter()
    for s in seeds:
        r = solve(prism(k), seed=s, prove="no", memetic=MemeticConfig(**variant))
        res.append(r.best.internal_edges + 2 * k - 3)
    hit = sum(x == opt for x in res)
    print(sys.argv[1], f"k={k} opt={opt}", res, f"hits {hit}/{len(res)}", f"{(time.perf_counter()-t0)/len(res):.2f} s/run", flush=True)
