"""The genetic algorithm of Chen, Hsieh and Wang, exact and reproducible.

One generation: the K best chromosomes (elitism) pass unchanged; the rest of
the new population is filled by pairs of parents drawn by roulette wheel,
crossed (SUB crossover) with probability ``crossover_rate`` and otherwise
copied, and each child is mutated (one flip) with probability
``mutation_rate``.  Fitness is the internal-edge count, lower is better.

Roulette weight: ``worst - e + 1`` within the population, so the worst
chromosome keeps weight 1 and every edge fewer adds 1.  Ties in ranking are
broken by position in the population, which is itself deterministic.

All randomness comes from one Generator (seeded by ``seed``), drawn through
:class:`mintet.rngs.Stream`; nothing iterates over an unordered set where the
order reaches a choice.  Chromosomes are never changed after they enter a
population (a mutated child is a fresh copy), so unchanged children share
their parent's object instead of copying it.
"""

from __future__ import annotations

import time
from bisect import bisect_right
from dataclasses import asdict, dataclass, field, replace
from typing import Callable

import numpy as np

from .crossover import REGION_LIMIT, crossover
from .engine import chromosome, core, core_rng, placing_tets, resolve_engine, to_python
from .errors import InputError
from .flips import ensure_candidates, mutate
from .initializers import AXIS_ORDERS, axis_order, pulling_order, pulling_tets, random_order
from .problem import Problem, prepare
from .rngs import Stream, as_stream
from .tetra import Tetrahedralization, verify

__all__ = [
    "GAConfig",
    "Population",
    "CompiledPopulation",
    "make_population",
    "Result",
    "evolve",
    "initial_population",
    "INITS",
    "MUTATIONS",
]

INITS = ("rp", "op", "pulling")
MUTATIONS = ("random", "ranking")
CHECKS = ("none", "sample", "all")


@dataclass(frozen=True)
class GAConfig:
    """GA settings; ``None`` means the paper's size-dependent default."""

    generations: int | None = None  # 20 n
    population: int | None = None  # 40 for n <= 15, else 50
    crossover_rate: float = 0.05
    elitism: int = 1
    mutation_rate: float = 0.7
    flip_rate: float = 0.5  # probability that a mutation tries a 3-2 flip
    mutation: str = "random"  # or "ranking"
    init: str = "rp"  # rp | op | pulling
    target: int | None = 0  # stop once the best has at most this many internal edges
    check: str = "sample"  # verify: "all" chromosomes every generation, "sample" each new best, "none"

    def resolved(self, n: int) -> "GAConfig":
        """A copy with the defaults filled in for n points, validated."""
        c = replace(
            self,
            generations=20 * n if self.generations is None else self.generations,
            population=(40 if n <= 15 else 50) if self.population is None else self.population,
        )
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

    def to_dict(self) -> dict:
        return asdict(self)


def initial_population(
    problem: Problem, init: str, size: int, stream: Stream, offset: int = 0, engine: str = "python"
) -> list:
    """``size`` chromosomes of ``engine`` from one initializer.

    rp: a fresh random order each; op: cycling through the axis orders (x, y, z,
    ascending then descending); pulling: cycling through the vertices by
    decreasing hull degree.  ``offset`` starts the cycle elsewhere (islands).
    Duplicates are kept (as one shared object); the statistics count distinct
    chromosomes.  Both engines draw the same random numbers here.
    """
    out: list = []
    cache: dict = {}
    apexes = pulling_order(problem) if init == "pulling" else None
    for i in range(size):
        if init == "rp":
            T = chromosome(problem, placing_tets(problem, random_order(problem, stream), engine), engine)
        elif init == "op":
            key = AXIS_ORDERS[(i + offset) % len(AXIS_ORDERS)]
            if key not in cache:
                cache[key] = chromosome(problem, placing_tets(problem, axis_order(problem.points, *key), engine), engine)
            T = cache[key]
        elif init == "pulling":
            key = apexes[(i + offset) % len(apexes)]
            if problem.hull.degenerate:
                # A fresh random triangulation of the polygonal facets per chromosome,
                # so the population does not start with one frozen choice.
                T = chromosome(problem, pulling_tets(problem, key, stream), engine)
            else:
                if key not in cache:
                    cache[key] = chromosome(problem, pulling_tets(problem, key), engine)
                T = cache[key]
        else:
            raise InputError(f"unknown initializer {init!r}; choose from: {', '.join(INITS)}")
        out.append(T)
    return out


