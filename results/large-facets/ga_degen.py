"""The paper's GA and the default search on small degenerate solids: results digest and time (old/new A/B)."""
import hashlib, time
import numpy as np
from mintet.solids import solid
from mintet.islands.solve import solve
for name, n in (("cube", None), ("prism", 12), ("prism", 24), ("truncated-octahedron", None), ("antiprism", 16)):
    pts = solid(name, n)
    for method in ("ga", "memetic"):
        t0 = time.perf_counter(); h = hashlib.sha256()
        for s in range(3):
            r = solve(pts, method=method, seed=s, prove="no")
            h.update(np.ascontiguousarray(r.best.tet_array()).tobytes())
        print(f"{name}{n or ''} {method}: {h.hexdigest()[:12]} {(time.perf_counter()-t0)/3*1000:.0f} ms/run", flush=True)
