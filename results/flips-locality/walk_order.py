"""Compiled random-flip throughput with the points as given or renumbered along a Morton curve.

    python results/flips-locality/walk_order.py {random|morton} N [N ...]

The walk of tests/bench/bench_engine.py (sphere points of seed 0, a random
placing, 20,000 warm-up flips, then 1,000,000 timed flips in one call),
with the points first permuted along a Morton (Z-order) curve of their
coordinates when asked: the experiment behind README.md here.  Prints
``order n flips/s internal-edges`` a line per n.
"""

import sys
import time

import numpy as np

from mintet.chromosome import chromosome, core_rng, placing_tets
from mintet.points import sphere
from mintet.problem import prepare


def morton_order(p: np.ndarray, bits: int = 10) -> np.ndarray:
    """The permutation that sorts points by the Morton code of their coordinates quantized to ``bits`` bits."""
    q = ((p - p.min(0)) / (np.ptp(p, 0).max() or 1) * ((1 << bits) - 1)).astype(np.uint64)
    code = np.zeros(len(p), np.uint64)
    for b in range(bits):
        for d in range(3):
            code |= ((q[:, d] >> np.uint64(b)) & np.uint64(1)) << np.uint64(3 * b + d)
    return np.argsort(code, kind="stable")


order = sys.argv[1]
for n in map(int, sys.argv[2:]):
    pts = sphere(n, 0)
    pr = prepare(pts[morton_order(pts)] if order == "morton" else pts)
    tets = placing_tets(pr, np.random.default_rng(0).permutation(n))
    C = chromosome(pr, tets)
    r = core_rng(np.random.default_rng(1))
    C.walk(r, 20000)
    t0 = time.perf_counter()
    done = C.walk(r, 1000000)
    print(order, n, f"{done / (time.perf_counter() - t0):,.0f}", C.internal_edges, flush=True)
