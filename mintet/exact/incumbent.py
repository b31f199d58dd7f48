"""Incumbents: the tetrahedralizations the exact solver starts from and the columns they bring."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..anytime import counted_anneal
from ..initializers import pulling, random_peeling
from ..problem import Problem

__all__ = ["best_seed", "anneal", "ANNEAL_STEPS_PER_POINT"]

# The seeds' anneals: 3000 steps a point found the optimum (70) of the prism over a 30-gon, where
# 1000 gave 71 (results/exact-incumbent/).
ANNEAL_STEPS_PER_POINT = 3000


def _key(tets: np.ndarray) -> tuple[int, list]:
    rows = np.sort(np.asarray(tets, dtype=np.int64), axis=1)
    return len(rows), sorted(map(tuple, rows.tolist()))


# Above this many points the pullings are from this many vertices spread over the
# set, not from all n (each pulling is a tetrahedralization of all the points).
_ALL_PULLINGS = 200


def anneal(problem: Problem, steps: int, seed, start: _core.Tetra | None = None) -> _core.Tetra:
    """The best of one anneal of ``steps`` steps from ``start`` (default: the max-degree pulling) at the
    memetic's temperatures: a function of the seed (:func:`mintet.anytime.counted_anneal`)."""
    return counted_anneal(problem, steps, seed, start=start).best


def best_seed(problem: Problem, rng_seed: int = 0, peelings: int = 8, searches: int = 3,
              flips_per_point: int = 1000, pullings: int = _ALL_PULLINGS,
              anneals: int = 0, anneal_steps_per_point: int = ANNEAL_STEPS_PER_POINT) -> tuple[np.ndarray, list]:
    """The tets (k, 4) of the best of the pullings (from every vertex up to ``pullings`` points,
    from that many spread vertices above), a few random peelings, local searches and anneals, and
    the tets the best few of them use (the first master's columns).

    The bound only certifies an incumbent it exceeds by less than one, so the
    incumbent should be optimal: the local searches (descent with tabu kicks
    from the best pulling, through :func:`mintet.localsearch.local_search`)
    find tets fewer than the best pulling (n = 100: 182 vs 185).  The
    ``anneals`` (the memetic's compiled anneal, ``anneal_steps_per_point``
    steps a point, from the max-degree pulling) find what descents miss where count-
    neutral flips abound: on a prism over a 48-gon 116 tets where the rest
    give 132 (the optimum is 115).  Only ``tet_array()`` of the candidates is
    used, so any engine's result fits.
    """
    from ..localsearch import local_search

    n = problem.n
    apexes = range(n) if n <= pullings else np.linspace(0, n - 1, pullings).astype(int).tolist()
    cands = [pulling(problem, v).tet_array() for v in apexes]
    rng = np.random.default_rng(rng_seed)
    cands += [random_peeling(problem, rng).tet_array() for _ in range(peelings)]
    if problem.n > 12:
        flips = flips_per_point * problem.n
        cands += [local_search(problem, flips, init="pulling", seed=k).best.tet_array() for k in range(searches)]
        steps = anneal_steps_per_point * problem.n
        cands += [anneal(problem, steps, [rng_seed, k]).tet_array() for k in range(anneals)]
    keyed = [(_key(T), T) for T in cands]
    best = min(keyed, key=lambda kt: kt[0])[1]
    # Columns: the best few (not all n pullings: a lean master LP solves faster).
    keyed.sort(key=lambda kt: kt[0][0])
    pool = [tuple(t) for k, T in keyed[: max(4, min(12, len(keyed)))] for t in k[1]]
    return best, pool
