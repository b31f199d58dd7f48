"""Engine benchmark: hull, initializers, verify and random-flip throughput on sphere points.

    python tests/bench_engine.py [--sizes 30 300 3000] [--flips 20000] [--warmup 20000] [--seed 0]

For each n: time of prepare() (validation + exact hull), of random peeling, ordered
peeling (x), pulling (max-degree apex) and scipy's Delaunay (reported only if it passes
the exact certificate), of verify() on the random-peeling result, and the throughput
of flips.mutate (random choice, p32 = 0.5) measured over --flips flips after a
--warmup-flip warm-up on the same tetrahedralization.  Plain text; not collected by
pytest (its name does not start with test_).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mintet import flips
from mintet.errors import InputError
from mintet.initializers import delaunay, ordered_peeling, pulling, random_peeling
from mintet.points import sphere
from mintet.problem import prepare
from mintet.rngs import Stream


def timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def flip_rate(T, stream: Stream, flips_n: int, warmup: int) -> tuple[float, int, int, str]:
    """flips/s of mutate over ``flips_n`` flips after ``warmup`` flips; also edges before/after."""
    flips.ensure_candidates(T)
    for _ in range(warmup):
        if flips.mutate(T, stream, p32=0.5) is None:
            return float("nan"), T.internal_edges, T.internal_edges, "stuck"
    e0 = T.internal_edges
    kinds: dict[str, int] = {}
    t0 = time.perf_counter()
    for _ in range(flips_n):
        k = flips.mutate(T, stream, p32=0.5)
        if k is None:
            break
        kinds[k] = kinds.get(k, 0) + 1
    dt = time.perf_counter() - t0
    done = sum(kinds.values())
    mix = " ".join(f"{k}:{v}" for k, v in sorted(kinds.items()))
    return done / dt if dt > 0 else float("nan"), e0, T.internal_edges, mix


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[30, 300, 3000])
    ap.add_argument("--flips", type=int, default=20000)
    ap.add_argument("--warmup", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-final-verify", action="store_true", help="skip verifying the flipped tetrahedralization")
    args = ap.parse_args()

    prepare(sphere(8, 0))  # imports, scipy and numpy warm

    cols = [
        ("n", 6), ("prepare s", 10), ("RP s", 9), ("OP s", 9), ("pull s", 9), ("Delaunay s", 12),
        ("verify s", 9), ("RP e", 7), ("OP e", 7), ("pull e", 7), ("Del e", 7), ("flips/s", 9),
        ("e warm", 7), ("e end", 7),
    ]
    header = " ".join(f"{name:>{w}}" for name, w in cols)
    print(f"sphere points, seed {args.seed}; flips: mutate(random, p32=0.5), {args.flips} flips after {args.warmup} warm-up flips")
    print("times in seconds (time.perf_counter); e = internal edges (tetrahedra = e + n - 3)")
    print(header)
    print("-" * len(header))
    rates = {}
    notes = []
    for n in args.sizes:
        X = sphere(n, args.seed)
        pr, t_prep = timed(prepare, X)
        rp, t_rp = timed(random_peeling, pr, np.random.default_rng(args.seed))
        op, t_op = timed(ordered_peeling, pr, "x")
        pu, t_pu = timed(pulling, pr)
        try:
            dl, t_dl = timed(delaunay, pr)
            t_dl_s, dl_e = f"{t_dl:.4f}", str(dl.internal_edges)
        except InputError as exc:
            t_dl_s, dl_e = "fails", "-"
            notes.append(f"n={n}: Delaunay not reported: {exc}")
        verdict, t_ver = timed(rp.verify)
        if not verdict:
            notes.append(f"n={n}: random peeling FAILED verify: {verdict.reason}")
        for name, T in (("OP", op), ("pulling", pu)):
            if not T.verify():
                notes.append(f"n={n}: {name} FAILED verify")
        T = rp.copy()
        rate, e_warm, e_end, mix = flip_rate(T, Stream(np.random.default_rng(args.seed + 1)), args.flips, args.warmup)
        rates[n] = rate
        if not args.no_final_verify:
            v = T.verify()
            if not v:
                notes.append(f"n={n}: tetrahedralization after flips FAILED verify: {v.reason}")
        notes.append(f"n={n}: flip mix {mix}")
        row = [
            f"{n}", f"{t_prep:.4f}", f"{t_rp:.4f}", f"{t_op:.4f}", f"{t_pu:.4f}", t_dl_s, f"{t_ver:.4f}",
            f"{rp.internal_edges}", f"{op.internal_edges}", f"{pu.internal_edges}", dl_e, f"{rate:.0f}",
            f"{e_warm}", f"{e_end}",
        ]
        print(" ".join(f"{v:>{w}}" for v, (_, w) in zip(row, cols)), flush=True)
    print()
    for line in notes:
        print(line)
    if len(rates) > 1:
        lo, hi = min(rates), max(rates)
        print(f"flips/s at n={hi} / flips/s at n={lo}: {rates[hi] / rates[lo]:.3f}")


if __name__ == "__main__":
    main()
