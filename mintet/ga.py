"""The genetic algorithm of Chen, Hsieh and Wang: its settings, and one run of it.

The algorithm is the compiled ``mintet._core.GA`` (mintet/core/ga.hpp): one
generation keeps the K best chromosomes (elitism), fills the rest of the new
population with pairs of parents drawn by roulette wheel (weight worst - e + 1),
crossed (SUB crossover) with probability ``crossover_rate`` and otherwise
copied, and mutates each child (one flip) with probability ``mutation_rate``.
Fitness is the internal-edge count, lower is better.  This module holds
:class:`GAConfig` (validation, documentation, and the compiled ``GAParams`` it
stands for; its defaults are read from that struct) and :func:`evolve`.

Randomness: the initial population is drawn from the run's numpy Generator
(through :class:`mintet.rngs.Stream`), then the compiled generator is seeded
with four words from it (:func:`mintet.chromosome.core_rng`).

Example::

    >>> from mintet.points import stacked
    >>> r = evolve(stacked(12, 0), GAConfig(generations=50), seed=1)
    >>> r.internal_edges, r.tetrahedra
    (0, 9)
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace
from typing import Callable

from . import _core
from .chromosome import core_rng
from .errors import InputError
from .initializers import INITS, initial_population
from .problem import Problem, prepare
from .reference.verify import verify
from .rngs import as_stream

__all__ = ["GAConfig", "Result", "evolve", "core_params", "INITS", "MUTATIONS"]

MUTATIONS = ("random", "ranking")
CHECKS = ("none", "sample", "all")

_GA = _core.GAParams()


def core_params(kind, **values):
    """A compiled parameter struct of type ``kind`` with ``values`` set (the rest at its defaults)."""
    p = kind()
    for name, value in values.items():
        setattr(p, name, value)
    return p


@dataclass(frozen=True)
class GAConfig:
    """The GA's settings; ``None`` sizes mean the paper's size-dependent defaults (``GAParams.for_n``).

    ``mutation``: "random" or "ranking" (degree-ranked flips); ``init``: rp, op or
    pulling; ``target``: stop once the best has at most this many internal edges
    (None: never); ``check``: verify "all" members after every generation, or
    only the result ("sample", "none").
    """

    generations: int | None = None
    population: int | None = None
    crossover_rate: float = _GA.crossover_rate
    elitism: int = _GA.elitism
    mutation_rate: float = _GA.mutation_rate
    flip_rate: float = _GA.flip_rate  # probability that a mutation tries a 3-2 flip
    mutation: str = MUTATIONS[int(_GA.ranking)]
    init: str = INITS[0]
    target: int | None = _GA.target
    check: str = "sample"

    def sized(self, n: int) -> "GAConfig":
        """A copy with the unset sizes (generations, population) filled in for n points (not validated)."""
        full = _core.GAParams().for_n(n)
        return replace(
            self,
            generations=full.generations if self.generations is None else self.generations,
            population=full.population if self.population is None else self.population,
        )

    def resolved(self, n: int) -> "GAConfig":
        """A copy with the defaults filled in for n points, validated."""
        self.validate()
        c = self.sized(n)
        c.validate()
        return c

    def validate(self) -> None:
        if self.init not in INITS:
            raise InputError(f"unknown initializer {self.init!r}; choose from: {', '.join(INITS)}")
        if self.mutation not in MUTATIONS:
            raise InputError(f"unknown mutation {self.mutation!r}; choose from: {', '.join(MUTATIONS)}")
        if self.check not in CHECKS:
            raise InputError(f"unknown check mode {self.check!r}; choose from: {', '.join(CHECKS)}")
        for name in ("crossover_rate", "mutation_rate", "flip_rate"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"{name} must be in [0, 1], got {v}")
        if self.population is not None and self.population < 1:
            raise InputError(f"population must be at least 1, got {self.population}")
        if self.generations is not None and self.generations < 0:
            raise InputError(f"generations must be >= 0, got {self.generations}")
        if self.elitism < 0 or (self.population is not None and self.elitism > self.population):
            raise InputError(f"elitism must be in 0..population, got {self.elitism}")

    def params(self) -> _core.GAParams:
        """The compiled parameter struct (unset sizes and target as -1)."""
        return core_params(
            _core.GAParams,
            generations=-1 if self.generations is None else self.generations,
            population=-1 if self.population is None else self.population,
            elitism=self.elitism,
            crossover_rate=self.crossover_rate,
            mutation_rate=self.mutation_rate,
            flip_rate=self.flip_rate,
            ranking=self.mutation == "ranking",
            target=-1 if self.target is None else self.target,
        )

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class Result:
    """What a search returns: the best tetrahedralization (a compiled chromosome) and how it got there."""

    best: _core.Tetra
    internal_edges: int
    tetrahedra: int
    best_generation: int
    generations: int
    initial_best: int
    initial_distinct: int
    seconds: float
    config: object
    history: list[dict] = field(default_factory=list)


def verified(problem: Problem, T, what: str):
    """``T`` if it passes the exact certificate, else AssertionError (a search must never report it)."""
    v = verify(problem, T.tet_array())
    if not v:
        raise AssertionError(f"{what} produced an invalid tetrahedralization: {v.reason}")
    return T


def history_recorder(problem: Problem, pop, history: list, callback, check_all: bool, what: str):
    """The callback a compiled evolve gets: each row into ``history`` (and to ``callback``), members checked if asked."""

    def observe(row: dict) -> None:
        history.append(row)
        if check_all:
            for T in pop.members:
                verified(problem, T, what)
        if callback:
            callback(row)

    return observe


def evolve(
    points,
    config: GAConfig = GAConfig(),
    seed=0,
    callback: Callable[[dict], None] | None = None,
) -> Result:
    """Run the GA on ``points`` (array or Problem) and return the best found (verified).

    Statistics of generation 0 (the initial population) and of every later
    generation go to ``callback`` (as each generation ends) and to ``Result.history``.
    """
    t0 = time.perf_counter()
    problem = prepare(points)
    cfg = config.resolved(problem.n)
    stream = as_stream(seed)
    members = initial_population(problem, cfg.init, cfg.population, stream)
    pop = _core.Population(members, core_rng(stream.rng))
    history = [pop.stats()]
    if callback:
        callback(history[0])
    observe = history_recorder(problem, pop, history, callback, cfg.check == "all", "GA")
    _core.GA(cfg.params()).evolve(pop, callback=observe)
    best = verified(problem, pop.best_ever, "GA")
    return Result(
        best=best,
        internal_edges=best.internal_edges,
        tetrahedra=best.tetrahedra,
        best_generation=pop.best_generation,
        generations=pop.generation,
        initial_best=history[0]["best"],
        initial_distinct=history[0]["distinct"],
        seconds=time.perf_counter() - t0,
        config=cfg,
        history=history,
    )