class Population:
    """One GA population: ``step()`` runs a generation and returns its statistics."""

    def __init__(self, problem: Problem, config: GAConfig, stream: Stream, members: list | None = None, offset: int = 0):
        self.problem = problem
        self.config = config.resolved(problem.n)
        self.stream = stream
        self.members = (
            members
            if members is not None
            else initial_population(problem, self.config.init, self.config.population, stream, offset)
        )
        self.generation = 0
        self.best_ever = self.best().copy()
        self.best_generation = 0
        self.migrants_in = 0
        self.last_stats: dict = {}

    # -- queries ---------------------------------------------------------------
    @property
    def members(self) -> list[Tetrahedralization]:
        return self._members

    @members.setter
    def members(self, value: list[Tetrahedralization]) -> None:
        self._members = value
        self.fit = [T.internal_edges for T in value]  # always in step with the members

    def fitness(self) -> list[int]:
        return list(self.fit)

    def ranking(self) -> list[int]:
        """Member indices from best to worst; ties by index."""
        fit = self.fit
        return sorted(range(len(fit)), key=fit.__getitem__)  # sort is stable: ties by index

    def best(self) -> Tetrahedralization:
        fit = self.fit
        return self.members[fit.index(min(fit))]

    def distinct(self) -> int:
        return len({T.zkey for T in self.members})

    def stats(self, **counts) -> dict:
        fit = self.fit
        return {
            "generation": self.generation,
            "best": min(fit),
            "mean": sum(fit) / len(fit),
            "worst": max(fit),
            "distinct": self.distinct(),
            **counts,
        }

    # -- evolution -------------------------------------------------------------
    def _roulette(self, fit: list[int]):
        worst = max(fit)
        cum = []
        total = 0
        for e in fit:
            total += worst - e + 1
            cum.append(total)
        stream = self.stream

        def pick() -> int:
            return bisect_right(cum, stream.random() * total)

        return pick

    def step(self) -> dict:
        """One generation; returns its statistics (after the generation)."""
        cfg = self.config
        stream = self.stream
        old = self.members
        fit = self.fit
        order = self.ranking()
        new = [old[i] for i in order[: cfg.elitism]]
        pick = self._roulette(fit)
        ranking = cfg.mutation == "ranking"
        n23 = n32 = attempts = effective = 0
        size = len(old)
        while len(new) < size:
            p1, p2 = old[pick()], old[pick()]
            if stream.random() < cfg.crossover_rate:
                attempts += 1
                x = crossover(p1, p2, stream)
                effective += x.effective
                kids = [x.child1, x.child2]
                fresh = [True, True]
            else:
                kids = [p1, p2]
                fresh = [False, False]
            for k in range(2):
                if len(new) >= size:
                    break
                T = kids[k]
                if stream.random() < cfg.mutation_rate:
                    if not fresh[k]:
                        T = T.copy()
                    kind = mutate(T, stream, cfg.flip_rate, ranking)
                    if kind == "23":
                        n23 += 1
                    elif kind == "32":
                        n32 += 1
                new.append(T)
        self.members = new
        self.generation += 1
        if cfg.check == "all":
            for T in new:
                _assert_valid(T)
        b = self.best()
        if b.internal_edges < self.best_ever.internal_edges:
            if cfg.check == "sample":
                _assert_valid(b)
            self.best_ever = b.copy()
            self.best_generation = self.generation
        self.last_stats = self.stats(flips_23=n23, flips_32=n32, crossovers=effective, crossover_attempts=attempts)
        return self.last_stats

    # -- migration (used by islands) -------------------------------------------
    def emigrants(self, m: int) -> list[Tetrahedralization]:
        """The m best chromosomes, best first (shared: chromosomes are never changed in place)."""
        return [self.members[i] for i in self.ranking()[:m]]

    def immigrate(self, migrants: list[Tetrahedralization]) -> int:
        """Fair replacement: each migrant (best first) replaces the current worst
        non-elite chromosome if it is strictly better; returns how many entered."""
        elite = set(self.ranking()[: self.config.elitism])
        accepted = 0
        for mig in sorted(migrants, key=lambda T: T.internal_edges):
            fit = self.fit
            cands = [i for i in range(len(fit)) if i not in elite]
            if not cands:
                break
            worst = max(cands, key=lambda i: (fit[i], i))
            if mig.internal_edges < fit[worst]:
                ensure_candidates(mig)
                self._members[worst] = mig
                self.fit[worst] = mig.internal_edges
                accepted += 1
        self.migrants_in += accepted
        b = self.best()
        if b.internal_edges < self.best_ever.internal_edges:
            if self.config.check != "none":
                _assert_valid(b)
            self.best_ever = b.copy()
            self.best_generation = self.generation
        return accepted

    def done(self) -> bool:
        t = self.config.target
        return t is not None and self.best_ever.internal_edges <= t


