"""One island: an algorithm and its population, evolved k generations at a time, trading migrants.

:class:`Island` is plain Python around compiled objects; :func:`remote_island`
wraps it as a Ray actor class.  Everything that crosses an island boundary is
plain data (points, a config, a seed, policies, stat dicts, tet lists), so the
same object behaves identically in-process and as an actor.  Migrants always
travel as tet lists and are rebuilt on arrival, also in-process: a rebuilt
chromosome has its candidate sets in canonical order, a copy keeps its
history's order, and the two would draw different flips from the same random
numbers.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from mintet import _core
from mintet.chromosome import chromosome, core_rng
from mintet.ga import GAConfig
from mintet.initializers import initial_population
from mintet.memetic import MemeticConfig, memetic_population
from mintet.problem import prepare
from mintet.rngs import Stream

from .migration import FairReplace, SelectBest

if TYPE_CHECKING:  # Ray is imported only when an actor class is asked for
    from ray.actor import ActorClass

__all__ = ["Island", "ROW_COLUMNS", "remote_island"]

# The columns of a per-(island, generation) statistics row, in order ("seconds" is timing).
ROW_COLUMNS = (
    "island",
    "init",
    "mutation",
    "generation",
    "best",
    "mean",
    "worst",
    "distinct",
    "flips_23",
    "flips_32",
    "crossovers",
    "migrants_in",
    "seconds",
)

TetList = list[list[int]]


class Island:
    """A population of one algorithm on one point set, driven from outside.

    ``config`` is a GAConfig (the paper's GA) or a MemeticConfig (the memetic
    algorithm); it is resolved for n points (init, mutation, population,
    generations and target are all taken from it); ``seed`` (int or
    SeedSequence) is the island's whole randomness; ``offset`` starts the
    op/pulling cycle elsewhere so that two islands with the same initializer do
    not start identical.  ``selection`` picks the emigrants (default: the best
    one); ``replacement`` admits migrants (default: fair replacement that
    protects the GA's elite, or the memetic population's best).
    """

    def __init__(self, points, config: GAConfig | MemeticConfig, seed, *, index: int = 0, offset: int = 0,
                 selection: SelectBest | None = None, replacement: FairReplace | None = None):
        t0 = time.perf_counter()
        self.index = index
        self.problem = prepare(points)
        self.config = cfg = config.resolved(self.problem.n)
        stream = Stream(np.random.default_rng(seed))
        if isinstance(cfg, MemeticConfig):
            self.algorithm, self.population = memetic_population(self.problem, cfg, stream, offset=offset)
            protect = 1
        else:
            members = initial_population(self.problem, cfg.init, cfg.population, stream, offset)
            self.population = _core.Population(members, core_rng(stream.rng))
            self.algorithm = _core.GA(cfg.params())
            protect = cfg.elitism
        self.selection = selection or SelectBest()
        self.replacement = replacement or FairReplace(protect)
        self._arrived = 0  # migrants accepted since the last generation: reported in the next row
        self._initial = self._row(self.population.stats(), time.perf_counter() - t0)

    def _row(self, stats: dict, seconds: float) -> dict:
        row = {"island": self.index, "init": self.config.init, "mutation": self.config.mutation}
        row.update({c: stats[c] for c in ROW_COLUMNS[3:11]})
        row["migrants_in"] = self._arrived
        row["seconds"] = seconds
        self._arrived = 0
        return row

    def initial(self) -> dict:
        """The generation-0 row (the initial population; seconds = time to build it)."""
        return dict(self._initial)

    def evolve(self, k: int) -> list[dict]:
        """Run up to k generations (fewer once done, out of budget or converged); one row per generation.

        A row's ``migrants_in`` counts the migrants accepted just before that generation.
        """
        rows: list[dict] = []
        last = [time.perf_counter()]

        def row(stats: dict) -> None:
            now = time.perf_counter()
            rows.append(self._row(stats, now - last[0]))
            last[0] = now

        self.algorithm.evolve(self.population, k, row)
        return rows

    def emigrants(self, m: int | None = None) -> list[TetList]:
        """Tet lists of the chromosomes the selection policy picks (or the m best), best first."""
        policy = self.selection if m is None else SelectBest(m)
        return [T.tet_array().tolist() for T in policy.select(self.population)]

    def immigrate(self, tet_lists: list[TetList]) -> int:
        """Offer migrants (in the given order) to the replacement policy; returns how many entered."""
        migrants = [chromosome(self.problem, tets) for tets in tet_lists]
        accepted = self.replacement.replace(self.population, migrants)
        self._arrived += accepted
        return accepted

    def epoch(self, tet_lists: list[TetList], k: int) -> tuple[list[dict], list[TetList]]:
        """immigrate(tet_lists), evolve(k), emigrants(): one epoch in one call (one Ray round trip)."""
        self.immigrate(tet_lists)
        rows = self.evolve(k)
        return rows, self.emigrants()

    def best(self) -> tuple[int, TetList]:
        """(internal edges, tets) of the best chromosome this island has ever held."""
        T = self.population.best_ever
        return T.internal_edges, T.tet_array().tolist()

    def report(self) -> dict:
        """The island's final summary: best, best_generation, generation, migrants_in, tets."""
        pop = self.population
        edges, tets = self.best()
        return {
            "island": self.index,
            "best": edges,
            "best_generation": pop.best_generation,
            "generation": pop.generation,
            "migrants_in": pop.migrants_in,
            "tets": tets,
        }

    def done(self) -> bool:
        """Has the island's best reached the target?"""
        return self.algorithm.done(self.population)


def remote_island(**options) -> ActorClass:
    """``ray.remote(Island)`` (with actor ``options``), built on call so importing needs no Ray.

    Actors keep Ray's default of 1 CPU to be placed and 0 while alive, so three
    islands fit on a 2-CPU machine (they then share its cores).
    """
    import ray

    cls = ray.remote(Island)
    return cls.options(**options) if options else cls
