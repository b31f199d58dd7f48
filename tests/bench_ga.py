"""GA benchmark: wall time and generations/s at the paper's settings, stacked polytopes.

    python tests/bench_ga.py [--sizes 30 100] [--stacked 100 1000] [--seeds 3]

Prints plain text; not collected by pytest (figures, not timed tests).
"""

from __future__ import annotations

import argparse
import time

from mintet.ga import GAConfig, evolve
from mintet.localsearch import ga_flip_budget, local_search
from mintet.points import sphere, stacked


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="*", default=[30, 100])
    ap.add_argument("--stacked", type=int, nargs="*", default=[100, 1000])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--stacked-generations", type=int, default=2000)
    args = ap.parse_args()
    evolve(sphere(10, 0), GAConfig(generations=2), seed=0)  # imports and caches warm
    print(f"{'points':>10} {'n':>5} {'init':>8} {'mutation':>8} {'gens':>6} {'wall s':>8} {'gen/s':>8} {'init e':>7} {'best e':>7}   local search e (s)")
    for n in args.sizes:
        for seed in range(args.seeds):
            X = sphere(n, seed)
            for init, mut in (("rp", "random"), ("rp", "ranking"), ("op", "random"), ("pulling", "random")):
                r = evolve(X, GAConfig(init=init, mutation=mut), seed=seed)
                ls = ""
                if (init, mut) == ("rp", "random"):
                    t = local_search(X, ga_flip_budget(GAConfig(), n), seed=seed)
                    ls = f"{t.internal_edges} ({t.seconds:.2f})"
                print(f"{'sphere':>10} {n:>5} {init:>8} {mut:>8} {r.generations:>6} {r.seconds:>8.2f} "
                      f"{r.generations / r.seconds:>8.1f} {r.initial_best:>7} {r.internal_edges:>7}   {ls}")
    for n in args.stacked:
        t0 = time.perf_counter()
        X = stacked(n, 0)
        r = evolve(X, GAConfig(generations=args.stacked_generations), seed=0)
        print(f"{'stacked':>10} {n:>5} {'rp':>8} {'random':>8} {r.generations:>6} {r.seconds:>8.2f} "
              f"{r.generations / max(r.seconds, 1e-9):>8.1f} {r.initial_best:>7} {r.internal_edges:>7}   "
              f"(0 is optimal; first reached at generation {r.best_generation}; {time.perf_counter() - t0:.1f} s in all)")


if __name__ == "__main__":
    main()
