"""The batch runner, old against new in one run: per-job overhead, Ray, files, resume and table times.

    python tests/bench/bench_runner.py                       # old = the merge base with main, 2000 jobs, 2 Ray workers
    python tests/bench/bench_runner.py --huge 100000         # also the new code at 10^5 jobs
    python tests/bench/bench_runner.py --old-rev HEAD~5 --skip-ray
    python tests/bench/bench_runner.py --ray-lock /tmp/mintet-ray.lock   # a shared machine: one Ray at a time
    python tests/bench/bench_runner.py --suites medium --skip-old --ceiling   # what two cores can give at all

Suites (written to a scratch folder, like every result folder here):

- ``small``: sphere n = 12, N/2 sets x {pulling baseline, local search of 200
  flips}: each job's own work is about a millisecond, so what is left is the runner's;
- ``medium``: sphere n = 30, N/2 sets x {local search of 16,000 flips from rp and
  from op}: jobs of some 20 ms, where 2 Ray workers should beat one process.

Every measurement is a fresh interpreter running one command of one code
version: ``new`` is this checkout (the running interpreter), ``old`` a
scratch ``git worktree`` of ``--old-rev`` (default: where this branch left
main) with its own compiled core (built from its sources; ``--old-core copy`` copies this build's in,
quicker but unfaithful once the core's functions have changed), imported by an interpreter that cannot see this checkout (so its
Ray workers run the old code too).  A run's *overhead per job* is its wall
time minus the sum of its jobs' own ``seconds`` (which include building each
point set), over the jobs; Ray's own start (``ray.init``) and stop
(``ray.shutdown``) are timed inside the same run.  *Resume* is a rerun with
nothing left to do, *table* is ``mintet table DIR``: both as the whole command
and as the call inside it (after imports).  *A private Ray* is
``ray_session(workers=W)`` alone: its start, a first round of W tasks, its
stop, in each code version (the median of ``--ray-starts``).  Nothing is written outside the
scratch folder unless ``--out FILE`` is given (the printed report, as text).
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SMALL = """
name = "small"
seed = 1
[[instances]]
kind = "sphere"
n = [12]
sets = {sets}
[methods.pulling]
kind = "baseline"
baseline = "pulling"
report = "one"
[methods.ls]
kind = "local_search"
init = "rp"
flips = 200
"""

MEDIUM = """
name = "medium"
seed = 2
[[instances]]
kind = "sphere"
n = [30]
sets = {sets}
[methods.ls_rp]
kind = "local_search"
init = "rp"
flips = 16000
[methods.ls_op]
kind = "local_search"
init = "op"
flips = 16000
"""

# One run of a suite inside a fresh interpreter; Ray's start and stop timed where they happen.
RUN = textwrap.dedent("""
    import json, sys, time
    t0 = time.perf_counter()
    from mintet.islands.runner import run_suite
    from mintet.islands.store import read_runs_table
    imported = time.perf_counter() - t0
    ray_s = {"init": 0.0, "shutdown": 0.0}
    if sys.argv[3] == "ray":
        import ray
        def timed(name, fn):
            def call(*a, **k):
                t = time.perf_counter()
                try:
                    return fn(*a, **k)
                finally:
                    ray_s[name] += time.perf_counter() - t
            return call
        ray.init, ray.shutdown = timed("init", ray.init), timed("shutdown", ray.shutdown)
    kw = dict(executor=sys.argv[3], progress=False, resume=sys.argv[5] == "resume")
    if sys.argv[3] == "ray":
        kw["workers"] = int(sys.argv[4])
    t = time.perf_counter()
    s = run_suite(sys.argv[1], sys.argv[2], **kw)
    wall = time.perf_counter() - t
    secs = sum(x or 0.0 for x in read_runs_table(sys.argv[2]).column("seconds").to_pylist()) if s.ran else 0.0
    print(json.dumps(dict(wall=wall, job_seconds=secs, ran=s.ran, total=s.total, failed=s.failed, imported=imported,
                          lane=getattr(s, "while_starting", 0),
                          ray_init=ray_s["init"], ray_shutdown=ray_s["shutdown"])))
""")

# The table of a folder inside a fresh interpreter: imports, then the call `mintet table` makes.
TABLE = textwrap.dedent("""
    import json, sys, time
    t0 = time.perf_counter()
    from mintet.islands.frames import load_runs
    from mintet.islands.tables import render, table
    imported = time.perf_counter() - t0
    t = time.perf_counter()
    text = render(table(load_runs(sys.argv[1])))
    print(json.dumps(dict(call=time.perf_counter() - t, imported=imported, lines=len(text.splitlines()))))
