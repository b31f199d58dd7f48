"""Benchmarks of the exact solver: the pricing scan OLD (numpy, sign table) vs NEW (compiled) in one run,
the scan on Ray workers, and solver runs with the bound's history.

    python tests/bench/bench_exact.py pricing --n 100 150 200 300            # OLD and NEW side by side
    python tests/bench/bench_exact.py round --n 300 500 --threads 1          # a round's ten duals: OLD vs NEW
    python tests/bench/bench_exact.py ray --n 300 --workers 2                # in-process vs Ray tasks
    python tests/bench/bench_exact.py solve --n 150 200 --seeds 1201 --time-limit 600
    python tests/bench/bench_exact.py solve --n 100 --starts cold warm   # OLD (cold masters) vs NEW (warm)
    python tests/bench/bench_exact.py solve --n 100 150 --settings old new  # OLD (whole masters) vs NEW
    python tests/bench/bench_exact.py solve --n 500 --bound-only --time-limit 1800
    python tests/bench/bench_exact.py solve --n 500 --bound-only --time-limit 900 --history results/exact-scale/history.csv

Every row carries os.getloadavg() (the machine is shared: figures at a load
above the core count are inflated) and the process's CPU seconds.  OLD is
:mod:`mintet.exact.reference` (the solver's scan before the compiled one: a
sign byte per 4-subset, built first, then numpy passes); it is skipped above
n = 200, where it would not fit.  The duals are random (dense: every triangle
row, |y| ~ 0.3, as an LP dual of these masters; sparse: 2 % of the rows),
exactly rounded to 2**-30.  Writes nothing, unless ``solve --history FILE``
is given: the bound's history (one row per rise of the bound) is appended there.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from mintet import _core
from mintet.exact import model as M
from mintet.exact import pricing
from mintet.exact import reference as R
from mintet.points import sphere
from mintet.problem import prepare


def _load() -> str:
    return f"{os.getloadavg()[0]:.1f}"


def _dual(Mo, rng, density: float, bits: int = 30) -> pricing.ExactDual:
    rows = np.flatnonzero(rng.random(Mo.T) < density)
    Y = np.rint(rng.normal(size=len(rows)) * 0.3 * (1 << bits)).astype(np.int64)
    return pricing.ExactDual(rows, Y, np.zeros(Mo.n_cells, dtype=np.int64), bits)


def _append(path: str, row: str) -> None:
    """One row of the bound's history, written at once (a killed run keeps what it had)."""
    new = not os.path.exists(path)
    with open(path, "a") as f:
        if new:
            f.write("n,seed,seconds,bound,incumbent,load1\n")
        f.write(row + "\n")


def bench_pricing(a) -> None:
    print("n,dual,path,threads,prune,build_s,scan_s,scan_cpu_s,speedup_vs_old,columns_scanned,negative_sum_equal,load1")
    for n in a.n:
        pb = prepare(sphere(n, a.seed))
        Mo = M.model(pb)
        rng = np.random.default_rng(a.seed)
        for kind, density in (("dense", 1.0), ("sparse", 0.02)):
            e = _dual(Mo, rng, density)
            k = min(100_000, 3 * n * n)
            old = None
            if n <= 200 and not a.no_old:
                t0 = time.perf_counter()
                S = R.space(pb)
                build = time.perf_counter() - t0
                Y = np.zeros(n**3, dtype=np.int64)
                Y[S.tcode[e.rows]] = e.Y
                t0, c0 = time.perf_counter(), time.process_time()
                neg_old, _, _ = R.scan(S, Y, e.bits, None, k, 1)
                old, old_cpu = time.perf_counter() - t0, time.process_time() - c0
                print(f"{n},{kind},OLD numpy,1,-,{build:.2f},{old:.3f},{old_cpu:.3f},1.00,{S.valid},-,{_load()}",
                      flush=True)
            for threads, prune in ((1, False), (1, True), (a.threads, True)):
                t0, c0 = time.perf_counter(), time.process_time()
                r = _core.price(pb.points, e.rows, e.Y, 1 << e.bits, k_best=k, tol=1, present=np.zeros(0, np.int64),
                                prune=prune, threads=threads)
                dt, cpu = time.perf_counter() - t0, time.process_time() - c0
                neg = (int(r["neg_hi"]) << 64) + int(r["neg_lo"])
                same = "-" if old is None else str(neg == neg_old)
                sp = "-" if old is None else f"{old / dt:.2f}"  # wall-clock ratio
                print(f"{n},{kind},NEW compiled,{threads},{prune},0.00,{dt:.3f},{cpu:.3f},{sp},{r['columns']},{same},"
                      f"{_load()}", flush=True)


