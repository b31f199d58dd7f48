"""Islands at a fixed wall-clock budget: best internal edges against the number of islands.

    python tests/bench/bench_islands.py [--islands 1 2 4 8] [--seconds 40] [--seeds 2] [--workers 2]
                                        [--sphere 500] [--stacked 5000] [--out results/islands-vs-workers]

Memetic islands (mintet solve's default search) on Ray actors with --workers
CPUs, anytime (``solve --time``): each run records every improvement with its
wall time, so one run of --seconds gives the quality at every smaller budget
(before the first report: the max-degree pulling, where every run starts).
Instances: sphere n = --sphere (seed 1): best internal edges at 1/4, 1/2 and
all of the budget; stacked n = --stacked (seed 0), whose optimum 0 every run
reaches: the wall time to reach it.  Means over seeds, against the number of islands.
Prints the table; with --out also writes ``islands.png`` and ``islands.md``
(the numbers) there.  Timings, so figures, not tests; the machine's load changes them.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from mintet.islands.solve import solve
from mintet.points import sphere, stacked
from mintet.problem import prepare


def best_at(trace: list[tuple[float, int]], t: float, start: int) -> int:
    """The best count reached by wall time t (``start`` before the first report)."""
    seen = [e for s, e in trace if s <= t]
    return min(seen) if seen else start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--islands", type=int, nargs="*", default=[1, 2, 4, 8])
    ap.add_argument("--seconds", type=float, default=40.0)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sphere", type=int, default=500)
    ap.add_argument("--stacked", type=int, default=5000)
    ap.add_argument("--out", help="folder for islands.png and islands.md (default: print only)")
    args = ap.parse_args()
    INSTANCES = ((f"sphere n = {args.sphere}", lambda: sphere(args.sphere, 1)),
                 (f"stacked n = {args.stacked}", lambda: stacked(args.stacked, 0)))
    import ray

    ray.init(address="local", num_cpus=args.workers, include_dashboard=False, log_to_driver=False)
    fractions = (0.25, 0.5, 1.0)
    rows = []
    load0 = os.getloadavg()[0]
    for label, make in INSTANCES:
        pr = prepare(make())
        for k in args.islands:
            for seed in range(args.seeds):
                trace: list[tuple[float, int]] = []
                r = solve(pr, seconds=args.seconds, islands=k, workers=args.workers, seed=seed, prove="no",
                          on_improvement=lambda t, e, i: trace.append((t, e)))
                trace.append((r.seconds, r.best.internal_edges))
                for f in fractions:
                    rows.append((label, k, seed, f, best_at(trace, f * args.seconds, r.pulling)))
                hit = [t for t, e in trace if e == 0]
                rows.append((label, k, seed, "t0", hit[0] if hit else float("nan")))
                print(f"{label:>17} islands {k} seed {seed}: best {r.best.internal_edges} "
                      f"(pulling {r.pulling}) in {r.seconds:.1f} s", flush=True)
    ray.shutdown()
    load1 = os.getloadavg()[0]
    lines = [f"Best internal edges (mean over {args.seeds} seeds) of memetic islands on {args.workers} Ray workers "
             f"at a wall-clock budget, against the number of islands; load average {load0:.1f} -> {load1:.1f}.", "",
             "| instance | measure | " + " | ".join(f"{k} islands" for k in args.islands) + " |",
             "|---|---|" + "---|" * len(args.islands)]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(INSTANCES), figsize=(5 * len(INSTANCES), 3.8))

    def mean(label, k, key):
        return float(np.mean([v for (l, k2, _, f2, v) in rows if l == label and k2 == k and f2 == key]))

    for ax, (label, _) in zip(axes, INSTANCES):
        if label.startswith("stacked"):
            means = [mean(label, k, "t0") for k in args.islands]
            lines.append(f"| {label} | seconds to 0 internal edges | " + " | ".join(f"{m:.2f}" for m in means) + " |")
            ax.plot(args.islands, means, marker="o", color="C3")
            ax.set_ylabel("wall seconds to the optimum (0 internal edges)")
            ax.set_ylim(bottom=0)
        else:
            for f in fractions:
                means = [mean(label, k, f) for k in args.islands]
                lines.append(f"| {label} | best at {f * args.seconds:g} s | " + " | ".join(f"{m:.1f}" for m in means)
                             + " |")
                ax.plot(args.islands, means, marker="o", label=f"{f * args.seconds:g} s")
            ax.set_ylabel("best internal edges (mean)")
            ax.legend(title="wall budget")
        ax.set_xscale("log", base=2)
        ax.set_xticks(args.islands, [str(k) for k in args.islands])
        ax.set_xlabel("islands")
        ax.set_title(label)
        ax.grid(alpha=0.3)
    fig.suptitle(f"memetic islands on {args.workers} Ray workers: quality at a fixed wall-clock budget")
    fig.tight_layout()
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        fig.savefig(out / "islands.png", dpi=120)
        (out / "islands.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"({time.perf_counter() - t0:.0f} s in all)")
