"""Mutation testing of the compiled core: single-line C++ mutants, each built in a scratch copy.

The C++ half of tests/mutation.py (its docstring says what a mutant is, how
the sample is drawn and what is needed); ``python tests/mutation.py core``
runs :func:`core_main` with the forked runner of that script.
"""

from __future__ import annotations

import importlib.util
import json
import random
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CORE_FILES = ("tetra.cpp", "crossover.cpp", "mutation.cpp", "population.cpp", "ga.cpp", "anneal.cpp", "memetic.cpp",
              "localsearch.cpp", "predicates.cpp")
CORE_TESTS = ["tests/test_core.py", "tests/test_flips_core.py", "tests/test_crossover_core.py", "tests/test_ga.py",
              "tests/test_memetic.py"]

# One operator between spaces (the sources' style: templates and includes have none), longest first.
_CPP_BINARY = re.compile(r"(?<= )(<=|>=|==|!=|&&|\|\||\+=|-=|<|>|\+|-)(?= )")
_CPP_SWAP = {"<": "<=", "<=": "<", ">": ">=", ">=": ">", "==": "!=", "!=": "==", "&&": "||", "||": "&&",
             "+": "-", "-": "+", "+=": "-=", "-=": "+="}
_CPP_NOT = re.compile(r"(?<![\w)\]!=<>])!(?!=)")
_CPP_INT = re.compile(r"(?<![\w.])(\d+)(?=[uUlL]*(?![\w.]))")
_CPP_WORD = re.compile(r"\b(true|false|break;|continue;)")


def _cpp_code(lines: list[str]) -> list[str]:
    """Each line with comments and string/char literals blanked (same length), preprocessor lines blank."""
    out, in_block = [], False
    for line in lines:
        chars = list(line)
        i, quote = 0, None
        while i < len(chars):
            two = line[i:i + 2]
            if in_block:
                if two == "*/":
                    chars[i] = chars[i + 1] = " "
                    in_block = False
                    i += 2
                    continue
                chars[i] = " "
            elif quote:
                if line[i] == "\\":
                    chars[i] = " "
                    if i + 1 < len(chars):
                        chars[i + 1] = " "
                    i += 2
                    continue
                if line[i] == quote:
                    quote = None
                else:
                    chars[i] = " "
            elif two == "//":
                chars[i:] = " " * (len(chars) - i)
                break
            elif two == "/*":
                chars[i] = chars[i + 1] = " "
                in_block = True
                i += 2
                continue
            elif line[i] in "\"'":
                quote = line[i]
            i += 1
        code = "".join(chars)
        out.append("" if code.lstrip().startswith(("#", "static_assert")) else code)
    return out


@dataclass
class CoreMutant:
    index: int
    file: str
    line: int
    op: str
    text: str  # the original line
    after: str  # the mutated line


def core_mutants(files=CORE_FILES) -> list[CoreMutant]:
    """Every single-line mutant of the core sources, in file and line order."""
    out: list[CoreMutant] = []
    for name in files:
        lines = (ROOT / "mintet" / "core" / name).read_text().splitlines()
        for no, (line, code) in enumerate(zip(lines, _cpp_code(lines)), start=1):
            edits = []
            for m in _CPP_BINARY.finditer(code):
                edits.append((m.start(), m.end(), _CPP_SWAP[m.group(1)], f"{m.group(1)} -> {_CPP_SWAP[m.group(1)]}"))
            for m in _CPP_NOT.finditer(code):
                edits.append((m.start(), m.end(), "", "drop !"))
            for m in _CPP_INT.finditer(code):
                v = int(m.group(1))
                for w in ([v + 1, v - 1] if v else [1]):
                    edits.append((m.start(1), m.end(1), str(w), f"int {v} -> {w}"))
            for m in _CPP_WORD.finditer(code):
                w = m.group(1)
                alt = {"true": "false", "false": "true"}.get(w, ";")
                edits.append((m.start(1), m.end(1), alt, f"{w} -> {alt}"))
            for a, b, rep, op in sorted(edits):
                after = line[:a] + rep + line[b:]
                out.append(CoreMutant(len(out), name, no, op, line.strip(), after.strip()))
    return out