class CompiledPopulation:
    """:class:`Population`'s interface with the generation loop in the compiled core.

    Members are :class:`mintet._core.Tetra` objects.  ``check``: "all" verifies
    every member after every generation; "sample" and "none" leave verification
    to whoever reports a result (:func:`evolve` verifies its best, islands their
    reports): an intermediate best that is superseded is never reported, and
    verifying each (0.7 ms at n = 30) would cost more than the run.
    """

    def __init__(self, problem: Problem, config: GAConfig, stream: Stream, members: list | None = None, offset: int = 0):
        self.problem = problem
        self.config = cfg = config.resolved(problem.n)
        if members is None:
            members = initial_population(problem, cfg.init, cfg.population, stream, offset, engine="cpp")
        self._pop = core().Population(
            members,
            elitism=cfg.elitism,
            crossover_rate=cfg.crossover_rate,
            mutation_rate=cfg.mutation_rate,
            flip_rate=cfg.flip_rate,
            ranking=cfg.mutation == "ranking",
            region_limit=REGION_LIMIT,
            target=-1 if cfg.target is None else cfg.target,
            rng=core_rng(stream.rng),
        )
        self.last_stats: dict = {}

    @property
    def members(self) -> list:
        return self._pop.members

    @property
    def fit(self) -> list[int]:
        return self._pop.fit

    @property
    def generation(self) -> int:
        return self._pop.generation

    @property
    def best_ever(self):
        return self._pop.best_ever

    @property
    def best_generation(self) -> int:
        return self._pop.best_generation

    @property
    def migrants_in(self) -> int:
        return self._pop.migrants_in

    def fitness(self) -> list[int]:
        return list(self.fit)

    def ranking(self) -> list[int]:
        return self._pop.ranking()

    def best(self):
        fit = self.fit
        return self.members[fit.index(min(fit))]

    def distinct(self) -> int:
        return len({T.zkey for T in self.members})

    def stats(self, **counts) -> dict:
        s = self._pop.stats()
        for k in ("flips_23", "flips_32", "crossovers", "crossover_attempts"):
            del s[k]
        s.update(counts)
        return s

    def step(self) -> dict:
        self.last_stats = self._pop.step()
        if self.config.check == "all":
            for T in self.members:
                _assert_valid_tets(self.problem, T)
        return self.last_stats

    def emigrants(self, m: int) -> list:
        return self._pop.emigrants(m)

    def immigrate(self, migrants: list) -> int:
        return self._pop.immigrate(migrants)

    def done(self) -> bool:
        return self._pop.done()


def make_population(
    problem: Problem, config: GAConfig, stream: Stream, members: list | None = None, offset: int = 0, engine: str | None = None
):
    """A :class:`Population` (engine "python") or :class:`CompiledPopulation` ("cpp"; see :mod:`mintet.engine`)."""
    cls = CompiledPopulation if resolve_engine(engine) == "cpp" else Population
    return cls(problem, config, stream, members, offset)


def _assert_valid(T: Tetrahedralization) -> None:
    v = T.verify()
    if not v:
        raise AssertionError(f"GA produced an invalid tetrahedralization: {v.reason}")


def _assert_valid_tets(problem: Problem, T) -> None:
    v = verify(problem, T.tet_array())
    if not v:
        raise AssertionError(f"GA produced an invalid tetrahedralization: {v.reason}")


@dataclass
class Result:
    """What a GA run returns: the best tetrahedralization and how it got there."""

    best: Tetrahedralization
    internal_edges: int
    tetrahedra: int
    best_generation: int
    generations: int
    initial_best: int
    initial_distinct: int
    seconds: float
    config: GAConfig
    history: list[dict] = field(default_factory=list)


def evolve(
    points,
    config: GAConfig = GAConfig(),
    seed=0,
    callback: Callable[[dict], None] | None = None,
    engine: str | None = None,
) -> Result:
    """Run the GA on ``points`` (array or Problem) and return the best found (verified).

    Statistics of generation 0 (the initial population) and of every later
    generation go to ``callback`` and to ``Result.history``.  ``engine``: see
    :mod:`mintet.engine`; ``Result.best`` is a Tetrahedralization either way.
    """
    t0 = time.perf_counter()
    problem = prepare(points)
    cfg = config.resolved(problem.n)
    stream = as_stream(seed)
    pop = make_population(problem, cfg, stream, engine=engine)
    history = [pop.stats(flips_23=0, flips_32=0, crossovers=0, crossover_attempts=0)]
    initial_best, initial_distinct = history[0]["best"], history[0]["distinct"]
    if callback:
        callback(history[0])
    for _ in range(cfg.generations):
        if pop.done():
            break
        s = pop.step()
        history.append(s)
        if callback:
            callback(s)
    best = to_python(problem, pop.best_ever)
    _assert_valid(best)
    return Result(
        best=best,
        internal_edges=best.internal_edges,
        tetrahedra=best.tetrahedra,
        best_generation=pop.best_generation,
        generations=pop.generation,
        initial_best=initial_best,
        initial_distinct=initial_distinct,
        seconds=time.perf_counter() - t0,
        config=cfg,
        history=history,
    )
