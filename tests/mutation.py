"""Mutation testing: does the suite notice a one-node change?

    python tests/mutation.py                    # every Python module below
    python tests/mutation.py flips -j 2         # one module, two mutants at a time
    python tests/mutation.py verify --list      # the mutants only, no test runs
    python tests/mutation.py crossover --only 17,42 -v
    python tests/mutation.py core --sample 60   # the compiled core: 60 sampled C++ mutants
    python tests/mutation.py core --files pricing.cpp --core-tests 'tests/test_pricing.py -m "not ray"'

Run it before changing a module below (or the compiled core that mirrors the
reference kernels) and after adding tests; it is not part of CI (a full run
takes tens of minutes).  It prints each surviving mutant (line, operator, the
mutated line) and the kill rate per module.

Python modules: the library call (mintet/api.py's ``tetrahedralize``), the
exact solver's incumbents (mintet/exact/incumbent.py), the reference kernels
(mintet/reference/verify.py, flips.py, crossover.py), the hull's facet test
(mintet/hull.py's ``Hull.on_facet``), what the exact model takes and solve's
bound asking it (mintet/exact/model.py's ``check_supported``, cli/exact.py's
``start_bound``), the exact predicates (mintet/predicates.py), the certificate
check (mintet/certificate.py, the certificate pricing of
mintet/exact/pricing.py), the timed anneal (mintet/anytime.py) and ``solve``'s
choice of it and its stop (islands/solve.py), the bound beside it
(mintet/exact/bound.py), the batch runner (islands/*.py, seven entries below),
the Ray session (mintet/raysession.py), the point-list readers of
mintet/formats/text.py, the mesh files' pre-checks (mintet/formats/strict.py),
the atomic writes (mintet/atomic.py) and the result file's way in and out
(mintet/results.py's ``prepare_output``, ``write_json``, ``load_json``). Each
mutant changes one AST node of the module -- a comparison operator, and/or, a
dropped ``not``, an ``if`` test forced to True or False, an integer constant
+-1, an arithmetic operator, a dropped call statement or ``continue`` /
``break``, min/max, any/all, True/False -- and runs the module's test selection
(MODULES below) against it in a forked child, stopping at the first failure.  A
mutant is killed when a test fails, errors or the run exceeds the timeout.
Annotations (of arguments, returns and assignments) are no mutation sites:
under ``from __future__ import annotations`` they are never evaluated, so ``int
| None`` -> ``int & None`` is no change of behaviour.

A self-written mutator rather than mutmut or cosmic-ray: the modules' tests sit
in a suite that also starts Ray and runs GA suites for minutes, so each mutant
must run a chosen, fast test selection; the child is forked from a parent that
has numpy, scipy, pytest and hypothesis imported already (about 1 s per mutant
saved), and the mutated module replaces the real one through an import hook,
so the working tree is never modified.

The compiled core (``core``): single-line operator mutants of mintet/core/*.cpp
(a comparison, ``&&``/``||``, ``+``/``-``, ``+=``/``-=``, a dropped ``!``, an
integer literal +-1, true/false, a dropped ``break``/``continue``), a seeded
sample of them, each applied to a COPY of the sources in a scratch folder,
built there by CMake (incrementally: one object and the link), and loaded as
``mintet._core`` (``sys.modules``, before mintet imports it) by a forked child
that runs CORE_TESTS.  The real sources and the installed module are never
touched.  A mutant that does not compile is reported and not counted.  It needs
CMake, a C++17 compiler and nanobind (``pip install nanobind``; a build
requirement, not installed by ``pip install -e .``).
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

_TAKES_QUICK = ["tests/test_exact.py", "tests/test_interrupt.py", "-m", "not ray", "-k",
                "too_large or above_what or default_only"]
_TAKES = ["tests/test_exact.py", "tests/test_interrupt.py", "-m", "not ray", "-k",
          "too_large or above_what or bad_input or supported or bound or default_only"]
# Per module: its file, the functions (or classes, or "Class.method"; None: the whole module)
# mutated, the pin file that kills most mutants quickly, and the test selection that must kill them.
MODULES = {
    "verify": dict(
        path="mintet/reference/verify.py",
        targets=("verify", "_verify", "as_tet_array", "Verdict"),
        quick=["tests/test_verify.py"],
        tests=["tests/test_verify.py", "tests/test_hull.py", "-k", "verify"],
    ),
    # Which triangles lie on one facet's corners (verify's boundary test), without listing them.
    "facets": dict(
        path="mintet/hull.py",
        targets=("Hull.on_facet", "Hull._facet_keys", "Hull._corner_index"),
        quick=["tests/test_hull.py", "-k", "on_facet"],
        tests=["tests/test_hull.py", "tests/test_verify.py", "-k", "on_facet or verify or gap or boundary"],
    ),
    # What the exact model takes, and solve's bound asking it: one selection (_TAKES) for both.
    "supported": dict(path="mintet/exact/model.py", targets=("check_supported",), quick=_TAKES_QUICK, tests=_TAKES),
    "start_bound": dict(path="cli/exact.py", targets=("start_bound",), quick=_TAKES_QUICK, tests=_TAKES),
    # The exact solver's incumbents: the seeds and their anneals.
    "incumbent": dict(
        path="mintet/exact/incumbent.py",
        targets=None,
        quick=["tests/test_exact_incumbent.py", "-k", "seeds"],
        tests=["tests/test_exact_incumbent.py", "tests/test_exact.py", "-m", "not ray", "-k",
               "incumbent or seed or prism or sphere"],
    ),
    # The library call: its argument checks, what it passes to solve, when it proves, the result's repr.
    "api": dict(
        path="mintet/api.py",
        targets=("tetrahedralize", "TetrahedralizeResult"),
        quick=["tests/test_api.py", "-m", "not ray", "-k", "tetrahedralize"],
        tests=["tests/test_api.py", "-m", "not ray", "-k", "tetrahedralize or readme or docstring"],
    ),
    "flips": dict(
        path="mintet/reference/flips.py",
        targets=None,  # every function
        quick=["tests/test_flips.py"],
        tests=[
            "tests/test_flips.py", "tests/test_flips_oracle.py", "tests/test_flips_core.py", "tests/test_degenerate.py",
            "-k",
            "flip or choose or mutate or refresh or bipyramid or copy or walks or square or octahedron",
        ],
    ),
    "crossover": dict(
        path="mintet/reference/crossover.py",
        targets=None,
        quick=["tests/test_crossover.py"],
        tests=[
            "tests/test_crossover.py", "tests/test_crossover_core.py", "tests/test_degenerate.py",
            "-k", "crossover or component or overlap",
        ],
    ),
    "certificate": dict(
        path="mintet/certificate.py",
        targets=None,
        quick=["tests/test_certificate_reasons.py"],
        tests=["tests/test_certificate.py", "tests/test_certificate_reasons.py", "tests/test_certificate_solver.py"],
    ),
    # The Python predicates: the scalar filter, the array filters (plane_signs' BLAS one) and their
    # exact fallbacks.
    "predicates": dict(
        path="mintet/predicates.py",
        targets=("_filtered", "orient3d", "orient3d_exact", "_det_int", "orient3d_signs", "plane_signs"),
        quick=["tests/test_predicates.py"],
        tests=["tests/test_predicates.py", "tests/test_hull.py"],
    ),
    "exact": dict(
        # The solver's certificate parts: the exact dual, the cell-row fold, the merge of the
        # compiled scan's parts into the bound, the certificate it emits (the LP/MIP solver itself
        # is not here: its answers are checked by the certificate; the scan is mintet/core/pricing.cpp).
        path="mintet/exact/pricing.py",
        targets=None,
        quick=["tests/test_pricing.py", "-m", "not ray"],
        tests=["tests/test_pricing.py", "tests/test_certificate.py", "tests/test_certificate_solver.py",
               "tests/test_exact.py", "-m", "not ray", "-k", "not brute_force and not time_limit and not linprog"],
    ),
    # The timed anneal and solve's choice of it (the chains on Ray: tests/test_anytime.py's ray test).
    "anytime": dict(
        path="mintet/anytime.py",
        targets=None,
        quick=["tests/test_anytime.py", "-m", "not ray"],
        tests=["tests/test_anytime.py", "tests/test_solve.py", "-m", "not ray"],
    ),
    "solve": dict(
        path="islands/solve.py",
        targets=("one_chain", "_euler", "solve", "_anytime_improve", "_members_per_core"),
        quick=["tests/test_anytime.py", "-m", "not ray"],
        # (test_memetic.py: a budget's deadline reaching the anneals.)
        tests=["tests/test_anytime.py", "tests/test_solve.py", "tests/test_interrupt.py", "tests/test_memetic.py",
               "-m", "not ray"],
    ),
    # The bound beside solve: its child, the rises read as they come, the report.
    "bound": dict(
        path="mintet/exact/bound.py",
        targets=("_child", "Bounder"),
        quick=["tests/test_interrupt.py", "-m", "not ray"],
        tests=["tests/test_interrupt.py", "tests/test_exact.py", "-m", "not ray", "-k", "bound"],
    ),
    # The batch runner, one entry per module (their kill rates add up to the runner's).
    "methods": dict(
        path="islands/methods.py",
        targets=None,
        quick=["tests/test_jobs.py", "tests/test_suite.py"],
        tests=["tests/test_jobs.py", "tests/test_suite.py", "tests/test_resume.py", "tests/test_runner.py", "-m",
               "not ray", "-k", "not interrupted"],
    ),
    "jobs": dict(
        path="islands/jobs.py",
        targets=None,
        quick=["tests/test_jobs.py"],
        tests=["tests/test_jobs.py", "tests/test_resume.py", "tests/test_runner.py", "tests/test_store.py", "-m",
               "not ray", "-k", "not interrupted"],
    ),
    "executors": dict(
        # Not ray_session / _init / _check_reachable: they need a Ray cluster per mutant
        # (the ray tests of tests/test_executors.py and tests/test_runner.py cover them);
        # run_ray runs against a stand-in Ray.
        path="islands/executors.py",
        targets=("one_line", "ATTEMPTS", "SYSTEM_FAILURES", "ray_pool", "run_local", "LocalLane", "system_failure",
                 "run_ray"),
        quick=["tests/test_executors.py", "-m", "not ray"],
        tests=["tests/test_executors.py", "tests/test_resume.py", "tests/test_runner.py", "-m", "not ray", "-k",
               "not interrupted"],
    ),
    "raysession": dict(
        # The join's checks and the private Ray's stop; one local Ray a mutant (the module's fixture), about 10 s each.
        path="mintet/raysession.py",
        targets=("_init", "_probe", "_worker_error", "check_workers", "_shutdown", "starts_private"),
        quick=["tests/test_executors.py", "-k", "worker or joins or probed or monitor or started_only"],
        tests=["tests/test_executors.py"],
    ),
    "progress": dict(
        path="islands/progress.py",
        targets=None,
        quick=["tests/test_progress.py"],
        tests=["tests/test_progress.py", "tests/test_resume.py", "-m", "not ray"],
    ),
    "runner": dict(
        path="islands/runner.py",
        targets=None,
        quick=["tests/test_resume.py", "-m", "not ray"],
        # (test_runner's interrupted-run test runs `mintet run` in a subprocess: the real module, not the mutant.)
        tests=["tests/test_resume.py", "tests/test_runner.py", "-m", "not ray", "-k", "not interrupted"],
    ),
    "store": dict(
        path="islands/store.py",
        targets=None,
        quick=["tests/test_store.py"],
        tests=["tests/test_store.py", "tests/test_parts.py", "tests/test_resume.py", "tests/test_runner.py",
               "tests/test_tables.py", "-m", "not ray", "-k", "not interrupted"],
    ),
    "text": dict(
        # The point-list readers, and the numbers and rows every text format shares.
        path="mintet/formats/text.py",
        targets=("number", "is_number", "_row", "_array", "_header_and_rows", "read_csv", "read_xyz"),
        quick=["tests/test_readers.py"],
        tests=["tests/test_readers.py", "tests/test_readers_fuzz.py"],
    ),
    "results": dict(
        # The result file's way in and out: its folder checked before a search, the JSON read in one line.
        path="mintet/results.py",
        targets=("prepare_output", "write_json", "load_json"),
        quick=["tests/test_api.py", "-k", "result or output"],
        tests=["tests/test_api.py", "tests/test_atomic.py", "tests/test_render.py", "-m", "not ray"],
    ),
    "atomic": dict(
        # Whole-or-nothing files with the umask's permissions: every writer's last step.
        path="mintet/atomic.py",
        targets=None,
        quick=["tests/test_atomic.py"],
        tests=["tests/test_atomic.py", "tests/test_store.py", "tests/test_parts.py", "-m", "not ray"],
    ),
    "strict": dict(
        # The strict pre-checks of mesh files meshio parses loosely (Gmsh's node blocks and tags most of all).
        path="mintet/formats/strict.py",
        targets=None,
        quick=["tests/test_readers.py", "-k", "gmsh or msh or vtk or vtu or xdmf"],
        tests=["tests/test_readers.py", "tests/test_readers_fuzz.py"],
    ),
    "parts": dict(
        path="islands/parts.py",
        targets=None,
        quick=["tests/test_parts.py", "tests/test_store.py"],
        tests=["tests/test_parts.py", "tests/test_store.py", "tests/test_resume.py", "tests/test_runner.py",
               "tests/test_tables.py", "-m", "not ray", "-k", "not interrupted"],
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
    """The top-level functions, classes and constants named (or "Class.method"); all of them for None."""
    out = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            if names is None or node.name in names:
                out.append(node)
            elif isinstance(node, ast.ClassDef):
                out += [m for m in node.body if isinstance(m, ast.FunctionDef) and f"{node.name}.{m.name}" in names]
        elif isinstance(node, ast.Assign):
            ids = [t.id for t in node.targets if isinstance(t, ast.Name)]
            if "__all__" in ids:
                continue
            if names is None or any(i in names for i in ids):
                out.append(node)  # module constants (REGION_LIMIT, P_NEUTRAL, ...)
    return out


def _annotation_nodes(tree: ast.AST) -> set[int]:
    """id() of every node inside an annotation (arguments, returns, annotated assignments)."""
    roots = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            roots += [x.annotation for x in (*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg)
                      if x is not None and x.annotation is not None]
            if node.returns is not None:
                roots.append(node.returns)
        elif isinstance(node, ast.AnnAssign):
            roots.append(node.annotation)
    return {id(n) for r in roots for n in ast.walk(r)}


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


def _path(module: str) -> Path:
    return ROOT / MODULES[module]["path"]


def _import_name(module: str) -> str:
    # islands/ and cli/ are installed as mintet.islands and mintet.cli (pyproject.toml).
    name = MODULES[module]["path"][: -len(".py")].replace("/", ".")
    return name if name.startswith("mintet.") else f"mintet.{name}"


def mutants(module: str) -> list[Mutant]:
    src = _path(module).read_text()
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
    annotations = _annotation_nodes(tree)
    for root in _targets(tree, MODULES[module]["targets"]):
        for node, kind, alt in _sites(root):
            if _is_docstring(node, parents.get(node)):
                continue
            if kind == "drop-call" and _is_docstring(node.value, node):
                continue
            # Annotations are not behaviour (never evaluated under `from __future__ import annotations`).
            if id(node) in annotations:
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
    if module == "core":
        from mutation_core import load_core

        load_core(mpath)
    else:
        sys.meta_path.insert(0, _Hook(_import_name(module), mpath))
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


def _clean_run(module: str, mpath: str, tests: list[str], args) -> tuple[float | None, float]:
    """(seconds of the unmutated run, the per-mutant timeout); (None, 0) after saying that the clean code fails."""
    status, secs = _run(module, mpath, tests, 3600, args.verbose)
    if status != "survived":
        print(f"{module}: the clean code fails {' '.join(tests)}; fix that first")
        return None, 0.0
    return secs, args.timeout or 4 * secs + 30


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
    ap.add_argument("modules", nargs="*", default=list(MODULES), choices=[*MODULES, "core"],
                    help="Python modules (default: all of them), or core (the C++ sources, alone)")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="mutants run at once")
    ap.add_argument("--only", help="comma-separated mutant indices")
    ap.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per mutant (default 4x the clean run + 30)")
    ap.add_argument("-v", "--verbose", action="store_true", help="show pytest output of each mutant")
    ap.add_argument("--json", help="write every mutant's outcome to this file")
    ap.add_argument("--full", action="store_true", help="every mutant against the whole selection (no pin-file stage)")
    ap.add_argument("--sample", type=int, default=60, help="core: mutants drawn (the same share of each file)")
    ap.add_argument("--seed", type=int, default=1, help="core: seed of the sample")
    ap.add_argument("--files", help="core: comma-separated sources (default: mutation_core.CORE_FILES)")
    ap.add_argument("--core-tests", help="core: the pytest arguments to run against each mutant, one string "
                    "(default: the kernels' tests; e.g. 'tests/test_pricing.py -m \"not ray\"' for pricing.cpp)")
    ap.add_argument("--scratch", help="core: the scratch folder (kept, so a rerun builds incrementally; default: a temp one)")
    args = ap.parse_args(argv)
    os.chdir(ROOT)
    if "core" in args.modules and args.modules != ["core"]:
        ap.error("core runs alone (its mutants are built one by one): python tests/mutation.py core")
    # Imported once here so that each forked child starts with them loaded (never mintet itself).
    import numpy  # noqa: F401
    import pytest  # noqa: F401
    import hypothesis  # noqa: F401
    import scipy.spatial  # noqa: F401

    assert "mintet" not in sys.modules
    if args.modules == ["core"]:
        from mutation_core import core_main

        return core_main(args, _run, _clean_run)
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
            clean = str(_path(module))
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
                secs, timeout = _clean_run(module, clean, sel, args)
                if secs is None:
                    return 2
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
