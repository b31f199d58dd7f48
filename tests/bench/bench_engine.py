"""Kernel benchmark: random-flip throughput and chromosome cost, the reference kernels beside the compiled core.

    python tests/bench/bench_engine.py [--sizes 30 300 3000 10000] [--warmup 20000]
                                       [--python-flips 20000] [--cpp-flips 1000000] [--seed 0]
                                       [--old-rev REV | --no-old]

For each n (sphere points): the same random-peeling tetrahedralization is
loaded into both kernels, walked --warmup flips (mutate: random choice,
p32 = 0.5) so that candidate orders are not canonical, then timed over a
block of flips -- the reference (mintet.reference.flips) calling mutate per
flip, the compiled one in one call (Tetra.walk, no Python between flips).
Also: one chromosome's copy time and its memory (reference: tracemalloc over
building it; compiled: the bytes of its tables), and a final exact verify of
both walks.  OLD: the compiled walk of --old-rev (default: the merge base
with main), its core built once into a scratch folder beside this one
(see old_code) and run in a child interpreter at each n right after NEW, so
both meet the same load.  The machine's load is printed before and after.
Plain text; not collected by pytest (figures, never timed tests).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from mintet.chromosome import chromosome, core_rng, placing_tets
from mintet.points import sphere
from mintet.problem import prepare
from mintet.reference import flips
from mintet.reference.tetra import Tetrahedralization
from mintet.reference.verify import verify
from mintet.rngs import Stream


ROOT = Path(__file__).resolve().parents[2]


def old_code(rev: str | None = None) -> tuple[str, dict[str, str], str]:
    """An interpreter that imports ``rev``'s mintet with its own compiled core: (python, env, rev).

    The tree and its core are built once into ``$TMPDIR/mintet-oldcore-REV``
    (cmake on ``mintet/core``, the compile holding both cores for minutes), and
    reused by later runs; a virtual environment sees this one's packages but
    not its editable mintet.
    """
    rev = rev or subprocess.run(["git", "-C", str(ROOT), "merge-base", "HEAD", "main"], check=True,
                                capture_output=True, text=True).stdout.strip()
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], check=True, capture_output=True,
                         text=True).stdout.strip()
    home = Path(tempfile.gettempdir()) / f"mintet-oldcore-{rev}"
    tree, build, venv = home / "tree", home / "build", home / "venv"
    if not list((tree / "mintet").glob("_core*.so")):
        shutil.rmtree(home, ignore_errors=True)
        tree.mkdir(parents=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
        for pkg in ("islands", "cli"):  # the installed layout: mintet.islands, mintet.cli
            if not (tree / "mintet" / pkg).exists():
                (tree / "mintet" / pkg).symlink_to(Path("..") / pkg)
        subprocess.run(["cmake", "-S", str(tree / "mintet" / "core"), "-B", str(build), "-DMINTET_STUBS=OFF",
                        f"-DPython_EXECUTABLE={sys.executable}"], check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(build), "-j2"], check=True, capture_output=True)
        for so in build.glob("_core*.so"):
            shutil.copy(so, tree / "mintet")
    if not (venv / "bin" / "python").exists():
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
        site = next(p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir())
        (next((venv / "lib").glob("python*")) / "site-packages" / "deps.pth").write_text(site + "\n")
    return str(venv / "bin" / "python"), {**os.environ, "PYTHONPATH": str(tree)}, rev


def run_old(python: str, env: dict[str, str], script: str, *args: str) -> dict:
    """``script --child ARGS`` in the old interpreter; its last line, parsed as JSON."""
    done = subprocess.run([python, script, "--child", *args], capture_output=True, text=True, env=env,
                          cwd=tempfile.gettempdir(), check=False)
    if done.returncode != 0:
        raise SystemExit(f"the old code failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def reference(pr, tets) -> Tetrahedralization:
    T = Tetrahedralization(pr, tets)
    flips.ensure_candidates(T)
    return T


def python_rate(pr, tets, warmup: int, count: int, seed: int):
    reference(pr, tets)  # the problem's shared sign caches fill once, outside the measure
    tracemalloc.start()
    T = reference(pr, tets)
    mem = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    s = Stream(np.random.default_rng(seed))
    for _ in range(warmup):
        flips.mutate(T, s, p32=0.5)
    t0 = time.perf_counter()
    done = sum(flips.mutate(T, s, p32=0.5) is not None for _ in range(count))
    rate = done / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    for _ in range(20):
        T.copy()
    copy = (time.perf_counter() - t0) / 20
    return rate, copy, mem, T


def cpp_rate(pr, tets, warmup: int, count: int, seed: int):
    C = chromosome(pr, tets)
    r = core_rng(np.random.default_rng(seed))
    C.walk(r, warmup)
    t0 = time.perf_counter()
    done = C.walk(r, count)
    rate = done / (time.perf_counter() - t0)
    reps = 200 if pr.n <= 3000 else 20
    t0 = time.perf_counter()
    for _ in range(reps):
        C.copy()
    copy = (time.perf_counter() - t0) / reps
    return rate, copy, C.memory(), C


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[30, 300, 3000, 10000])
    ap.add_argument("--warmup", type=int, default=20000)
    ap.add_argument("--python-flips", type=int, default=20000)
    ap.add_argument("--cpp-flips", type=int, default=1000000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--old-rev", default=None, help="the OLD code: a git revision [the merge base with main]")
    ap.add_argument("--no-old", action="store_true", help="skip the OLD column")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:  # in the old interpreter: the compiled walk at one n, as JSON
        n = args.sizes[0]
        pr = prepare(sphere(n, args.seed))
        tets = placing_tets(pr, np.random.default_rng(args.seed).permutation(n))
        rate, copy, mem, C = cpp_rate(pr, tets, args.warmup, args.cpp_flips, args.seed + 1)
        print(json.dumps({"rate": rate, "copy": copy, "edges": int(C.internal_edges)}))
        return
    old = None if args.no_old else old_code(args.old_rev)

    cols = [("n", 6), ("python flips/s", 15), ("OLD cpp flips/s", 16), ("cpp flips/s", 13), ("ratio", 7),
            ("python copy ms", 15), ("OLD copy ms", 12), ("cpp copy ms", 12), ("python KiB", 11), ("cpp KiB", 9),
            ("e start", 8), ("verified", 9)]
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} cpus)")
    print(f"sphere points, seed {args.seed}; mutate(random, p32=0.5) after {args.warmup} warm-up flips;")
    print(f"python (reference): {args.python_flips} flips, one call each; cpp: {args.cpp_flips} flips in one call")
    if old:
        print(f"OLD: the compiled walk of {old[2]} (a child interpreter, right after NEW at each n)")
    header = " ".join(f"{name:>{w}}" for name, w in cols)
    print(header)
    print("-" * len(header))
    rates: dict[str, dict[int, float]] = {"python": {}, "OLD cpp": {}, "cpp": {}}
    for n in args.sizes:
        pr = prepare(sphere(n, args.seed))
        order = np.random.default_rng(args.seed).permutation(n)
        tets = placing_tets(pr, order)  # the same tets as the reference placing (tested)
        py, py_copy, py_mem, T = python_rate(pr, tets, args.warmup, args.python_flips, args.seed + 1)
        cc, cc_copy, cc_mem, C = cpp_rate(pr, tets, args.warmup, args.cpp_flips, args.seed + 1)
        rates["python"][n], rates["cpp"][n] = py, cc
        o = {"rate": float("nan"), "copy": float("nan")}
        if old:
            o = run_old(old[0], old[1], __file__, "--sizes", str(n), "--warmup", str(args.warmup), "--cpp-flips",
                        str(args.cpp_flips), "--seed", str(args.seed))
            if o["edges"] != C.internal_edges:  # the same walk: the same chromosome at its end
                raise SystemExit(f"OLD and NEW walks differ at n = {n}")
            rates["OLD cpp"][n] = o["rate"]
        ok = verify(pr, T.tet_array()).ok and verify(pr, C.tet_array()).ok
        row = [n, f"{py:,.0f}", f"{o['rate']:,.0f}", f"{cc:,.0f}", f"{cc / py:.0f}x", f"{py_copy * 1e3:.3f}",
               f"{o['copy'] * 1e3:.4f}", f"{cc_copy * 1e3:.4f}", f"{py_mem / 1024:,.0f}", f"{cc_mem / 1024:,.0f}",
               len(tets) - n + 3, "yes" if ok else "NO"]
        print(" ".join(f"{str(v):>{w}}" for v, (_, w) in zip(row, cols)), flush=True)
    lo, hi = min(args.sizes), max(args.sizes)
    if lo != hi:
        for eng in ("python", "OLD cpp", "cpp"):
            if rates[eng]:
                print(f"{eng}: flips/s at n={hi} / at n={lo}: {rates[eng][hi] / rates[eng][lo]:.2f}")
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
