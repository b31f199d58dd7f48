"""A local-search baseline with the GA's flip budget: the honest peer of the GA.

Repeated descent from one initial tetrahedralization: random 3-2 flips while
any exist (each removes an internal edge); when stuck, a kick of random 2-3
flips whose new edges are tabu for the next descent (otherwise the descent
would just undo the kick); every ``restart`` kicks without improvement the
walk returns to the best tetrahedralization seen.  It spends the same number
of flips as a GA run would (mutation_rate x (population - elitism) x
generations), so a GA that does not beat it is not earning its population.
"""

from __future__ import annotations

import time
from typing import Callable

from .engine import core, core_rng, resolve_engine, to_python
from .flips import ensure_candidates, flip23, flip32
from .ga import GAConfig, Result, initial_population
from .problem import prepare
from .rngs import as_stream
from .tetra import verify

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
    kick: int = 2,
    restart: int = 20,
    block: int = 35,
    target: int | None = 0,
    callback: Callable[[dict], None] | None = None,
    engine: str | None = None,
) -> Result:
    """Descent with tabu kicks for ``flips`` flips; history has one row per ``block`` flips.

    ``engine``: see :mod:`mintet.engine` (the compiled one reports its rows to
    ``callback`` when the run ends); ``Result.best`` is verified either way.
    """
    t0 = time.perf_counter()
    problem = prepare(points)
    stream = as_stream(seed)
    if resolve_engine(engine) == "cpp":
        return _compiled(problem, stream, flips, init, kick, restart, block, target, callback, t0)
    T = initial_population(problem, init, 1, stream)[0].copy()
    ensure_candidates(T)
    n = problem.n
    best = T.copy()
    best_at = 0
    initial = T.internal_edges
    history = [_row(0, best, T, 0, 0)]
    if callback:
        callback(history[0])
    tabu: set[int] = set()
    n23 = n32 = 0
    done = 0
    stale = 0
    rows = 0
    while done < flips and not (target is not None and best.internal_edges <= target):
        free = [e for e in T.c32.items if e not in tabu] if tabu else T.c32.items
        if free:
            flip32(T, free[int(stream.random() * len(free))])
            n32 += 1
        elif T.c23:
            if stale >= restart:
                T, stale = best.copy(), 0
            tabu = set()
            for _ in range(kick):
                if not T.c23:
                    break
                fc = T.c23.items[int(stream.random() * len(T.c23))]
                d, e = T.faces[fc]
                flip23(T, fc)
                tabu.add(d * n + e if d < e else e * n + d)
                n23 += 1
                done += 1
            stale += 1
            continue
        else:
            break
        done += 1
        if T.internal_edges < best.internal_edges:
            best, best_at, stale = T.copy(), done, 0
        if done // block > rows:
            rows = done // block
            history.append(_row(rows, best, T, n23, n32))
            n23 = n32 = 0
            if callback:
                callback(history[-1])
    if n23 or n32:
        history.append(_row(rows + 1, best, T, n23, n32))
        if callback:
            callback(history[-1])
    return _result(problem, best, best_at, block, history, initial, init, t0)


def _compiled(problem, stream, flips, init, kick, restart, block, target, callback, t0) -> Result:
    start = initial_population(problem, init, 1, stream, engine="cpp")[0]
    best, best_at, _, rows = core().local_search(
        start, core_rng(stream.rng), int(flips), kick, restart, block, -1 if target is None else int(target)
    )
    history = [_row_of(*r) for r in rows.tolist()]
    if callback:
        for row in history:
            callback(row)
    return _result(problem, best, best_at, block, history, start.internal_edges, init, t0)


def _result(problem, best, best_at: int, block: int, history: list, initial: int, init: str, t0: float) -> Result:
    """The verified Result of a local search (either engine's best)."""
    v = verify(problem, best.tet_array())
    if not v:
        raise AssertionError(f"local search produced an invalid tetrahedralization: {v.reason}")
    best = to_python(problem, best)
    return Result(
        best=best,
        internal_edges=best.internal_edges,
        tetrahedra=best.tetrahedra,
        best_generation=-(-best_at // block),
        generations=len(history) - 1,
        initial_best=initial,
        initial_distinct=1,
        seconds=time.perf_counter() - t0,
        config=GAConfig(init=init, population=1, elitism=0),
        history=history,
    )


def _row(generation: int, best, current, n23: int, n32: int) -> dict:
    return _row_of(generation, best.internal_edges, current.internal_edges, n23, n32)


def _row_of(generation: int, best: int, e: int, n23: int, n32: int) -> dict:
    return {
        "generation": generation,
        "best": best,
        "mean": float(e),
        "worst": e,
        "distinct": 1,
        "flips_23": n23,
        "flips_32": n32,
        "crossovers": 0,
        "crossover_attempts": 0,
    }