def load_core(path: str) -> None:
    """Make the module built at ``path`` mintet._core, before anything imports the installed one."""
    spec = importlib.util.spec_from_file_location("mintet._core", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["mintet._core"] = mod
    spec.loader.exec_module(mod)


def _cmake(args: list[str], log: Path) -> bool:
    with open(log, "a") as fh:
        return subprocess.run(["cmake", *args], stdout=fh, stderr=subprocess.STDOUT).returncode == 0


def _core_module(build: Path) -> str:
    found = sorted(build.glob("_core*.so"))
    if not found:
        raise SystemExit(f"core: no _core*.so in {build} after the build")
    return str(found[0])


def core_main(args, run, clean_run) -> int:
    """Mutation testing of the compiled core: sampled C++ mutants, each built in a scratch copy and tested."""
    try:
        nb = subprocess.run([sys.executable, "-m", "nanobind", "--cmake_dir"], capture_output=True, text=True)
    except OSError:
        nb = None
    if nb is None or nb.returncode != 0 or shutil.which("cmake") is None:
        print("core: needs cmake and nanobind in this interpreter (pip install nanobind)")
        return 2
    files = tuple(args.files.split(",")) if args.files else CORE_FILES
    ms = core_mutants(files)
    if args.only:
        keep = {int(x) for x in args.only.split(",")}
        ms = [m for m in ms if m.index in keep]
    elif args.sample and args.sample < len(ms):
        # The same share of each file, drawn by a seeded generator: the same sample on every machine.
        rng = random.Random(args.seed)
        by_file = {f: [m for m in ms if m.file == f] for f in files}
        per = max(1, args.sample // len(files))
        ms = sorted((m for f in files for m in rng.sample(by_file[f], min(per, len(by_file[f])))),
                    key=lambda m: m.index)
    if args.list:
        for m in ms:
            print(f"core #{m.index:<5} {m.file}:{m.line:<4} {m.op:<14} {m.after}")
        return 0
    scratch = Path(args.scratch) if args.scratch else Path(tempfile.mkdtemp(prefix="mintet-core-mutation-"))
    src, build, log = scratch / "src", scratch / "build", scratch / "build.log"
    # Copy only what differs, with a fresh mtime: copying every file with its original (older) mtime
    # would make a reused build folder keep the object of the last mutant it compiled.
    for p in (ROOT / "mintet" / "core").rglob("*"):
        dest = src / p.relative_to(ROOT / "mintet" / "core")
        if p.is_dir():
            dest.mkdir(parents=True, exist_ok=True)
        elif not dest.exists() or dest.read_bytes() != p.read_bytes():
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(p, dest)
    t0 = time.perf_counter()
    configure = ["-S", str(src), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release", f"-DPython_EXECUTABLE={sys.executable}",
                 "-DMINTET_STUBS=OFF"]
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"] if not (build / "CMakeCache.txt").exists() else []
    if not _cmake(configure, log) or not _cmake(["--build", str(build), "-j", "1"], log):
        print(f"core: the clean sources do not build in {scratch} (see {log})")
        return 2
    module = _core_module(build)
    print(f"core: clean build in {scratch} took {time.perf_counter() - t0:.0f} s", flush=True)
    tests = shlex.split(args.core_tests) if args.core_tests else CORE_TESTS
    secs, timeout = clean_run("core", module, tests, args)
    if secs is None:
        return 2
    print(f"core: {len(ms)} mutants of {', '.join(files)} against {' '.join(tests)}; clean run {secs:.1f} s; "
          f"timeout {timeout:.0f} s", flush=True)
    results: dict[int, tuple[str, float, float]] = {}  # index -> (outcome, build s, test s)
    originals = {f: (src / f).read_text() for f in files}
    try:
        for k, m in enumerate(ms):
            lines = originals[m.file].splitlines(keepends=True)
            old = lines[m.line - 1]
            lines[m.line - 1] = old[: len(old) - len(old.lstrip())] + m.after + ("\n" if old.endswith("\n") else "")
            for f in files:  # only this mutant's file differs from the sources
                text = "".join(lines) if f == m.file else originals[f]
                if (src / f).read_text() != text:
                    (src / f).write_text(text)
            tb = time.perf_counter()
            built = _cmake(["--build", str(build), "-j", "1"], log)
            tb = time.perf_counter() - tb
            if not built:
                results[m.index] = ("no build", tb, 0.0)
            else:
                outcome, ts = run("core", module, tests, timeout, args.verbose)
                if outcome == "timeout":
                    outcome, ts = run("core", module, tests, 3 * timeout, args.verbose)
                results[m.index] = (outcome, tb, ts)
            if (k + 1) % 10 == 0:
                print(f"  ... {k + 1}/{len(ms)} run, {time.perf_counter() - t0:.0f} s", flush=True)
    finally:
        for f in files:
            (src / f).write_text(originals[f])
    built = [m for m in ms if results[m.index][0] != "no build"]
    for m in built:
        if results[m.index][0] == "survived":
            print(f"  SURVIVED core #{m.index} {m.file}:{m.line}: {m.op}: {m.text}  ==>  {m.after}")
    killed = sum(results[m.index][0] != "survived" for m in built)
    wall = time.perf_counter() - t0
    print(f"core: killed {killed}/{len(built)} = {100.0 * killed / max(1, len(built)):.1f} % "
          f"({sum(results[m.index][0] == 'timeout' for m in built)} by timeout; "
          f"{len(ms) - len(built)} did not compile and are not counted) in {wall:.0f} s", flush=True)
    for f in files:
        fb = [m for m in built if m.file == f]
        if fb:
            print(f"  {f:<16} {sum(results[m.index][0] != 'survived' for m in fb):>3}/{len(fb):<3} killed")
    if args.json:
        import json

        Path(args.json).write_text(json.dumps([dict(index=m.index, file=m.file, line=m.line, op=m.op, before=m.text,
                                                    after=m.after, outcome=results[m.index][0],
                                                    build_seconds=round(results[m.index][1], 1),
                                                    test_seconds=round(results[m.index][2], 1)) for m in ms], indent=1))
    if not args.scratch:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


