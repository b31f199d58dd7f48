"""Asynchronous islands at a fixed wall budget: 1 island on 1 worker against K islands on K workers.

    python tests/bench/bench_async.py [--sizes 1000 2000] [--seeds 5] [--budget 60]
                                      [--checkpoints 10 30 60] [--islands 2] [--method memetic]
                                      [--old]

For each sphere set (n, seed) it runs ``mintet solve --time BUDGET`` twice:
1 island in-process (the synchronous archipelago with one island has no
barrier to wait at) and K islands as the asynchronous archipelago on a
private Ray of K CPUs (island 0 in the driver from the start, the others
actors); ``--old`` adds a third run, the same K islands all as actors that
start once Ray is up (the previous layout), printed between the two.  Each run's improvements (seconds since the call,
internal edges) give its best at every checkpoint, and the time each run
first reaches the TARGET: the 1-island run's final best.  Times include
Ray's start.  Prints one line per run and the means; writes nothing.
Not collected by pytest (figures, never timed tests).
"""

from __future__ import annotations

import argparse
import os
import statistics

import mintet.islands.asynchronous as A
from mintet.islands.solve import solve
from mintet.points import sphere


def trace(points, seed: int, budget: float, islands: int, workers: int, method: str,
          driver_island: bool | None = None) -> tuple[list, int]:
    seen: list[tuple[float, int]] = []
    real = A.run_async
    A.run_async = lambda *a, **k: real(*a, **k, driver_island=driver_island)  # solve imports it at each call
    try:
        r = solve(points, method, seed=seed, seconds=budget, islands=islands, workers=workers, prove="no",
                  on_improvement=lambda t, e, _i: seen.append((t, e)), asynchronous=workers > 1)
    finally:
        A.run_async = real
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
    ap.add_argument("--old", action="store_true", help="also K islands all as actors (no island in the driver)")
    a = ap.parse_args()
    k = a.islands
    names = ["1 island"] + ([f"{k} async, all actors"] if a.old else []) + [f"{k} async, island 0 in the driver"]
    print(f"load before: {os.getloadavg()[0]:.1f}; budget {a.budget} s; method {a.method}; "
          + " vs ".join(names) + f" ({k} workers)")
    for n in a.sizes:
        rows = []
        for seed in range(a.seeds):
            P = sphere(n, seed)
            one, target = trace(P, seed, a.budget, 1, 1, a.method)
            runs = [one] + ([trace(P, seed, a.budget, k, k, a.method, driver_island=False)[0]] if a.old else [])
            runs.append(trace(P, seed, a.budget, k, k, a.method)[0])
            rows.append((runs, target))
            cells = "  ".join(f"@{c:g}s " + " vs ".join(f"{best_at(r, c):.0f}" for r in runs) for c in a.checkpoints)
            times = " vs ".join(f"{reached(r, target):.1f} s" for r in runs)
            print(f"n={n} seed={seed}  {cells}  target {target}: {times}  (load {os.getloadavg()[0]:.1f})", flush=True)
        for c in a.checkpoints:
            means = [statistics.mean(best_at(r[j], c) for r, _ in rows) for j in range(len(names))]
            print(f"n={n} mean internal edges at {c:g} s: " + ", ".join(f"{m:.1f} ({w})" for m, w in zip(means, names)))
        # A run that never reaches the target within the budget makes the mean infinite: the median
        # and the count say more.
        for what, f in (("mean", statistics.mean), ("median", statistics.median)):
            ts = [f([reached(r[j], t) for r, t in rows]) for j in range(len(names))]
            print(f"n={n} {what} time to the 1-island final: " + ", ".join(
                f"{t:.1f} s ({w}; speed-up {ts[0] / t:.2f}x)" for t, w in zip(ts, names)))
        hits = [sum(reached(r[j], t) < float("inf") for r, t in rows) for j in range(len(names))]
        print(f"n={n} runs reaching it within the budget: " + ", ".join(
            f"{h} of {len(rows)} ({w})" for h, w in zip(hits, names)))


if __name__ == "__main__":
    main()
