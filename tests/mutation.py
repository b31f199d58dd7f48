"""Mutation testing of the reference engine: does the suite notice a one-node change?

    python tests/mutation.py                    # tetra (verify), flips, crossover
    python tests/mutation.py flips -j 2         # one module, two mutants at a time
    python tests/mutation.py tetra --list       # the mutants only, no test runs
    python tests/mutation.py crossover --only 17,42 -v

Run it before changing mintet/tetra.py, mintet/flips.py or mintet/crossover.py
(or the compiled core that mirrors them) and after adding tests; it is not part
of CI (a full run takes tens of minutes).  It prints each surviving mutant
(line, operator, the mutated line) and the kill rate per module.

Each mutant changes one AST node of the module -- a comparison operator, and/or,
a dropped ``not``, an ``if`` test forced to True or False, an integer constant
+-1, an arithmetic operator, a dropped call statement or ``continue`` / ``break``,
min/max, any/all, True/False -- and runs the module's test selection (TESTS
below) against it in a forked child, stopping at the first failure.  A mutant
is killed when a test fails, errors or the run exceeds the timeout.

A self-written mutator rather than mutmut or cosmic-ray: the modules' tests sit
in a suite that also starts Ray and runs GA suites for minutes, so each mutant
must run a chosen, fast test selection; the child is forked from a parent that
has numpy, scipy, pytest and hypothesis imported already (about 1 s per mutant
saved), and the mutated module replaces the real one through an import hook,
so the working tree is never modified.
"""

from __future__ import annotations

import argparse
import ast
import copy
import difflib
import importlib.abc
import importlib.util
import os
import signal
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Per module: the functions (or classes) mutated, and the test selection that must kill the mutants.
MODULES = {
    "tetra": dict(
        targets=("verify", "_verify", "as_tet_array", "Verdict"),
        quick=["tests/test_verify_reasons.py"],
        tests=["tests/test_verify_reasons.py", "tests/test_engine.py", "-k", "verify or flat_tet"],
    ),
    "flips": dict(
        targets=None,  # every function
        quick=["tests/test_flip_pins.py"],
        tests=[
            "tests/test_flip_pins.py",
            "tests/test_engine.py", "tests/test_degenerate.py", "-k",
            "flip or choose or mutate or refresh or bipyramid or copy or walks or square or octahedron",
        ],
    ),
    "crossover": dict(
        targets=None,
        quick=["tests/test_crossover_pins.py"],
        tests=[
            "tests/test_crossover_pins.py", "tests/test_ga.py", "tests/test_degenerate.py",
            "-k", "crossover or component or overlap",
        ],
    ),
}

_CMP_SWAP = {
    ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.In: ast.NotIn, ast.NotIn: ast.In,
    ast.Is: ast.IsNot, ast.IsNot: ast.Is,
}
_BIN_SWAP = {
    ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Add, ast.FloorDiv: ast.Mult,
    ast.Mod: ast.FloorDiv, ast.BitXor: ast.BitOr, ast.BitAnd: ast.BitOr, ast.BitOr: ast.BitAnd,
    ast.LShift: ast.RShift, ast.RShift: ast.LShift, ast.Pow: ast.Mult,
}
_NAME_SWAP = {"min": "max", "max": "min", "any": "all", "all": "any"}


@dataclass
class Mutant:
    index: int
    line: int
    op: str
    source: str  # the whole mutated module
    text: str  # the original line
    after: str  # the mutated statement, as unparsed


def _targets(tree: ast.Module, names) -> list[ast.AST]:
    out = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and (names is None or node.name in names):
            out.append(node)
        elif names is None and isinstance(node, ast.Assign):
            out.append(node)  # module constants (REGION_LIMIT, P_NEUTRAL, ...)
    return out


def _is_docstring(node, parent) -> bool:
    return isinstance(parent, ast.Expr) and isinstance(node, ast.Constant) and isinstance(node.value, str)


def _sites(root: ast.AST):
    """(node, kind, alternative) for every single-node mutation below root."""
    for node in ast.walk(root):
        if isinstance(node, ast.Compare):
            for i, op in enumerate(node.ops):
                if type(op) in _CMP_SWAP:
                    yield node, "cmp", i
        elif isinstance(node, ast.BoolOp):
            yield node, "boolop", None
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            yield node, "not", None
        elif isinstance(node, ast.BinOp) and type(node.op) in _BIN_SWAP:
            yield node, "binop", None
        elif isinstance(node, ast.AugAssign) and type(node.op) in _BIN_SWAP:
            yield node, "augop", None
        elif isinstance(node, (ast.If, ast.IfExp)):
            yield node, "if", True
            yield node, "if", False
        elif isinstance(node, ast.Constant):
            v = node.value
            if isinstance(v, bool):
                yield node, "bool", not v
            elif isinstance(v, int):
                yield node, "int", v + 1
                yield node, "int", v - 1
            elif isinstance(v, float):
                yield node, "float", 0.0 if v else 1.0
        elif isinstance(node, ast.Name) and node.id in _NAME_SWAP and isinstance(node.ctx, ast.Load):
            yield node, "name", _NAME_SWAP[node.id]
        elif isinstance(node, ast.Expr) and isinstance(node.value, ast.Call):
            yield node, "drop-call", None
        elif isinstance(node, (ast.Continue, ast.Break)):
            yield node, "drop-" + type(node).__name__.lower(), None