def bench_round(a) -> None:
    """A column-generation round's scan, OLD (each of the ten duals its own table, as many passes as
    _SCAN_BYTES allows) against NEW (the ten as exact combinations of two tables, one pass), in one run."""
    from mintet.exact import solve as SOLVE

    print("n,path,tables,passes,scan_s,best_bound,identical,load1")
    for n in a.n:
        pb = prepare(sphere(n, a.seed))
        Mo = M.model(pb)
        rng = np.random.default_rng(a.seed)
        y, c = (pricing.Dual(e.rows, e.Y / float(1 << e.bits), e.Z / float(1 << e.bits))
                for e in (_dual(Mo, rng, 0.05), _dual(Mo, rng, 0.05)))
        k = min(SOLVE._COLUMNS_PER_ROUND, 3 * n * n)
        plan = pricing.round_plan(y, k, SOLVE._THETAS, SOLVE._SHIFT, c, SOLVE._LAMBDAS)
        bases, coefs, ks = plan.bases, plan.coefs, plan.k_best
        made = [pricing.CombinedDual(bases, cf, SOLVE._SHIFT).exact() for cf in coefs]
        step = max(1, SOLVE._SCAN_BYTES // (8 * Mo.T))
        t0 = time.perf_counter()
        old = []
        for i in range(0, len(made), step):
            old += pricing.price_many(Mo, made[i:i + step], None, ks[i:i + step], [1] * len(made[i:i + step]),
                                      threads=a.threads)
        t_old = time.perf_counter() - t0
        print(f"{n},OLD one table a dual,{len(made)},{-(-len(made) // step)},{t_old:.2f},"
              f"{float(max(p.bound for p in old)):.4f},-,{_load()}", flush=True)
        t0 = time.perf_counter()
        new = pricing.price_combinations(Mo, bases, coefs, SOLVE._SHIFT, None, ks, [1] * len(coefs), threads=a.threads)
        t_new = time.perf_counter() - t0
        same = all(o.numerator == w.numerator and np.array_equal(o.best, w.best) for o, w in zip(old, new))
        print(f"{n},NEW combinations of two,2,1,{t_new:.2f},{float(max(p.bound for p in new)):.4f},{same},{_load()}",
              flush=True)


def _old_block(points, rows, W, present, args: dict, lo: int, hi: int) -> dict:
    """OLD Ray task: the duals made ready (dense, prune tables) again in every block."""
    from mintet.exact.distributed import as_arrays

    return as_arrays(_core.price_many(points, rows, W, present=present, threads=1, first_lo=lo, first_hi=hi, **args))


class _OldPool:
    """RayPricing's scan as it was: one task per block, each making the duals ready for itself."""

    def __init__(self, pool):
        self.pool, self.tasks = pool, pool.tasks
        self._remote = pool.ray.remote(num_cpus=1, max_retries=2)(_old_block)

    def scan(self, Mo, rows, W, present, args):
        ray = self.pool.ray
        refs = [ray.put(x) for x in (Mo.points, rows, W, present)]
        return ray.get([self._remote.remote(*refs, args, lo, hi) for lo, hi in pricing.blocks(Mo, self.tasks)])


def bench_ray(a) -> None:
    """In-process (one thread) against Ray, in one run, each after a warm-up scan: OLD (each task makes
    the duals ready) and NEW (each worker once per scan); both merged by the NEW merge, whose time
    against the OLD one is printed after."""
    from mintet.exact.distributed import RayPricing

    print("n,path,workers,tasks,scan_s,speedup,identical,load1")
    with RayPricing(workers=a.workers or None, tasks=a.tasks or None) as pool:
        old_pool = _OldPool(pool)
        for n in a.n:
            pb = prepare(sphere(n, a.seed))
            Mo = M.model(pb)
            e = _dual(Mo, np.random.default_rng(a.seed), 1.0)
            k = min(100_000, 3 * n * n)
            t0 = time.perf_counter()
            one = pricing.price(Mo, e, None, k, 1, threads=1)
            base = time.perf_counter() - t0
            print(f"{n},in-process,1,1,{base:.2f},1.00,-,{_load()}", flush=True)
            for name, ex in (("OLD ray", old_pool), ("NEW ray", pool)) * a.repeat:
                pricing.price(Mo, e, None, k, 1, executor=ex)  # warm the workers (imports, object store)
                t0 = time.perf_counter()
                got = pricing.price(Mo, e, None, k, 1, executor=ex)
                dt = time.perf_counter() - t0
                same = got.numerator == one.numerator and np.array_equal(got.best, one.best)
                print(f"{n},{name},{pool.workers},{pool.tasks},{dt:.2f},{base / dt:.2f},{same},{_load()}", flush=True)
            # The driver's merge of the blocks' candidates: OLD a lexsort of all of them, NEW a partition.
            r, w = pricing.effective(Mo, e)
            parts = pool.scan(Mo, [r], [w], np.zeros(0, np.int64), dict(ones=[e.one], k_best=[k], tol=[1],
                                                                        threshold=None, prune=True))
            best = np.concatenate([p["best"][0] for p in parts])
            cost = np.concatenate([p["best_cost"][0] for p in parts])
            t0 = time.perf_counter()
            old = np.sort(best[np.lexsort((best, cost))[:k]])
            t1 = time.perf_counter()
            new = np.sort(pricing._k_smallest(cost, best, k))
            t2 = time.perf_counter()
            print(f"{n},merge of {len(best)} candidates: OLD lexsort {t1 - t0:.3f} s, NEW partition {t2 - t1:.3f} s, "
                  f"same {np.array_equal(old, new)}", flush=True)


# The solver's settings compared by ``solve --settings``: old = PDLP on the whole master (before the
# masters dropped the columns a one-sided triangle row forces to 0) and the eight scalings of each
# master's dual that every round priced before (a module constant of the solver, set here per run).
# narrow / wider: the new settings with 100,000 columns added a round (the solver before 250,000) or 500,000.
_NEW = dict(reduce=True, thetas=(1.0, 0.999, 0.9, 0.75, 0.5), per_round=250_000)
_SETTINGS = {"old": dict(reduce=False, thetas=(1.0, 0.9999, 0.999, 0.99, 0.97, 0.9, 0.75, 0.5), per_round=100_000),
             "narrow": {**_NEW, "per_round": 100_000}, "new": _NEW, "wider": {**_NEW, "per_round": 500_000}}


def bench_solve(a) -> None:
    from mintet.exact import solve as SOLVE
    from mintet.exact import solve_exact
    from mintet.exact.distributed import RayPricing

    pool = RayPricing(workers=a.workers) if a.workers else None
    print("n,seed,start,settings,status,tetrahedra,lower_bound,gap,gap_pct,lp_bound,seconds,seed_s,master_s,pricing_s,mip_s,rounds,"
          "master_columns,cpu_s,load1")
    try:
        for n, s, start, setting in ((n, s, st, se) for n in a.n for s in a.seeds for st in a.starts
                                     for se in a.settings):
            t0, c0 = time.perf_counter(), time.process_time()

            def rose(t, b, tets, n=n, s=s):
                print(f"#history n={n} seed={s} t={t:.1f}s bound={float(b):.4f} incumbent={tets} load={_load()}",
                      flush=True)
                if a.history:
                    _append(a.history, f"{n},{s},{t:.1f},{float(b):.4f},{tets},{_load()}")

            kw = dict(_SETTINGS[setting])
            SOLVE._THETAS = kw.pop("thetas")
            SOLVE._COLUMNS_PER_ROUND = kw.pop("per_round")
            r = solve_exact(sphere(n, s), time_limit=a.time_limit, verbose=a.verbose, bound_only=a.bound_only,
                            threads=a.threads, executor=pool, on_bound=rose, warm=start == "warm", **kw)
            tm = r.timings
            gap = r.tetrahedra - r.lower_bound
            print(f"{n},{s},{start},{setting},{r.status},{r.tetrahedra},{r.lower_bound},{gap},{100 * gap / r.lower_bound:.2f},"
                  f"{r.lp_bound:.4f},{time.perf_counter() - t0:.1f},{tm.get('seed', 0):.1f},"
                  f"{tm.get('master', 0):.1f},{tm.get('pricing', 0):.1f},{tm.get('mip', 0):.1f},{r.lp_rounds},"
                  f"{r.columns},{time.process_time() - c0:.1f},{_load()}", flush=True)
    finally:
        if pool is not None:
            pool.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["pricing", "round", "ray", "solve"])
    ap.add_argument("--n", type=int, nargs="+", default=[100, 150])
    ap.add_argument("--seed", type=int, default=1201, help="pricing / ray: the sphere set's seed")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1201], help="solve: the sphere sets' seeds")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--workers", type=int, default=0, help="ray: Ray CPUs (default 2); solve: price on Ray")
    ap.add_argument("--tasks", type=int, default=0, help="ray: blocks a scan is split into (default 4 per worker)")
    ap.add_argument("--repeat", type=int, default=1, help="ray: OLD and NEW this many times, alternating")
    ap.add_argument("--time-limit", type=float, default=600.0)
    ap.add_argument("--bound-only", action="store_true", help="solve: the anytime bound only (no MIP)")
    ap.add_argument("--no-old", action="store_true", help="pricing: skip the numpy scan")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--starts", nargs="+", choices=["cold", "warm"], default=["warm"],
                    help="solve: PDLP's masters from scratch (cold, the old path) and/or from the last one (warm)")
    ap.add_argument("--settings", nargs="+", choices=sorted(_SETTINGS), default=["new"],
                    help="solve: the solver's settings, old (whole masters to PDLP, 8 scalings) and/or new")
    ap.add_argument("--history", metavar="FILE", help="solve: append the bound's history (CSV) to FILE")
    a = ap.parse_args()
    if a.what == "ray":
        a.workers = a.workers or 2
    {"pricing": bench_pricing, "round": bench_round, "ray": bench_ray, "solve": bench_solve}[a.what](a)


if __name__ == "__main__":
    main()
