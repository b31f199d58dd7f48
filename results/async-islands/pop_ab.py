"""1 island against 2 asynchronous islands of 6 members (as shipped) and of 12 members each.

    python results/async-islands/pop_ab.py N SEEDS BUDGET     # e.g. 1000 0,1,2,3,4 60

Run from a checkout (it imports tests/bench/bench_async.py's helpers).  Prints, per
sphere set, each run's best at 10 / 30 / 60 s, the time it first reaches the
1-island final, and every run's improvements (seconds, internal edges).
"""

from __future__ import annotations

import os
import statistics
import sys

sys.path.insert(0, "tests/bench")
import bench_async as B  # noqa: E402

from mintet.islands.solve import solve  # noqa: E402
from mintet.memetic import MemeticConfig  # noqa: E402
from mintet.points import sphere  # noqa: E402


def trace(P, seed: int, budget: float, k: int, pop: int | None = None) -> tuple[list, int]:
    seen: list[tuple[float, int]] = []
    mem = None if pop is None else MemeticConfig(population=pop)
    r = solve(P, "memetic", seed=seed, seconds=budget, islands=k, workers=k, prove="no", memetic=mem,
              on_improvement=lambda t, e, _i: seen.append((t, e)), asynchronous=k > 1)
    return seen, r.best.internal_edges


def main() -> None:
    n, seeds, budget = int(sys.argv[1]), [int(s) for s in sys.argv[2].split(",")], float(sys.argv[3])
    names = ["1 island", "2 async x6", "2 async x12"]
    print(f"load {os.getloadavg()[0]:.1f}; n={n} budget {budget}; " + " vs ".join(names), flush=True)
    rows = []
    for seed in seeds:
        P = sphere(n, seed)
        one, target = trace(P, seed, budget, 1)
        runs = [one, trace(P, seed, budget, 2)[0], trace(P, seed, budget, 2, 12)[0]]
        rows.append((runs, target))
        cells = "  ".join(f"@{c:g}s " + " vs ".join(f"{B.best_at(r, c):.0f}" for r in runs) for c in (10, 30, 60))
        times = " vs ".join(f"{B.reached(r, target):.1f}" for r in runs)
        print(f"n={n} seed={seed} {cells} target {target}: {times} s (load {os.getloadavg()[0]:.1f})", flush=True)
        for name, r in zip(names, runs):
            print("   ", name, [(round(t, 1), e) for t, e in r], flush=True)
    for c in (10, 30, 60):
        print(f"mean @{c}s: " + ", ".join(f"{statistics.mean(B.best_at(r[j], c) for r, _ in rows):.1f}"
                                          for j in range(3)))
    ts = [[B.reached(r[j], t) for r, t in rows] for j in range(3)]
    print("median time to target: " + ", ".join(f"{statistics.median(t):.1f}" for t in ts))
    print("speed-ups per seed x6: " + " ".join(f"{a / b:.2f}" for a, b in zip(ts[0], ts[1])))
    print("speed-ups per seed x12: " + " ".join(f"{a / b:.2f}" for a, b in zip(ts[0], ts[2])))


if __name__ == "__main__":
    main()
