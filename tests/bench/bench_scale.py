"""Scale: the stacked generator and the memetic defaults at large n, OLD (main before this change) beside NEW.

OLD is ``mintet/points.py`` of commit e5c7a3b loaded from git into a scratch
module (its stacked generator tests every new point against every facet);
NEW is the installed one (a Fenwick tree of facet areas and exact checks
against the chosen facet and its three neighbours).  Both are timed on the
same sizes in one run; the sizes OLD takes beyond a minute are skipped.  The
memetic defaults are printed for both (they are what ``for_n`` computes, not
timings).  Writes nothing.

    python tests/bench/bench_scale.py
    python tests/bench/bench_scale.py --sizes 1000 4000 100000 --old-max 4000
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

from mintet.memetic import MemeticConfig
from mintet.points import stacked

OLD = "e5c7a3b"
ROOT = Path(__file__).resolve().parents[2]


def _old_points():
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{OLD}:mintet/points.py"], check=True,
                         capture_output=True, text=True).stdout
    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"mintet_points_{OLD}.py"
    path.write_text(src.replace("from . import solids", "from mintet import solids"))  # a scratch module has no package
    spec = importlib.util.spec_from_file_location(f"mintet_points_{OLD}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _old_sized(n: int) -> tuple[int, int]:
    """The memetic defaults before: 300 n steps up to 4 n^2 (no cap), 200 generations at every n."""
    return min(300 * n, max(1000, 4 * n * n)), 200


def _load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 10000, 100000])
    ap.add_argument("--old-max", type=int, default=4000, help="largest n given to OLD (it is quadratic)")
    args = ap.parse_args(argv)
    old = _old_points()
    stacked(10, 0), old.stacked(10, 0)  # imports and caches warm
    print(f"stacked generation, seconds (load {_load()} at start)\n")
    print("| n | OLD s | NEW s | load |\n| ---: | ---: | ---: | ---: |")
    for n in args.sizes:
        t = time.perf_counter()
        stacked(n, 0)
        new_s = time.perf_counter() - t
        old_s = "–"
        if n <= args.old_max:
            t = time.perf_counter()
            old.stacked(n, 0)
            old_s = f"{time.perf_counter() - t:.2f}"
        print(f"| {n} | {old_s} | {new_s:.2f} | {_load()} |", flush=True)
    print("\nmemetic defaults per population (improve = annealing steps per child)\n")
    print("| n | OLD improve | OLD generations | NEW improve | NEW generations |\n| ---: | ---: | ---: | ---: | ---: |")
    for n in (100, 1000, 2000, 5000, 10000, 100000):
        c = MemeticConfig().resolved(n)
        oi, og = _old_sized(n)
        print(f"| {n} | {oi} | {og} | {c.improve} | {c.generations} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
