"""Asynchronous islands at a fixed wall budget: 1 island on 1 worker against K islands on K workers.

    python tests/bench/bench_async.py [--sizes 1000 2000] [--seeds 5] [--budget 60]
                                      [--checkpoints 10 30 60] [--islands 2] [--method memetic]

For each sphere set (n, seed) it runs ``mintet solve --time BUDGET`` twice:
1 island in-process (the synchronous archipelago with one island has no
barrier to wait at) and K islands as the asynchronous archipelago on a
private Ray of K CPUs.  Each run's improvements (seconds since the call,
internal edges) give its best at every checkpoint, and the time each run
first reaches the TARGET: the 1-island run's final best.  Times include
Ray's start.  Prints one line per run and the means; writes nothing.
Not collected by pytest (figures, never timed tests).
"""

from __future__ import annotations

import argparse
import os
import statistics

from mintet.islands.solve import solve
from mintet.points import sphere


def trace(points, seed: int, budget: float, islands: int, workers: int, method: str) -> tuple[list, int]:
    seen: list[tuple[float, int]] = []
    r = solve(points, method, seed=seed, seconds=budget, islands=islands, workers=workers, prove="no",
              on_improvement=lambda t, e, _i: seen.append((t, e)), asynchronous=workers > 1)
    return seen, r.best.internal_edges


def best_at(seen: list[tuple[float, int]], t: float) -> float:
    before = [e for s, e in seen if s <= t]
    return min(before) if before else float("nan")


def reached(seen: list[tuple[float, int]], target: int) -> float:
    return next((s for s, e in seen if e <= target), float("inf"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[1000, 2000])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=float, default=60)
    ap.add_argument("--checkpoints", type=float, nargs="*", default=[10, 30, 60])
    ap.add_argument("--islands", type=int, default=2)
    ap.add_argument("--method", default="memetic", choices=["memetic", "islands"])
    a = ap.parse_args()
    k = a.islands
    print(f"load before: {os.getloadavg()[0]:.1f}; budget {a.budget} s; method {a.method}; 1 island/1 worker vs "
          f"{k} async islands/{k} workers")
    for n in a.sizes:
        rows = []
        for seed in range(a.seeds):
            P = sphere(n, seed)
            one, target = trace(P, seed, a.budget, 1, 1, a.method)
            many, _ = trace(P, seed, a.budget, k, k, a.method)
            rows.append((one, many, target))
            cells = "  ".join(f"@{c:g}s {best_at(one, c):.0f} vs {best_at(many, c):.0f}" for c in a.checkpoints)
            print(f"n={n} seed={seed}  {cells}  target {target}: {reached(one, target):.1f} s vs "
                  f"{reached(many, target):.1f} s  (load {os.getloadavg()[0]:.1f})", flush=True)
        for c in a.checkpoints:
            m1 = statistics.mean(best_at(o, c) for o, _, _ in rows)
            mk = statistics.mean(best_at(m, c) for _, m, _ in rows)
            print(f"n={n} mean internal edges at {c:g} s: 1 island {m1:.1f}, {k} islands {mk:.1f}")
        t1 = statistics.mean(reached(o, t) for o, _, t in rows)
        tk = statistics.mean(reached(m, t) for _, m, t in rows)
        print(f"n={n} mean time to the 1-island final: 1 island {t1:.1f} s, {k} islands {tk:.1f} s "
              f"(speed-up {t1 / tk:.2f}x)")


if __name__ == "__main__":
    main()
