"""GA benchmark: one run at the paper's settings, both engines side by side, and stacked polytopes.

    python tests/bench_ga.py [--sizes 30 100] [--seeds 3] [--stacked 1000] [--stacked-generations 2000]
                             [--engines python cpp]

Each row: the same point set and seed under each engine (their random streams
differ, so their final counts may too): wall seconds of evolve() including the
initial population, the ratio, and the best internal edges; the local search
with the GA's flip budget alongside.  Plain text; not collected by pytest.
"""

from __future__ import annotations

import argparse

from mintet.ga import GAConfig, evolve
from mintet.localsearch import ga_flip_budget, local_search
from mintet.points import sphere, stacked


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[30, 100])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--stacked", type=int, nargs="*", default=[1000])
    ap.add_argument("--stacked-generations", type=int, default=2000)
    ap.add_argument("--engines", nargs="*", default=["python", "cpp"], choices=["python", "cpp"])
    args = ap.parse_args()
    engines = args.engines
    for e in engines:  # imports and caches warm
        evolve(sphere(10, 0), GAConfig(generations=2), seed=0, engine=e)

    head = f"{'points':>8} {'n':>5} {'seed':>4} {'init':>8} {'mutation':>8} " + " ".join(
        f"{e + ' s':>9} {e + ' e':>9}" for e in engines)
    if len(engines) == 2:
        head += f" {'speed-up':>9}"
    print("GA at the paper's settings (20 n generations, population 50, crossover 0.05, mutation 0.7);"
          " e = best internal edges")
    print(head)
    for n in args.sizes:
        for seed in range(args.seeds):
            X = sphere(n, seed)
            for init, mut in (("rp", "random"), ("rp", "ranking"), ("op", "random"), ("pulling", "random")):
                runs = [evolve(X, GAConfig(init=init, mutation=mut), seed=seed, engine=e) for e in engines]
                line = f"{'sphere':>8} {n:>5} {seed:>4} {init:>8} {mut:>8} " + " ".join(
                    f"{r.seconds:>9.3f} {r.internal_edges:>9}" for r in runs)
                if len(runs) == 2:
                    line += f" {runs[0].seconds / runs[1].seconds:>8.0f}x"
                print(line, flush=True)
            budget = ga_flip_budget(GAConfig(), n)
            runs = [local_search(X, budget, seed=seed, engine=e) for e in engines]
            line = f"{'sphere':>8} {n:>5} {seed:>4} {'LS':>8} {budget:>8} " + " ".join(
                f"{r.seconds:>9.3f} {r.internal_edges:>9}" for r in runs)
            if len(runs) == 2:
                line += f" {runs[0].seconds / runs[1].seconds:>8.0f}x"
            print(line, flush=True)
    for n in args.stacked:
        X = stacked(n, 0)
        runs = [evolve(X, GAConfig(generations=args.stacked_generations), seed=0, engine=e) for e in engines]
        line = f"{'stacked':>8} {n:>5} {0:>4} {'rp':>8} {'random':>8} " + " ".join(
            f"{r.seconds:>9.2f} {r.internal_edges:>9}" for r in runs)
        if len(runs) == 2:
            line += f" {runs[0].seconds / runs[1].seconds:>8.0f}x"
        print(line + f"   ({args.stacked_generations} generations; optimum 0; generations run: "
              + ", ".join(str(r.generations) for r in runs) + ")", flush=True)


if __name__ == "__main__":
    main()
