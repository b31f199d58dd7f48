"""GA benchmark: the generation loop driven from Python (OLD) against the algorithm object's evolve (NEW).

    python tests/bench/bench_ga.py [--sizes 30 100] [--seeds 3] [--stacked 1000] [--stacked-generations 2000]
                                   [--old-rev REV | --no-old]

OLD is the loop the GA had before its algorithm object: Python calling one
compiled generation at a time (``GA.step``, a dict per generation) and
checking the target between them; NEW is one ``GA.evolve`` call (the loop in
C++, a row per generation to a Python callback, as ``mintet.ga.evolve``
does).  Both run on copies of the same initial population and generator, so
their histories must be equal (checked: a difference aborts).  Columns: wall
seconds of the generations (the initial population excluded), the ratio, the
best internal edges; the local search with the GA's flip budget alongside;
stacked polytopes, where the target ends the run.  "OLD core s" is NEW's
evolve on the compiled core of --old-rev (default: the merge base with main;
built once, see bench_engine.old_code), in a child interpreter right after
NEW on the same population: its best must be equal.  The machine's load is
printed before and after.  Plain text; not collected by pytest.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from mintet import _core
from mintet.chromosome import core_rng
from mintet.ga import GAConfig
from mintet.initializers import initial_population
from mintet.localsearch import ga_flip_budget, local_search
from mintet.points import sphere, stacked
from mintet.problem import prepare
from mintet.rngs import Stream

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_engine import old_code, run_old  # noqa: E402


def populations(problem, cfg: GAConfig, seed: int):
    """Two identical populations (the members are shared: chromosomes never change in place)."""
    stream = Stream(np.random.default_rng(seed))
    members = initial_population(problem, cfg.init, cfg.population, stream)
    r = core_rng(stream.rng)
    return _core.Population(members, r.copy()), _core.Population(list(members), r.copy())


def old_loop(algorithm, pop, generations: int) -> list[dict]:
    history = []
    for _ in range(generations):
        if algorithm.done(pop):
            break
        history.append(algorithm.step(pop))
    return history


def new_loop(algorithm, pop) -> list[dict]:
    history: list[dict] = []
    algorithm.evolve(pop, callback=history.append)
    return history


def compare(problem, cfg: GAConfig, seed: int) -> tuple[float, float, int]:
    cfg = cfg.resolved(problem.n)
    algorithm = _core.GA(cfg.params())
    a, b = populations(problem, cfg, seed)
    t0 = time.perf_counter()
    old = old_loop(algorithm, a, cfg.generations)
    t1 = time.perf_counter()
    new = new_loop(algorithm, b)
    t2 = time.perf_counter()
    if old != new or a.best_ever.tet_array().tolist() != b.best_ever.tet_array().tolist():
        raise SystemExit(f"OLD and NEW differ at n = {problem.n}, seed {seed}")
    return t1 - t0, t2 - t1, b.best_ever.internal_edges


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[30, 100])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--stacked", type=int, nargs="*", default=[1000])
    ap.add_argument("--stacked-generations", type=int, default=2000)
    ap.add_argument("--old-rev", default=None, help="the OLD core: a git revision [the merge base with main]")
    ap.add_argument("--no-old", action="store_true", help="skip the OLD core column")
    ap.add_argument("--child", nargs=5, metavar=("POINTS", "N", "SEED", "INIT", "MUTATION"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    compare(prepare(sphere(10, 0)), GAConfig(generations=2), 0)  # imports and caches warm
    if args.child:  # in the old interpreter: one evolve, as JSON
        points, n, seed, init, mut = args.child
        pr = prepare((sphere if points == "sphere" else stacked)(int(n), 0 if points == "stacked" else int(seed)))
        gens = args.stacked_generations if points == "stacked" else None
        cfg = GAConfig(init=init, mutation=mut, generations=gens).resolved(pr.n)
        _, b = populations(pr, cfg, int(seed))
        t0 = time.perf_counter()
        new_loop(_core.GA(cfg.params()), b)
        print(json.dumps({"seconds": time.perf_counter() - t0, "e": int(b.best_ever.internal_edges)}))
        return
    oldc = None if args.no_old else old_code(args.old_rev)

    def old_s(points: str, n: int, seed: int, init: str, mut: str, e: int) -> str:
        if not oldc:
            return "-"
        o = run_old(oldc[0], oldc[1], __file__, points, str(n), str(seed), init, mut,
                    "--stacked-generations", str(args.stacked_generations))
        if o["e"] != e:
            raise SystemExit(f"OLD core and NEW differ: {points} n = {n} seed {seed} {init} {mut}")
        return f"{o['seconds']:.3f}"

    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} cpus)")
    print("GA at the paper's settings (20 n generations, population 50, crossover 0.05, mutation 0.7);"
          " e = best internal edges")
    if oldc:
        print(f"OLD core: {oldc[2]}")
    print(f"{'points':>8} {'n':>5} {'seed':>4} {'init':>8} {'mutation':>8} {'OLD s':>8} {'NEW s':>8} {'OLD/NEW':>8} {'e':>5}"
          f" {'OLD core s':>11}")
    for n in args.sizes:
        for seed in range(args.seeds):
            pr = prepare(sphere(n, seed))
            for init, mut in (("rp", "random"), ("rp", "ranking"), ("op", "random"), ("pulling", "random")):
                old, new, e = compare(pr, GAConfig(init=init, mutation=mut), seed)
                print(f"{'sphere':>8} {n:>5} {seed:>4} {init:>8} {mut:>8} {old:>8.3f} {new:>8.3f} {old / new:>7.2f}x {e:>5}"
                      f" {old_s('sphere', n, seed, init, mut, e):>11}", flush=True)
            budget = ga_flip_budget(GAConfig(), n)
            r = local_search(pr, budget, seed=seed)
            print(f"{'sphere':>8} {n:>5} {seed:>4} {'LS':>8} {budget:>8} {'':>8} {r.seconds:>8.3f} {'':>8} "
                  f"{r.internal_edges:>5}", flush=True)
    for n in args.stacked:
        pr = prepare(stacked(n, 0))
        old, new, e = compare(pr, GAConfig(generations=args.stacked_generations), 0)
        print(f"{'stacked':>8} {n:>5} {0:>4} {'rp':>8} {'random':>8} {old:>8.2f} {new:>8.2f} {old / new:>7.2f}x {e:>5}"
              f" {old_s('stacked', n, 0, 'rp', 'random', e):>11}"
              f"   (at most {args.stacked_generations} generations; optimum 0)", flush=True)
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