class _Apply(ast.NodeTransformer):
    """Replace the one node whose id() matches (in a deep copy, matched by position)."""

    def __init__(self, target_pos, kind, alt):
        self.target_pos, self.kind, self.alt = target_pos, kind, alt

    def visit(self, node):
        if getattr(node, "_mpos", None) == self.target_pos:
            return self._mutate(node)
        return self.generic_visit(node)

    def _mutate(self, node):
        k, alt = self.kind, self.alt
        if k == "cmp":
            node.ops[alt] = _CMP_SWAP[type(node.ops[alt])]()
        elif k == "boolop":
            node.op = ast.Or() if isinstance(node.op, ast.And) else ast.And()
        elif k == "not":
            return node.operand
        elif k in ("binop", "augop"):
            node.op = _BIN_SWAP[type(node.op)]()
        elif k == "if":
            node.test = ast.Constant(alt)
        elif k in ("bool", "int", "float"):
            return ast.Constant(alt)
        elif k == "name":
            node.id = alt
        elif k.startswith("drop"):
            return ast.Pass()
        return node


def mutants(module: str) -> list[Mutant]:
    path = ROOT / "mintet" / f"{module}.py"
    src = path.read_text()
    lines = src.splitlines()
    tree = ast.parse(src)
    parents = {}
    for node in ast.walk(tree):
        for child in ast.iter_child_nodes(node):
            parents[child] = node
    pos = 0
    for node in ast.walk(tree):
        node._mpos = pos
        pos += 1
    out: list[Mutant] = []
    seen = set()
    plain = ast.unparse(tree).splitlines()
    for root in _targets(tree, MODULES[module]["targets"]):
        for node, kind, alt in _sites(root):
            if _is_docstring(node, parents.get(node)):
                continue
            if kind == "drop-call" and _is_docstring(node.value, node):
                continue
            # Annotations and the module's __all__ are not behaviour.
            if isinstance(parents.get(node), ast.AnnAssign) and parents[node].annotation is node:
                continue
            t2 = copy.deepcopy(tree)
            t2 = _Apply(node._mpos, kind, alt).visit(t2)
            ast.fix_missing_locations(t2)
            msrc = ast.unparse(t2)
            if msrc in seen:
                continue
            seen.add(msrc)
            line = getattr(node, "lineno", 0)
            desc = f"{kind}" + ("" if alt is None or kind == "cmp" else f" -> {alt!r}")
            if kind == "cmp":
                desc = f"cmp {type(node.ops[alt]).__name__} -> {_CMP_SWAP[type(node.ops[alt])].__name__}"
            changed = [d[1:].strip() for d in difflib.unified_diff(plain, msrc.splitlines(), lineterm="", n=0)
                       if d.startswith("+") and not d.startswith("+++")]
            out.append(Mutant(len(out), line, desc, msrc, lines[line - 1].strip() if line else "",
                              changed[0] if changed else "(statement removed)"))
    return out


class _Hook(importlib.abc.MetaPathFinder):
    def __init__(self, name: str, path: str):
        self.name, self.path = name, path

    def find_spec(self, fullname, path=None, target=None):
        if fullname == self.name:
            return importlib.util.spec_from_file_location(fullname, self.path)
        return None


def _child(module: str, mpath: str, tests: list[str], verbose: bool) -> None:
    sys.meta_path.insert(0, _Hook(f"mintet.{module}", mpath))
    if not verbose:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
    import pytest

    code = pytest.main(["-x", "-q", "-p", "no:cacheprovider", "--hypothesis-seed=0", *tests])
    os._exit(int(code))


def _run(module: str, mpath: str, tests: list[str], timeout: float, verbose: bool) -> tuple[str, float]:
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:
        try:
            _child(module, mpath, tests, verbose)
        finally:
            os._exit(70)
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            return ("survived" if code == 0 else "killed"), time.perf_counter() - t0
        if time.perf_counter() - t0 > timeout:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "timeout", time.perf_counter() - t0
        time.sleep(0.05)


