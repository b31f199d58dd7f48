"""Compiled chromosomes: a Problem's twin in the core, its generators, and tets as ``mintet._core.Tetra``.

Everything a search holds is compiled: :func:`chromosome` builds a
``_core.Tetra`` (candidate sets in canonical order) on the problem's compiled
twin (:func:`core_problem`, made once per Problem); :func:`core_rng` seeds the
core's generator (xoshiro256**) with four words drawn from a numpy Generator,
so a run is a pure function of its seed.

Example::

    >>> import numpy as np
    >>> from mintet.problem import prepare
    >>> from mintet.points import sphere
    >>> pr = prepare(sphere(12, 0))
    >>> T = chromosome(pr, placing_tets(pr, np.arange(12)))
    >>> T.tetrahedra == T.internal_edges + pr.n - 3
    True
"""

from __future__ import annotations

import numpy as np

from . import _core
from .problem import Problem

__all__ = ["core_problem", "core_rng", "chromosome", "placing_tets"]


def core_problem(problem: Problem) -> _core.Problem:
    """The compiled twin of ``problem`` (points, hull edges, diagonals, polygons), made once."""
    cp = problem.__dict__.get("_core")
    if cp is None:
        hull = problem.hull
        cp = _core.Problem(
            np.ascontiguousarray(problem.points, dtype=np.float64),
            sorted(int(e) for e in hull.edge_codes),
            sorted(int(e) for e in hull.diagonals),
            [[int(v) for v in poly] for poly in hull.polygons],
            bool(problem.degenerate),
        )
        problem.__dict__["_core"] = cp
    return cp


def core_rng(rng: np.random.Generator) -> _core.Rng:
    """A compiled generator seeded by four 64-bit words drawn from ``rng``."""
    words = rng.integers(0, 2**64, size=4, dtype=np.uint64, endpoint=False)
    return _core.Rng([int(w) for w in words])


def chromosome(problem: Problem, tets) -> _core.Tetra:
    """A compiled chromosome on ``tets`` ((t, 4) indices, or a set of 4-tuples), its candidate sets built."""
    if isinstance(tets, (set, frozenset)):
        tets = sorted(tets)
    return _core.Tetra(core_problem(problem), np.ascontiguousarray(np.asarray(tets, dtype=np.int64).reshape(-1, 4)))


def placing_tets(problem: Problem, order) -> np.ndarray:
    """The placing triangulation's tets ((t, 4) int64) for insertion ``order``: the compiled placing."""
    return _core.placing(core_problem(problem), np.ascontiguousarray(order, dtype=np.int64))
