"""Time and peak memory of preparing a prism over a k-gon and of building its compiled problem and one chromosome."""
import resource, sys, time
from mintet.solids import prism
from mintet.problem import prepare
from mintet.chromosome import chromosome, placing_tets
import numpy as np
k = int(sys.argv[1])
t0 = time.perf_counter()
pr = prepare(prism(k))
t1 = time.perf_counter()
C = chromosome(pr, placing_tets(pr, np.random.default_rng(0).permutation(pr.n)))
t2 = time.perf_counter()
print(f"k={k} n={2*k} prepare {t1-t0:.2f} s, chromosome {t2-t1:.2f} s, peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss/1024:.0f} MB, e={C.internal_edges}", flush=True)
