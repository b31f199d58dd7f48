"""Two engines behind one API: the compiled core (default) and the pure-Python reference.

``engine="cpp"`` runs the hot path -- chromosomes, flips, crossover, the GA's
generation loop, local search -- in :mod:`mintet._core` (C++, built with the
package); ``engine="python"`` runs :mod:`mintet.tetra`, :mod:`mintet.flips`,
:mod:`mintet.crossover` and the loops in :mod:`mintet.ga` /
:mod:`mintet.localsearch`, kept as the reference the tests compare against.
An explicit ``engine`` argument wins; otherwise the environment variable
``MINTET_ENGINE`` decides, and ``cpp`` when it is unset.

Both engines are deterministic for a seed; they draw differently, so their
results are not step-for-step equal.  The compiled engine's generator is
seeded with four words drawn from the run's numpy Generator (after the
initial population, which both engines build the same way in Python).
"""

from __future__ import annotations

import os

import numpy as np

from .errors import InputError
from .problem import Problem

__all__ = ["ENGINES", "resolve_engine", "core", "core_problem", "core_rng", "chromosome", "placing_tets", "to_python"]

ENGINES = ("cpp", "python")


def resolve_engine(engine: str | None = None) -> str:
    """The engine to use: ``engine``, else $MINTET_ENGINE, else "cpp"; InputError if unknown."""
    name = engine if engine is not None else os.environ.get("MINTET_ENGINE", "cpp")
    if name not in ENGINES:
        raise InputError(f"unknown engine {name!r}; choose from: {', '.join(ENGINES)}")
    return name


def core():
    """The compiled module (imported on first use, so the Python engine runs without it)."""
    from . import _core

    return _core


def core_problem(problem: Problem):
    """The compiled twin of ``problem`` (points, hull edges, diagonals, polygons), made once."""
    cp = problem.__dict__.get("_core")
    if cp is None:
        hull = problem.hull
        cp = core().Problem(
            np.ascontiguousarray(problem.points, dtype=np.float64),
            sorted(int(e) for e in hull.edge_codes),
            sorted(int(e) for e in hull.diagonals),
            [[int(v) for v in poly] for poly in hull.polygons],
            bool(problem.degenerate),
        )
        problem.__dict__["_core"] = cp
    return cp


def core_rng(rng: np.random.Generator):
    """A compiled-engine generator seeded by four 64-bit words drawn from ``rng``."""
    words = rng.integers(0, 2**64, size=4, dtype=np.uint64, endpoint=False)
    return core().Rng([int(w) for w in words])


def chromosome(problem: Problem, tets, engine: str):
    """A chromosome of ``engine`` on ``tets`` (candidate sets built, in canonical order)."""
    if engine == "cpp":
        if isinstance(tets, (set, frozenset)):
            tets = sorted(tets)
        return core().Tetra(core_problem(problem), np.ascontiguousarray(np.asarray(tets, dtype=np.int64).reshape(-1, 4)))
    from .flips import ensure_candidates
    from .tetra import Tetrahedralization

    T = Tetrahedralization(problem, tets)
    ensure_candidates(T)
    return T


def placing_tets(problem: Problem, order, engine: str):
    """The placing triangulation's tets for insertion ``order`` (the same tets in both engines)."""
    if engine == "cpp":
        return core().placing(core_problem(problem), np.ascontiguousarray(order, dtype=np.int64))
    from .initializers import placing_tets as python_placing

    return python_placing(problem, order)


def to_python(problem: Problem, T):
    """``T`` as a :class:`~mintet.tetra.Tetrahedralization` (what results carry)."""
    from .tetra import Tetrahedralization

    return T if isinstance(T, Tetrahedralization) else Tetrahedralization(problem, T.tet_array())
