"""The memetic algorithm: a small population of annealed local optima, recombined.

The algorithm is the compiled ``mintet._core.Memetic`` (mintet/core/memetic.hpp).
One generation: two parents by binary tournament; with probability
``crossover_rate`` the SUB crossover of the two, else a copy of one; every child
is improved by a short simulated anneal (``mintet._core.Anneal``: rejection-free,
a 2-3 flip or a count-neutral 2-2 / 4-4 weighs exp(-1/T) against 1 for a 3-2,
T falling geometrically from ``t_hot`` to ``t_cold``); a child enters if it is
no worse than the worst member and not already present (the best member is
never replaced, and distinct chromosomes keep the population diverse).  After ``restart`` generations
without a new best, every member but the best restarts from a hot anneal of
the best.  The initial population (any initializer, cycled as in the GA) is
annealed once before the first generation.

Why annealing: a descent by 3-2 flips stops in local minima that are one or
two edges above the optimum; the anneal crosses those barriers cheaply, and
the crossover combines regions that two runs optimised separately (the
objective is nearly additive over regions).  Measurements are in results/.

Example::

    >>> from mintet.points import stacked
    >>> memetic(stacked(20, 0), seed=3).internal_edges
    0
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from typing import Callable

from . import _core
from .anytime import wall_clock
from .chromosome import core_rng
from .errors import InputError
from .ga import MUTATIONS, Result, core_params, history_recorder, verified
from .initializers import INITS, initial_population
from .problem import Problem, prepare
from .rngs import Stream, as_stream

__all__ = ["MemeticConfig", "memetic", "memetic_population"]

_MEMETIC = _core.MemeticParams()


@dataclass(frozen=True)
class MemeticConfig:
    """The memetic algorithm's settings, with the compiled ``MemeticParams``' defaults.

    ``improve`` and ``generations`` None: the size-dependent defaults
    (``MemeticParams.for_n``: 300 n annealing steps per child up to a cap, 200
    generations up to n = 1000 and a fixed annealing budget beyond);
    ``restart`` 0: never restart; ``patience``: stop after this many generations
    without a new best; ``mutation`` is not used by the algorithm (islands report
    it); ``target`` None: never stop early; ``check`` "all" verifies every member
    after every generation; ``deadline``: a time.time() value at which every
    anneal stops and no generation starts (a wall clock, so that islands on
    other nodes read it alike), None: never.
    """

    population: int = _MEMETIC.population
    generations: int | None = None
    improve: int | None = None
    t_hot: float = _MEMETIC.t_hot
    t_cold: float = _MEMETIC.t_cold
    crossover_rate: float = _MEMETIC.crossover_rate
    restart: int = _MEMETIC.restart
    restart_hot: float = _MEMETIC.restart_hot
    patience: int = _MEMETIC.patience
    init: str = "pulling"
    mutation: str = MUTATIONS[0]
    target: int | None = _MEMETIC.target
    check: str = "sample"
    deadline: float | None = None

    def resolved(self, n: int) -> "MemeticConfig":
        """A copy with ``improve`` and ``generations`` filled in for n points, validated."""
        self.validate()
        sized = self.params().for_n(n)
        c = replace(self, improve=sized.improve, generations=sized.generations)
        c.validate()
        return c

    def validate(self) -> None:
        if self.init not in INITS:
            raise InputError(f"unknown initializer {self.init!r}; choose from: {', '.join(INITS)}")
        if self.population < 1:
            raise InputError(f"population must be at least 1, got {self.population}")
        for name in ("generations", "improve", "restart", "patience"):
            v = getattr(self, name)
            if v is not None and v < 0:
                raise InputError(f"{name} must be >= 0, got {v}")
        for name in ("t_hot", "t_cold", "restart_hot"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be a positive temperature, got {getattr(self, name)}")
        if not 0.0 <= self.crossover_rate <= 1.0:
            raise InputError(f"crossover_rate must be in [0, 1], got {self.crossover_rate}")
        if self.deadline is not None and not (self.deadline > 0 and math.isfinite(self.deadline)):
            raise InputError(f"deadline must be a time.time() value, got {self.deadline}")

    def params(self) -> _core.MemeticParams:
        """The compiled parameter struct (unset improve, generations and target as -1)."""
        return core_params(
            _core.MemeticParams,
            population=self.population,
            generations=-1 if self.generations is None else self.generations,
            improve=-1 if self.improve is None else self.improve,
            t_hot=self.t_hot,
            t_cold=self.t_cold,
            crossover_rate=self.crossover_rate,
            restart=self.restart,
            restart_hot=self.restart_hot,
            patience=self.patience,
            target=-1 if self.target is None else self.target,
            deadline=0.0 if self.deadline is None else self.deadline,
        )

    def to_dict(self) -> dict:
        return asdict(self)


def memetic_population(problem: Problem, config: MemeticConfig, stream: Stream, members: list | None = None,
                       offset: int = 0) -> tuple[_core.Memetic, _core.Population]:
    """The algorithm and its initial population (drawn from ``stream`` unless given), annealed once."""
    if members is None:
        members = initial_population(problem, config.init, config.population, stream, offset)
    algorithm = _core.Memetic(config.params())
    pop = _core.Population(members, core_rng(stream.rng))
    algorithm.initialize(pop)
    return algorithm, pop


def memetic(
    points,
    config: MemeticConfig = MemeticConfig(),
    seed=0,
    callback: Callable[[dict], None] | None = None,
    deadline: float | None = None,
) -> Result:
    """One memetic population on ``points`` until its budget, target, patience or ``deadline``
    (a time.monotonic() value, checked between generations) ends it; the best found, verified."""
    t0 = time.perf_counter()
    problem = prepare(points)
    cfg = config.resolved(problem.n)
    if deadline is not None and cfg.deadline is None:  # the anneals stop at it too
        cfg = replace(cfg, deadline=wall_clock(deadline))
    algorithm, pop = memetic_population(problem, cfg, as_stream(seed))
    history = [pop.stats()]
    if callback:
        callback(history[0])
    record = history_recorder(problem, pop, history, callback, cfg.check == "all", "memetic search")

    def observe(row: dict) -> bool:
        record(row)
        return deadline is not None and time.monotonic() >= deadline

    if deadline is None or time.monotonic() < deadline:
        algorithm.evolve(pop, callback=observe)
    best = verified(problem, pop.best_ever, "memetic search")
    return Result(
        best=best, internal_edges=best.internal_edges, tetrahedra=best.tetrahedra,
        best_generation=pop.best_generation, generations=pop.generation, initial_best=history[0]["best"],
        initial_distinct=history[0]["distinct"], seconds=time.perf_counter() - t0, config=cfg, history=history,
    )
