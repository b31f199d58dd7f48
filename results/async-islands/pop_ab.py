"""1 island vs 2 async islands of 6 members (shipped) vs 2 async islands of 12 members each."""
import os, sys, statistics
sys.path.insert(0, "tests/bench")
import bench_async as B
import mintet.islands.asynchronous as A
from mintet.islands.solve import solve
from mintet.memetic import MemeticConfig
from mintet.points import sphere

def trace(P, seed, budget, k, pop=None):
    seen = []
    mem = None if pop is None else MemeticConfig(population=pop)
    r = solve(P, "memetic", seed=seed, seconds=budget, islands=k, workers=k, prove="no", memetic=mem,
              on_improvement=lambda t, e, _i: seen.append((t, e)), asynchronous=k > 1)
    return seen, r.best.internal_edges

n = int(sys.argv[1]); seeds = [int(s) for s in sys.argv[2].split(",")]; budget = float(sys.argv[3])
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
    for nm, r in zip(names, runs):
        print("   ", nm, [(round(t, 1), e) for t, e in r], flush=True)
for c in (10, 30, 60):
    print(f"mean @{c}s: " + ", ".join(f"{statistics.mean(B.best_at(r[j], c) for r, _ in rows):.1f}" for j in range(3)))
ts = [[B.reached(r[j], t) for r, t in rows] for j in range(3)]
print("median time to target: " + ", ".join(f"{statistics.median(t):.1f}" for t in ts))
print("speed-ups per seed x6: " + " ".join(f"{a/b:.2f}" for a, b in zip(ts[0], ts[1])))
print("speed-ups per seed x12: " + " ".join(f"{a/b:.2f}" for a, b in zip(ts[0], ts[2])))
