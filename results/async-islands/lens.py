"""One counted anneal of STEPS steps from the max-degree pulling on sphere(N, SEED): python lens.py N SEED STEPS CHAIN_SEED."""
import sys, time
from mintet.anytime import counted_anneal
from mintet.points import sphere
from mintet.problem import prepare
n = int(sys.argv[1]); seed = int(sys.argv[2]); steps = int(float(sys.argv[3])); cs = int(sys.argv[4])
pr = prepare(sphere(n, seed))
t0 = time.perf_counter()
a = counted_anneal(pr, steps, [seed, cs, 99])
print(n, seed, f"{steps:.0e}", cs, a.internal_edges, f"{time.perf_counter()-t0:.1f}s", flush=True)
