"""The memetic algorithm: a small population of annealed local optima, recombined.

One generation (:meth:`MemeticPopulation.step`): two parents by binary
tournament; with probability ``crossover_rate`` the SUB crossover of the two
(:mod:`mintet.crossover`), else a copy of one; every child is improved by a
short simulated anneal (:func:`anneal`); a child enters if it is no worse than
the worst member and not already present (the best member is never replaced,
and distinct chromosomes keep the population diverse).  After ``restart``
generations without a new best, every member but the best restarts from a hot
anneal of the best.  The initial population (any initializer, cycled as in the
GA) is annealed once before the first generation.

Why annealing: a descent by 3-2 flips stops in local minima that are one or
two edges above the optimum; a rejection-free anneal (a 2-3 flip weighs
exp(-1/T) against 1 for a 3-2) crosses those barriers cheaply, and the
crossover combines regions that two runs optimised separately (the objective
is nearly additive over regions).  Measured on sphere n = 200 (5M flips):
single anneals end at 184-186 internal edges, this population at 184 in 6 of 6
runs; the paper's GA ends at 187 with ten times its budget.

Both engines run the same algorithm (the compiled one in C++); their random
streams differ.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from typing import Callable

from .crossover import REGION_LIMIT, crossover
from .engine import core, core_rng, resolve_engine, to_python
from .errors import InputError
from .flips import flip22, flip23, flip32, flip44
from .ga import INITS, Result, initial_population
from .problem import Problem, prepare
from .rngs import Stream, as_stream
from .tetra import verify

__all__ = ["MemeticConfig", "MemeticPopulation", "anneal", "memetic"]


@dataclass(frozen=True)
class MemeticConfig:
    """Memetic settings; ``None`` means a size-dependent default (see :meth:`resolved`)."""

    population: int = 4
    generations: int = 200  # budget per island (patience usually ends a run long before)
    improve: int | None = None  # annealing steps per child; None -> 4 n^2 within [1000, 300 n]
    t_hot: float = 0.6
    t_cold: float = 0.08
    crossover_rate: float = 0.5
    restart: int = 6  # generations without a new best before a restart (0: never)
    restart_hot: float = 1.5
    patience: int = 12  # stop after this many generations without a new best
    init: str = "pulling"
    mutation: str = "random"  # not used by the algorithm; kept so islands can report it
    target: int | None = 0
    check: str = "sample"  # as GAConfig.check: "all" verifies every member every generation

    def resolved(self, n: int) -> "MemeticConfig":
        # Steps per child, measured: 100 n reached the proven optimum on 40/40 sets
        # of n <= 30 and 10/10 of n = 50, but on 8/10 of n = 80, where 300 n
        # reached 10/10 (in 2.5 s a run; the exact solver takes 21-56 s there).
        # 4 n^2 joins the two: small sets stay cheap, larger ones get 300 n.
        default = min(300 * n, max(1000, 4 * n * n))
        c = replace(self, improve=default if self.improve is None else self.improve)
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

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------
# the Python reference engine's anneal
# ---------------------------------------------------------------------------


def anneal(T, stream: Stream, steps: int, t0: float, t1: float, target: int | None = 0):
    """Simulated annealing on a Python chromosome (walked in place); returns (best, flips_23, flips_32).

    The chain of the compiled ``anneal``: rejection-free, a 3-2 or count-neutral
    flip weighs 1, a 2-3 flip exp(-1/T); T falls geometrically from t0 to t1.
    The best state is copied only when the chain is about to leave it uphill.
    """
    best, cur_is_best, best_e, n23, n32 = None, True, T.internal_edges, 0, 0
    ratio = math.log(t1 / t0) / steps if steps > 0 else 0.0
    for s in range(steps):
        if target is not None and best_e <= target:
            break
        up = math.exp(-1.0 / (t0 * math.exp(ratio * s)))
        k32 = len(T.c32)
        kn = 0 if T.c22 is None else len(T.c22) + len(T.c44)
        total = k32 + kn + up * len(T.c23)
        if total <= 0:
            break
        u = stream.random() * total
        if u < k32:
            flip32(T, T.c32.items[stream.below(k32)])
            n32 += 1
        elif u < k32 + kn:
            i = stream.below(kn)
            if i < len(T.c22):
                flip22(T, T.c22.items[i])
            else:
                flip44(T, T.c44.items[i - len(T.c22)])
        else:
            if cur_is_best:
                best, cur_is_best = T.copy(), False
            flip23(T, T.c23.items[stream.below(len(T.c23))])
            n23 += 1
        if T.internal_edges < best_e:
            best_e, cur_is_best = T.internal_edges, True
    return (T if cur_is_best else best), n23, n32


# ---------------------------------------------------------------------------
# the population
# ---------------------------------------------------------------------------


class MemeticPopulation:
    """A memetic population; the interface of :class:`mintet.ga.Population` (step, stats, migration)."""

    def __init__(self, problem: Problem, config: MemeticConfig, stream: Stream, members: list | None = None,
                 offset: int = 0, engine: str | None = None):
        self.problem = problem
        self.config = cfg = config.resolved(problem.n)
        self.engine = resolve_engine(engine)
        if members is None:
            members = initial_population(problem, cfg.init, cfg.population, stream, offset, self.engine)
        self.stream = stream
        self.generation = 0
        self.migrants_in = 0
        self.stale = 0
        self.restarts = 0
        self.last_stats: dict = {}
        target = -1 if cfg.target is None else cfg.target
        if self.engine == "cpp":
            self._pop = core().Population(
                members, elitism=1, crossover_rate=cfg.crossover_rate, mutation_rate=0.0, flip_rate=0.5,
                ranking=False, region_limit=REGION_LIMIT, target=target, rng=core_rng(stream.rng),
            )
            self._pop.improve_all(cfg.improve, cfg.t_hot, cfg.t_cold)
        else:
            self._members = []
            for T in members:
                best, _, _ = anneal(T.copy(), stream, cfg.improve, cfg.t_hot, cfg.t_cold, cfg.target)
                self._members.append(best)
            self._best = min(self._members, key=lambda T: T.internal_edges)
            self._best_generation = 0

    # -- the population interface -------------------------------------------
    @property
    def members(self) -> list:
        return self._pop.members if self.engine == "cpp" else self._members

    @property
    def fit(self) -> list[int]:
        return self._pop.fit if self.engine == "cpp" else [T.internal_edges for T in self._members]

    @property
    def best_ever(self):
        return self._pop.best_ever if self.engine == "cpp" else self._best

    @property
    def best_generation(self) -> int:
        return self._pop.best_generation if self.engine == "cpp" else self._best_generation

    def ranking(self) -> list[int]:
        fit = self.fit
        return sorted(range(len(fit)), key=fit.__getitem__)

    def distinct(self) -> int:
        return len({T.zkey for T in self.members})

    def stats(self, **counts) -> dict:
        fit = self.fit
        return {"generation": self.generation, "best": min(fit), "mean": sum(fit) / len(fit), "worst": max(fit),
                "distinct": self.distinct(), **counts}

    def done(self) -> bool:
        t = self.config.target
        return t is not None and self.best_ever.internal_edges <= t

    def converged(self) -> bool:
        """No new best for ``patience`` generations (the island has stopped improving)."""
        return self.stale >= self.config.patience

    def step(self) -> dict:
        cfg = self.config
        if self.engine == "cpp":
            s = self._pop.memetic_step(cfg.improve, cfg.t_hot, cfg.t_cold, cfg.crossover_rate, cfg.restart,
                                       cfg.restart_hot)
            self.generation = self._pop.generation
            self.restarts = self._pop.restarts
            # The compiled stale counter restarts at each restart; patience counts across them.
            self.stale = 0 if self._pop.best_generation == self.generation else self.stale + 1
        else:
            s = self._step_python()
        if cfg.check == "all":
            for T in self.members:
                v = verify(self.problem, T.tet_array())
                if not v:
                    raise AssertionError(f"memetic search produced an invalid tetrahedralization: {v.reason}")
        self.last_stats = s
        return s

    def _step_python(self) -> dict:
        cfg, stream, P = self.config, self.stream, self._members
        size = len(P)

        def tournament() -> int:
            i, j = stream.below(size), stream.below(size)
            return j if P[j].internal_edges < P[i].internal_edges else i

        before = self._best.internal_edges
        n23 = n32 = attempts = effective = 0
        a, b = tournament(), tournament()
        if size >= 2 and a != b and stream.random() < cfg.crossover_rate:
            attempts += 1
            x = crossover(P[a], P[b], stream)
            effective += x.effective
            kids = [x.child1, x.child2]
        else:
            kids = [P[a].copy()]
        for kid in kids:
            kid, k23, k32 = anneal(kid, stream, cfg.improve, cfg.t_hot, cfg.t_cold, cfg.target)
            n23, n32 = n23 + k23, n32 + k32
            if any(m.zkey == kid.zkey for m in P):
                continue
            fit = [m.internal_edges for m in P]
            keep = fit.index(min(fit))
            if size == 1:
                if kid.internal_edges <= fit[0]:
                    P[0] = kid
                continue
            worst = max((i for i in range(size) if i != keep), key=lambda i: (fit[i], i))
            if kid.internal_edges <= fit[worst]:
                P[worst] = kid
        self.generation += 1
        self._note_best()
        self.stale = 0 if self._best.internal_edges < before else self.stale + 1
        if cfg.restart and self.stale and self.stale % cfg.restart == 0 and size > 1:
            keep = [m.internal_edges for m in P].index(self._best.internal_edges)
            for i in range(size):
                if i != keep:
                    P[i], k23, k32 = anneal(P[keep].copy(), stream, cfg.improve, cfg.restart_hot, cfg.t_cold,
                                            cfg.target)
                    n23, n32 = n23 + k23, n32 + k32
            self.restarts += 1
            self._note_best()
        return self.stats(flips_23=n23, flips_32=n32, crossovers=effective, crossover_attempts=attempts)

    def _note_best(self) -> None:
        b = min(self._members, key=lambda T: T.internal_edges)
        if b.internal_edges < self._best.internal_edges:
            self._best, self._best_generation = b, self.generation

    def emigrants(self, m: int) -> list:
        if self.engine == "cpp":
            return self._pop.emigrants(m)
        return [self._members[i] for i in self.ranking()[:m]]

    def immigrate(self, migrants: list) -> int:
        """Fair replacement: a migrant replaces the worst member other than the best if strictly better."""
        if self.engine == "cpp":
            got = self._pop.immigrate(migrants)
        else:
            got = 0
            for mig in sorted(migrants, key=lambda T: T.internal_edges):
                fit = [T.internal_edges for T in self._members]
                keep = fit.index(min(fit))
                cands = [i for i in range(len(fit)) if i != keep] or [keep]
                worst = max(cands, key=lambda i: (fit[i], i))
                if mig.internal_edges < fit[worst]:
                    self._members[worst] = mig
                    got += 1
            self._note_best()
        self.migrants_in += got
        return got


def memetic(
    points,
    config: MemeticConfig = MemeticConfig(),
    seed=0,
    callback: Callable[[dict], None] | None = None,
    engine: str | None = None,
    deadline: float | None = None,
) -> Result:
    """One memetic population on ``points`` until its budget, target, patience or ``deadline``
    (a time.monotonic() value) ends it; the best found, verified."""
    t0 = time.perf_counter()
    problem = prepare(points)
    cfg = config.resolved(problem.n)
    stream = as_stream(seed)
    pop = MemeticPopulation(problem, cfg, stream, engine=engine)
    history = [pop.stats(flips_23=0, flips_32=0, crossovers=0, crossover_attempts=0)]
    if callback:
        callback(history[0])
    for _ in range(cfg.generations):
        if pop.done() or pop.converged() or (deadline is not None and time.monotonic() >= deadline):
            break
        s = pop.step()
        history.append(s)
        if callback:
            callback(s)
    best = to_python(problem, pop.best_ever)
    v = best.verify()
    if not v:
        raise AssertionError(f"memetic search produced an invalid tetrahedralization: {v.reason}")
    return Result(
        best=best, internal_edges=best.internal_edges, tetrahedra=best.tetrahedra,
        best_generation=pop.best_generation, generations=pop.generation, initial_best=history[0]["best"],
        initial_distinct=history[0]["distinct"], seconds=time.perf_counter() - t0, config=cfg, history=history,
    )
