"""A local-search baseline with the GA's flip budget: the honest peer of the GA.

The search is the compiled ``mintet._core.LocalSearch`` (mintet/core/localsearch.hpp):
repeated descent from one initial tetrahedralization -- random 3-2 flips while
any exist (each removes an internal edge); when stuck, a kick of random 2-3
flips whose new edges are tabu for the next descent (otherwise the descent
would just undo the kick); every ``restart`` kicks without improvement the
walk returns to the best tetrahedralization seen.  It spends the same number
of flips as a GA run would (mutation_rate x (population - elitism) x
generations), so a GA that does not beat it is not earning its population.

Example::

    >>> from mintet.points import stacked
    >>> local_search(stacked(20, 1), 5000, seed=0).internal_edges
    0
"""

from __future__ import annotations

import time
from typing import Callable

from . import _core
from .chromosome import core_rng
from .ga import GAConfig, Result, core_params, verified
from .initializers import initial_population
from .problem import prepare
from .rngs import as_stream

__all__ = ["local_search", "ga_flip_budget"]


def ga_flip_budget(config: GAConfig, n: int) -> int:
    """The expected number of flips of a GA run with ``config`` on n points."""
    c = config.resolved(n)
    return round(c.mutation_rate * (c.population - c.elitism) * c.generations)


def local_search(
    points,
    flips: int,
    init: str = "rp",
    seed=0,
    kick: int | None = None,
    restart: int | None = None,
    block: int | None = None,
    target: int | None = 0,
    callback: Callable[[dict], None] | None = None,
) -> Result:
    """Descent with tabu kicks for ``flips`` flips; history has one row per ``block`` flips.

    ``kick``, ``restart``, ``block``: None takes ``LocalSearchParams``' defaults;
    ``target`` None: never stop early.  Rows reach ``callback`` as they are made;
    ``Result.best`` is verified.
    """
    t0 = time.perf_counter()
    problem = prepare(points)
    stream = as_stream(seed)
    start = initial_population(problem, init, 1, stream)[0]
    pop = _core.Population([start], core_rng(stream.rng))
    given = dict(kick=kick, restart=restart, block=block)
    params = core_params(_core.LocalSearchParams, flips=int(flips), target=-1 if target is None else int(target),
                         **{k: int(v) for k, v in given.items() if v is not None})
    history = [pop.stats()]
    if callback:
        callback(history[0])

    def observe(row: dict) -> None:
        history.append(row)
        if callback:
            callback(row)

    _core.LocalSearch(params).evolve(pop, callback=observe)
    best = verified(problem, pop.best_ever, "local search")
    return Result(
        best=best,
        internal_edges=best.internal_edges,
        tetrahedra=best.tetrahedra,
        best_generation=pop.best_generation,
        generations=len(history) - 1,
        initial_best=start.internal_edges,
        initial_distinct=1,
        seconds=time.perf_counter() - t0,
        config=GAConfig(init=init, population=1, elitism=0),
        history=history,
    )