def _batch(module: str, todo: list, tests: list[str], tmp: str, timeout: float, args) -> dict:
    """Run the mutants of ``todo`` against ``tests``, args.jobs at a time: index -> (outcome, seconds)."""
    results: dict[int, tuple[str, float]] = {}
    running: dict[int, tuple[float, Mutant]] = {}
    queue = list(todo)
    t0 = time.perf_counter()
    while queue or running:
        while queue and len(running) < max(1, args.jobs):
            m = queue.pop(0)
            pid = os.fork()
            if pid == 0:
                try:
                    _child(module, os.path.join(tmp, f"{module}_{m.index}.py"), tests, args.verbose)
                finally:
                    os._exit(70)
            running[pid] = (time.perf_counter(), m)
        for pid, (start, m) in list(running.items()):
            done, st = os.waitpid(pid, os.WNOHANG)
            if done:
                code = os.waitstatus_to_exitcode(st)
                results[m.index] = ("survived" if code == 0 else "killed", time.perf_counter() - start)
            elif time.perf_counter() - start > timeout:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                results[m.index] = ("timeout", time.perf_counter() - start)
            else:
                continue
            del running[pid]
            if len(results) % 50 == 0:
                print(f"  ... {len(results)}/{len(todo)} run, {time.perf_counter() - t0:.0f} s", flush=True)
        time.sleep(0.05)
    # A timeout may be a loaded machine rather than a loop: run those again, one at a time, longer.
    for m in todo:
        if results[m.index][0] == "timeout":
            results[m.index] = _run(module, os.path.join(tmp, f"{module}_{m.index}.py"), tests, 3 * timeout, args.verbose)
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modules", nargs="*", default=list(MODULES), choices=list(MODULES))
    ap.add_argument("-j", "--jobs", type=int, default=1, help="mutants run at once")
    ap.add_argument("--only", help="comma-separated mutant indices")
    ap.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per mutant (default 4x the clean run + 30)")
    ap.add_argument("-v", "--verbose", action="store_true", help="show pytest output of each mutant")
    ap.add_argument("--json", help="write every mutant's outcome to this file")
    ap.add_argument("--full", action="store_true", help="every mutant against the whole selection (no pin-file stage)")
    args = ap.parse_args(argv)
    os.chdir(ROOT)
    # Imported once here so that each forked child starts with them loaded (never mintet itself).
    import numpy  # noqa: F401
    import pytest  # noqa: F401
    import hypothesis  # noqa: F401
    import scipy.spatial  # noqa: F401

    assert "mintet" not in sys.modules
    summary = []
    record: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for module in args.modules:
            ms = mutants(module)
            if args.only:
                keep = {int(x) for x in args.only.split(",")}
                ms = [m for m in ms if m.index in keep]
            if args.list:
                for m in ms:
                    print(f"{module} #{m.index:<4} line {m.line:<4} {m.op:<24} {m.after}")
                continue
            tests = MODULES[module]["tests"]
            clean = str(ROOT / "mintet" / f"{module}.py")
            t0 = time.perf_counter()
            for m in ms:
                Path(os.path.join(tmp, f"{module}_{m.index}.py")).write_text(m.source)
            results: dict[int, tuple[str, float]] = {}
            # Stage 1: the module's own pin file (fast); stage 2: the survivors against the whole selection.
            # (The pin file is part of the selection, so a mutant it kills the selection kills too.)
            stages = [(MODULES[module]["quick"], ms), (tests, None)] if not args.full else [(tests, ms)]
            for sel, todo in stages:
                if todo is None:
                    todo = [m for m in ms if results[m.index][0] == "survived"]
                status, secs = _run(module, clean, sel, 3600, args.verbose)
                if status != "survived":
                    print(f"{module}: the clean module fails {' '.join(sel)}; fix that first")
                    return 2
                timeout = args.timeout or 4 * secs + 30
                print(f"{module}: {len(todo)} of {len(ms)} mutants against {' '.join(sel)}; "
                      f"clean run {secs:.1f} s; timeout {timeout:.0f} s", flush=True)
                results.update(_batch(module, todo, sel, tmp, timeout, args))
            for m in ms:
                if results[m.index][0] == "survived":
                    print(f"  SURVIVED {module} #{m.index} line {m.line}: {m.op}: {m.text}  ==>  {m.after}")
            killed = sum(r[0] != "survived" for r in results.values())
            record[module] = [dict(index=m.index, line=m.line, op=m.op, before=m.text, after=m.after,
                                   outcome=results[m.index][0], seconds=round(results[m.index][1], 1)) for m in ms]
            rate = 100.0 * killed / max(1, len(results))
            wall = time.perf_counter() - t0
            summary.append((module, killed, len(results), rate, wall))
            print(f"{module}: killed {killed}/{len(results)} = {rate:.1f} % "
                  f"({sum(r[0] == 'timeout' for r in results.values())} by timeout) in {wall:.0f} s", flush=True)
    if args.json:
        import json

        Path(args.json).write_text(json.dumps(record, indent=1))
    for module, killed, total, rate, wall in summary:
        print(f"{module:<10} {killed:>4}/{total:<4} killed  {rate:5.1f} %  ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
