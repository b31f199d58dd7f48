"""The shape of the package: no import circle, small modules, searches only in the core, a reference without it.

Imports are read with ast from every module of mintet/, islands/ (mintet.islands)
and cli/ (mintet.cli) -- also the ones inside functions, which break a circle
at run time but not in the design; ``if TYPE_CHECKING:`` blocks are not imports.
"""

from __future__ import annotations

import ast
import doctest
import importlib
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {"mintet": ROOT / "mintet", "mintet.islands": ROOT / "islands", "mintet.cli": ROOT / "cli"}
MAX_LINES = 700
EXTENSIONS = {"mintet._core"}  # compiled: no source to walk
# Edges left out of the circle check, each a lazy re-export that is still to be untangled:
# mintet.points offers the readers of mintet.formats, which builds on mintet.points; the exact
# command reads its POINTS with mintet.cli.main's loader, and main registers that command.
PENDING_EDGES = {("mintet.points", "mintet.formats"), ("mintet.cli.exact", "mintet.cli.main")}


def modules() -> dict[str, Path]:
    out = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            rel = path.relative_to(folder).with_suffix("")
            parts = [] if rel.name == "__init__" else [rel.name]
            parts = list(rel.parent.parts) + parts
            if parts and parts[0] in ("islands", "cli") and package == "mintet":
                continue  # not there: the mapped folders live at the root
            out[".".join([package, *parts])] = path
    return out


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that module ``name`` imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            subs = {f"{base}.{a.name}" for a in node.names}
            # "from pkg import submodule" needs pkg only as every submodule import does (it is
            # initialised first): the edge goes to the submodule, and to pkg for any other name.
            found.update(subs)
            if not subs <= known | EXTENSIONS:
                found.add(base)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return {m for m in found if m in known and m != name}


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: imports(name, path, known) for name, path in mods.items()}


def test_there_is_no_import_circle():
    g = graph()
    for src, dst in PENDING_EDGES:
        assert dst in g[src], f"{src} no longer imports {dst}: drop it from PENDING_EDGES"
        g[src] = g[src] - {dst}
    state: dict[str, int] = {}
    stack: list[str] = []

    def walk(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(g[m]):
            if state.get(d) == 1:
                circle = stack[stack.index(d):] + [d]
                raise AssertionError("import circle: " + " -> ".join(circle))
            if d not in state:
                walk(d)
        stack.pop()
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            walk(m)
    # The walk did look at the edges that matter.
    assert "mintet.chromosome" in g["mintet.initializers"] and "mintet.reference.placing" in g["mintet.hull"]
    assert "mintet.problem" in g["mintet.reference.tetra"] or "mintet.reference.verify" in g["mintet.reference.tetra"]


def test_the_layers_point_up():
    """The geometry never imports the island model or the command line; the island model and the library
    calls (mintet.api) never the CLI; the reference kernels never import the tool above them (searches,
    initializers, chromosomes, the exact solver)."""
    g = graph()
    tool = {"mintet.ga", "mintet.memetic", "mintet.localsearch", "mintet.initializers", "mintet.chromosome"}
    for m, deps in g.items():
        if m == "mintet.api":
            assert not {d for d in deps if d.startswith("mintet.cli")}, m
        elif not m.startswith(("mintet.islands", "mintet.cli")):
            assert not {d for d in deps if d.startswith(("mintet.islands", "mintet.cli"))}, m
        if m.startswith("mintet.islands"):
            assert not {d for d in deps if d.startswith("mintet.cli")}, m
        if m.startswith("mintet.reference"):
            assert not deps & tool and not {d for d in deps if d.startswith("mintet.exact")}, m


def test_no_module_is_over_700_lines():
    long = {str(p.relative_to(ROOT)): n for p in modules().values() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def test_no_search_loop_in_python():
    """The tool drives searches through the compiled algorithms' evolve: no module calls a generation step or
    a flip itself, and outside the reference only verify and the placing construction are used from it."""
    g = graph()  # once: it parses every module
    for name, path in modules().items():
        if name.startswith("mintet.reference"):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                assert node.func.attr not in ("step", "mutate", "walk", "flip23", "flip32", "flip22", "flip44"), (
                    f"{name} calls .{node.func.attr}() at line {node.lineno}")
        used = {d for d in g[name] if d.startswith("mintet.reference.")}
        assert used <= {"mintet.reference.verify", "mintet.reference.placing", "mintet.reference.tetra"}, (name, used)


def test_the_reference_kernels_run_without_the_extension():
    code = textwrap.dedent("""
        import sys
        sys.modules["mintet._core"] = None  # importing the extension now fails
        import numpy as np
        from mintet.points import generate, sphere
        from mintet.problem import prepare
        from mintet.reference import crossover as X, flips as F
        from mintet.reference.placing import placing_tets, pulling_tets
        from mintet.reference.tetra import Tetrahedralization
        from mintet.reference.verify import verify
        from mintet.rngs import Stream
        for P in (sphere(14, 1), generate("cube")):
            pr = prepare(P)
            s = Stream(np.random.default_rng(0))
            A = Tetrahedralization(pr, placing_tets(pr, np.random.default_rng(1).permutation(pr.n)))
            B = Tetrahedralization(pr, pulling_tets(pr, 0, s))
            for T in (A, B):
                F.ensure_candidates(T)
                for _ in range(20):
                    F.mutate(T, s)
            x = X.crossover(A, B, s)
            assert all(verify(pr, sorted(T.tets)) for T in (A, B, x.child1, x.child2))
        assert prepare(generate("cube")).degenerate and not prepare(sphere(14, 1)).degenerate
        assert "mintet.ga" not in sys.modules and "mintet.initializers" not in sys.modules
        try:
            import mintet.chromosome
        except ImportError:
            print("ok")
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_the_docstring_examples_run():
    for name in ("mintet.reference.tetra", "mintet.reference.verify", "mintet.reference.flips",
                 "mintet.reference.placing", "mintet.reference.crossover", "mintet.chromosome", "mintet.ga",
                 "mintet.memetic", "mintet.localsearch", "mintet.initializers", "mintet.islands.topology",
                 "mintet.islands.migration"):
        result = doctest.testmod(importlib.import_module(name))
        assert result.attempted > 0 and result.failed == 0, (name, result)