""")


# Ray's own start and stop as a command pays them: ray_session(workers=W), a first round of W tasks, the stop.
RAY_START = textwrap.dedent("""
    import contextlib, json, sys, time
    try:
        from mintet.raysession import ray_session
    except ImportError:  # an older revision: its runner's own way of starting Ray
        try:
            from mintet.islands.executors import ray_session
        except ImportError:
            from mintet.islands.runner import _RayPool

            @contextlib.contextmanager
            def ray_session(workers):
                pool = _RayPool(None, workers)
                try:
                    yield pool.ray
                finally:
                    pool.close()
    w = int(sys.argv[1])
    t = time.perf_counter()
    with ray_session(workers=w) as ray:
        start = time.perf_counter() - t
        f = ray.remote(lambda: 1)
        t = time.perf_counter()
        ray.get([f.remote() for _ in range(w)])
        first = time.perf_counter() - t
        t = time.perf_counter()
    stop = time.perf_counter() - t
    print(json.dumps(dict(start=start, first=first, stop=stop)))
""")


class Code:
    """One code version: how to start an interpreter that imports it."""

    def __init__(self, name: str, python: str, env: dict[str, str]):
        self.name, self.python, self.env = name, python, env

    def run(self, *args: str, timeout: float = 7200) -> subprocess.CompletedProcess:
        # Not from the repository's folder: '' first on sys.path would import this checkout's mintet.
        done = subprocess.run([self.python, *args], capture_output=True, text=True, env=self.env, timeout=timeout,
                              cwd=tempfile.gettempdir())
        if done.returncode != 0:
            what = "a script" if args[0] == "-c" else " ".join(args[:3])
            raise SystemExit(f"{self.name}: {what} failed:\n{done.stderr[-3000:]}")
        return done

    def json(self, script: str, *args: str) -> dict:
        return json.loads(self.run("-c", script, *args).stdout.strip().splitlines()[-1])

    def command(self, *args: str) -> float:
        """Wall seconds of ``mintet ARGS`` as a user runs it (a fresh interpreter, imports included)."""
        t = time.perf_counter()
        self.run("-m", "mintet.cli.main", *args)
        return time.perf_counter() - t


def _old_core(tree: Path, scratch: Path, how: str) -> None:
    """The compiled core into ``tree``'s mintet/: built from ``tree``'s own sources ("build": the old
    Python then drives the core it was written for), or this build's copied in ("copy": quicker, but the
    old Python may call a core whose functions have changed meaning since)."""
    import mintet._core

    if how == "copy":
        shutil.copy(mintet._core.__file__, tree / "mintet")
        return
    wheels = scratch / "old-wheel"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                    str(wheels), str(tree)], check=True, capture_output=True)
    with zipfile.ZipFile(next(wheels.glob("*.whl"))) as whl:
        so = next(m for m in whl.namelist() if m.startswith("mintet/_core") and m.endswith(".so"))
        (tree / "mintet" / Path(so).name).write_bytes(whl.read(so))


def _old_code(rev: str, scratch: Path, core: str = "build") -> Code:
    """``rev`` checked out beside this one, with its compiled core (see _old_core), seen by an interpreter of its own."""
    tree = scratch / "old-tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev], check=True,
                   capture_output=True)
    _old_core(tree, scratch, core)
    for pkg in ("islands", "cli"):  # the installed layout: mintet.islands, mintet.cli
        if not (tree / "mintet" / pkg).exists():
            (tree / "mintet" / pkg).symlink_to(Path("..") / pkg)
    # A virtual environment that sees this one's packages but not its editable mintet (nor do its Ray workers).
    venv = scratch / "old-venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = next(p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir())
    (next((venv / "lib").glob("python*")) / "site-packages" / "deps.pth").write_text(site + "\n")
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return Code(f"old ({rev})", str(venv / "bin" / "python"), env)


def _files(folder: Path) -> int:
    return sum(1 for p in folder.rglob("*") if p.is_file())


@contextlib.contextmanager
def _holding(lock: Path | None):
    """``lock`` held (flock) for the block: a shared machine runs one Ray at a time."""
    if lock is None:
        yield
        return
    with open(lock, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _measure(code: Code, toml: Path, out: Path, executor: str, workers: int, resume_and_table: bool,
             lock: Path | None = None) -> dict:
    with _holding(lock if executor == "ray" else None):
        load = _load()  # once the lock is held: the load the run itself meets
        r = code.json(RUN, str(toml), str(out), executor, str(workers), "fresh")
    r["load"] = load
    r["overhead_ms"] = 1e3 * (r["wall"] - r["job_seconds"]) / max(r["ran"], 1)
    r["files"] = _files(out)
    if resume_and_table:
        r["resume_call"] = code.json(RUN, str(toml), str(out), "local", "1", "resume")["wall"]
        r["resume_command"] = code.command("run", str(toml), "--out", str(out), "--executor", "local")
        t = code.json(TABLE, str(out))
        r["table_call"], r["table_imports"] = t["call"], t["imported"]
        r["table_command"] = code.command("table", str(out))
    return r


def _pair(code: Code, toml: Path, scratch: Path, suite: str) -> dict:
    """Two in-process runs of the suite at once (two interpreters, two folders): what two cores do here.

    Against one in-process run it is the machine's own parallel speed-up S, so
    no executor on its two cores can take less than 1/S of the in-process time.
    """
    load = _load()
    t = time.perf_counter()
    procs = [subprocess.Popen([code.python, "-c", RUN, str(toml), str(scratch / f"{suite}-pair{i}"), "local", "1",
                               "fresh"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=code.env,
                              cwd=tempfile.gettempdir()) for i in range(2)]
    outs = [p.communicate() for p in procs]
    wall = time.perf_counter() - t
    for p, (_, err) in zip(procs, outs):
        if p.returncode != 0:
            raise SystemExit(f"{code.name}: a paired in-process run failed:\n{err[-3000:]}")
    return dict(wall=wall, load=load)


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _row(label: str, values: list, fmt: str) -> str:
    cells = [("-" if v is None else format(v, fmt)) for v in values]
    return f"{label:<42}" + "".join(f"{c:>22}" for c in cells)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2000, help="jobs of the small and medium suites [2000]")
    ap.add_argument("--huge", type=int, default=0, help="also the small suite at this many jobs (new code; e.g. 100000)")
    ap.add_argument("--huge-old", action="store_true", help="run the old code at --huge jobs too (slow)")
    ap.add_argument("--workers", type=int, default=2, help="Ray workers [2]")
    ap.add_argument("--old-rev", default=None,
                    help="the old code: a git revision of this repository [the merge base of HEAD and main]")
    ap.add_argument("--suites", default="small,medium", help="which of the suites small, medium [both]")
    ap.add_argument("--skip-ray", action="store_true", help="in-process runs only")
    ap.add_argument("--old-core", choices=["build", "copy"], default="build",
                    help="the old code's compiled core: built from its own sources [build], or this one's copied in")
    ap.add_argument("--skip-old", action="store_true", help="the new code only")
    ap.add_argument("--out", type=Path, help="also write the report to this file")
    ap.add_argument("--ray-starts", type=int, default=3, help="private Ray starts timed per code version [3]")
    ap.add_argument("--ray-lock", type=Path, help="hold this file's flock around every Ray run (a shared machine)")
    ap.add_argument("--ceiling", action="store_true",
                    help="also two in-process runs of each suite at once (new code): the machine's own 2-core speed-up")
    args = ap.parse_args(argv)

    scratch = Path(tempfile.mkdtemp(prefix="bench-runner-"))
    new = Code("new", sys.executable, dict(os.environ))
    codes = [new]
    lines: list[str] = []

    def say(text: str = "") -> None:
        print(text, flush=True)
        lines.append(text)

    try:
        if not args.skip_old:
            rev = args.old_rev or subprocess.run(["git", "-C", str(ROOT), "merge-base", "HEAD", "main"], check=True,
                                                 capture_output=True, text=True).stdout.strip()[:12]
            codes.insert(0, _old_code(rev, scratch, args.old_core))
        say(f"bench_runner: {os.cpu_count()} cores; load at start {_load()}; scratch {scratch}")
        names = [c.name for c in codes]
        suites = {k: v for k, v in {"small": SMALL, "medium": MEDIUM}.items() if k in args.suites.split(",")}
        results: dict[tuple, dict] = {}
        for suite, text in suites.items():
            toml = scratch / f"{suite}.toml"
            toml.write_text(text.format(sets=args.jobs // 2))
            for code in codes:
                for executor in ("local",) + (() if args.skip_ray else ("ray",)):
                    out = scratch / f"{suite}-{code.name.split()[0]}-{executor}"
                    results[suite, code.name, executor] = r = _measure(code, toml, out, executor, args.workers,
                                                                       suite == "small" and executor == "local",
                                                                       args.ray_lock)
                    print(f"  ... {suite} {code.name} {executor}: {r['wall']:.1f} s (load {r['load']})", flush=True)
        for suite in suites:
            say()
            say(f"{suite}: {args.jobs} jobs" + ("" if suite == "small" else f", Ray on {args.workers} workers vs in-process"))
            say(_row("", [f"{n} {e}" for n in names for e in (("local",) + (() if args.skip_ray else ("ray",)))], "s"))
            cols = [results[suite, n, e] for n in names for e in (("local",) + (() if args.skip_ray else ("ray",)))]
            say(_row("wall (s)", [c["wall"] for c in cols], ".1f"))
            say(_row("sum of the jobs' own seconds (s)", [c["job_seconds"] for c in cols], ".1f"))
            say(_row("overhead per job (ms)", [c["overhead_ms"] for c in cols], ".2f"))
            if not args.skip_ray:
                say(_row("of it Ray's start + stop (s)", [c["ray_init"] + c["ray_shutdown"] if c["ray_init"] else None
                                                          for c in cols], ".1f"))
                say(_row("jobs run in the driver while Ray started", [c.get("lane") if c["ray_init"] else None
                                                                      for c in cols], "d"))
                for n in names:
                    loc, ray = results[suite, n, "local"], results[suite, n, "ray"]
                    say(f"  {n}: Ray / in-process wall = {ray['wall'] / loc['wall']:.2f}; without Ray's own start and stop "
                        f"{(ray['wall'] - ray['ray_init'] - ray['ray_shutdown']) / loc['wall']:.2f}"
                        + (" (but jobs ran during the start)" if ray.get("lane") else ""))
            if args.ceiling:
                one = results[suite, new.name, "local"]["wall"]
                pair = _pair(new, scratch / f"{suite}.toml", scratch, suite)
                speed = 2 * one / pair["wall"]
                say(f"  two in-process runs at once ({new.name}, load {pair['load']}): {pair['wall']:.1f} s for "
                    f"2 x {args.jobs} jobs against {one:.1f} s for one: two cores do {speed:.2f}x the work of one "
                    f"here, so no executor on them takes less than {1 / speed:.2f} of the in-process time")
            say(_row("files in the folder", [c["files"] for c in cols], "d"))
            say(_row("load average (1 min) at the start", [float(c["load"].split()[0]) for c in cols], ".2f"))
            if suite == "small":
                loc = [results[suite, n, "local"] for n in names]
                say(_row("resume, nothing to do: the call (s)", [c["resume_call"] for c in loc], ".3f"))
                say(_row("resume, nothing to do: the command (s)", [c["resume_command"] for c in loc], ".2f"))
                say(_row("mintet table: the call (s)", [c["table_call"] for c in loc], ".3f"))
                say(_row("mintet table: the command (s)", [c["table_command"] for c in loc], ".2f"))
                say(_row("  of it importing pandas, tables (s)", [c["table_imports"] for c in loc], ".2f"))
        if not args.skip_ray and args.ray_starts:
            starts = {}
            for code in codes:
                runs = []
                for _ in range(args.ray_starts):
                    with _holding(args.ray_lock):
                        load = os.getloadavg()[0]
                        runs.append(code.json(RAY_START, str(args.workers)) | {"load": load})
                starts[code.name] = runs
            say()
            say(f"a private Ray of {args.workers} workers (ray_session), median of {args.ray_starts} starts")
            say(_row("", names, "s"))
            for label, key in (("start (s)", "start"), ("first round of tasks (s)", "first"), ("stop (s)", "stop"),
                               ("load average (1 min) at the start", "load")):
                say(_row(label, [sorted(r[key] for r in starts[n])[len(starts[n]) // 2] for n in names], ".2f"))
        if args.huge:
            toml = scratch / "huge.toml"
            toml.write_text(SMALL.replace('name = "small"', 'name = "huge"').format(sets=args.huge // 2))
            huge_codes = codes if args.huge_old else [new]
            say()
            say(f"small suite at {args.huge} jobs, in-process")
            hres = []
            for code in huge_codes:
                hres.append(_measure(code, toml, scratch / f"huge-{code.name.split()[0]}", "local", 1, True))
            say(_row("", [c.name for c in huge_codes], "s"))
            for label, key, fmt in (("wall (s)", "wall", ".1f"), ("sum of the jobs' own seconds (s)", "job_seconds", ".1f"),
                                    ("overhead per job (ms)", "overhead_ms", ".2f"), ("files in the folder", "files", "d"),
                                    ("resume, nothing to do: the call (s)", "resume_call", ".2f"),
                                    ("resume, nothing to do: the command (s)", "resume_command", ".2f"),
                                    ("mintet table: the call (s)", "table_call", ".2f"),
                                    ("mintet table: the command (s)", "table_command", ".2f")):
                say(_row(label, [r[key] for r in hres], fmt))
            say(_row("load average (1 min) at the start", [float(r["load"].split()[0]) for r in hres], ".2f"))
        say()
        say(f"load at the end {_load()}")
        if args.out:
            args.out.write_text("\n".join(lines) + "\n")
    finally:
        if not args.skip_old and (scratch / "old-tree").exists():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(scratch / "old-tree")],
                           capture_output=True)
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
