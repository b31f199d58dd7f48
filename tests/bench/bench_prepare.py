"""Benchmark of preparation and verification on sphere points: the local hull check against the former all-pairs one.

    python tests/bench/bench_prepare.py [--sizes 1000 10000 100000] [--old-max 10000] [--repeat 3] [--seed 1]

For each n: wall time and peak memory of prepare() (check_points, Qhull, the
exact certificate, polygons, exact volume), and of verify() on the pulling
tetrahedralization (max-degree apex), new and old side by side with the ratio.
"old" is the code before the local check, kept in tests/prepare_oracle.py:
the all-pairs facet/point sign matrix in prepare, the list-based volume in
verify.  Old prepare is run only up to --old-max points (at n = 100,000 its
sign matrix alone would be 2n x n bytes = 20 GB); old verify runs on the new
problem (its hull is identical, see tests/test_hull.py).

Every measurement runs in a fresh subprocess: time is the best of --repeat
calls without tracing; "peak" is tracemalloc's peak over one more traced call
(numpy buffers and Python objects allocated by the call), "rss" the
subprocess's maximum resident set size (interpreter, imports and input
included).  The machine's load average is printed before and after: figures
taken under load are slower than on an idle machine.  Plain text; not
collected by pytest.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc

# tests/, where prepare_oracle.py is
HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _measure(impl: str, what: str, n: int, seed: int, repeat: int) -> dict:
    """Run in the child: time and peak memory of one prepare or verify call."""
    sys.path.insert(0, HERE)
    import numpy as np

    from mintet.initializers import pulling
    from mintet.points import sphere

    if impl == "new":
        from mintet.problem import prepare
        from mintet.reference.verify import verify
    else:
        from prepare_oracle import prepare, verify  # type: ignore[no-redef]
    from mintet.problem import prepare as new_prepare

    P = sphere(n, seed)
    prepare(sphere(50, seed))  # imports (scipy's Qhull) and first-call costs out of the timing
    if what == "prepare":
        def call():
            return prepare(P)
    else:
        pr = new_prepare(P)
        tets = pulling(pr).tet_array()

        def call():
            v = verify(pr, tets)
            assert v.ok, v.reason
            return v
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = call()
        best = min(best, time.perf_counter() - t0)
        del out
    tracemalloc.start()
    call()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    extra = {"tets": int(len(tets))} if what == "verify" else {}
    return {"seconds": best, "peak": peak, "rss": rss, **extra}


def _child(impl: str, what: str, n: int, seed: int, repeat: int) -> dict | None:
    cmd = [sys.executable, os.path.abspath(__file__), "--child", impl, what, str(n), str(seed), str(repeat)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        print(f"  {impl} {what} n={n} failed: {res.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
        return None
    return json.loads(res.stdout.strip().splitlines()[-1])


def _mb(x: float) -> str:
    return f"{x / 2**20:8.1f}"


def _row(label: str, new: dict | None, old: dict | None) -> str:
    def cell(m):
        return f"{m['seconds']:8.3f} s {_mb(m['peak'])} MB {_mb(m['rss'])} MB" if m else f"{'-':>8}   {'-':>8}    {'-':>8}   "

    ratio = f"{old['seconds'] / new['seconds']:7.1f}x  {old['peak'] / max(new['peak'], 1):6.1f}x" if new and old else ""
    return f"{label:<24}{cell(new)}   {cell(old)}   {ratio}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--old-max", type=int, default=10000, help="largest n for the old all-pairs prepare")
    ap.add_argument("--repeat", type=int, default=3, help="timing runs per measurement (best is shown)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} cpus)")
    print(f"{'':<24}{'new: time, peak (tracemalloc), rss':<42}{'old':<42}old/new: time, peak")
    for n in args.sizes:
        rep = args.repeat if n <= 10000 else 1
        for what in ("prepare", "verify"):
            new = _child("new", what, n, args.seed, rep)
            old = _child("old", what, n, args.seed, rep) if (what == "verify" or n <= args.old_max) else None
            label = f"{what} n={n}" + (f" t={new['tets']}" if what == "verify" and new else "")
            print(_row(label, new, old), flush=True)
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        impl, what, n, seed, repeat = sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
        print(json.dumps(_measure(impl, what, n, seed, repeat)))
    else:
        main()
