"""mintet solve's default search (no budget, no proof) on each spec, from the tree on PYTHONPATH: a JSON line.

    PYTHONPATH=COPY python results/anytime/default_solve.py sphere:1000:0 prism:400:0

sphere:N:SEED is sphere(N, SEED); prism:N:0 the prism over an N/2-gon. Each value: (internal edges,
seconds, "chains" or "islands" (what ran), internal edges of the max-degree pulling).
"""
import json, sys, time
from mintet.islands.solve import solve
from mintet.points import sphere
from mintet.solids import prism
from mintet.problem import prepare
out = {}
for spec in sys.argv[1:]:
    kind, n, seed = spec.split(":")
    pts = sphere(int(n), int(seed)) if kind == "sphere" else prism(int(n) // 2)
    pr = prepare(pts)
    t = time.perf_counter(); r = solve(pr, prove="no", seed=0); dt = time.perf_counter() - t
    out[spec] = (r.best.internal_edges, round(dt, 2), "chains" if "anneal" in r.details else "islands", r.pulling)
    print(spec, out[spec], file=sys.stderr, flush=True)
print(json.dumps(out))
