"""Migration policies: which members leave an island, and how arrivals enter one.

A selection policy picks the emigrants of a population (``select(pop)``); a
replacement policy offers migrants to a population (``replace(pop, migrants)``,
returning how many entered).  They act on a compiled ``mintet._core.Population``
through its small interface -- ``fit``, ``members``, ``ranking()``,
``set_member(i, T)``, ``note_best()`` and the ``migrants_in`` counter -- so the
one implementation of fair replacement serves the GA and the memetic islands.

Example::

    >>> from mintet import _core
    >>> from mintet.chromosome import core_rng
    >>> from mintet.initializers import initial_population
    >>> from mintet.problem import prepare
    >>> from mintet.points import sphere
    >>> from mintet.rngs import as_stream
    >>> pr = prepare(sphere(12, 0))
    >>> pop = _core.Population(initial_population(pr, "rp", 4, as_stream(0)), core_rng(as_stream(1).rng))
    >>> best = SelectBest(1).select(pop)[0]
    >>> best.internal_edges == min(pop.fit)
    True
"""

from __future__ import annotations

from dataclasses import dataclass

from mintet.errors import InputError

__all__ = ["SelectBest", "FairReplace"]


@dataclass(frozen=True)
class SelectBest:
    """The k best members, best first (ties by index): the same objects, shared (members never change)."""

    k: int = 1

    def __post_init__(self):
        if self.k < 0:
            raise InputError(f"migrants must be >= 0, got {self.k}")

    def select(self, pop) -> list:
        members = pop.members
        return [members[i] for i in pop.ranking()[: self.k]]


@dataclass(frozen=True)
class FairReplace:
    """Each migrant, best first, replaces the current worst unprotected member if strictly better.

    ``protect``: how many of the best members (by the ranking before the
    migrants arrive) are never replaced -- the GA's elite, or the memetic
    algorithm's best.  The worst is the member of most internal edges, ties by
    the highest index.  Accepted migrants count in ``pop.migrants_in`` and may
    become the population's best ever.
    """

    protect: int = 1

    def __post_init__(self):
        if self.protect < 0:
            raise InputError(f"protect must be >= 0, got {self.protect}")

    def replace(self, pop, migrants: list) -> int:
        fit = list(pop.fit)
        protected = set(pop.ranking()[: self.protect])
        open_places = [i for i in range(len(fit)) if i not in protected]
        accepted = 0
        if open_places:
            for mig in sorted(migrants, key=lambda T: T.internal_edges):
                worst = max(open_places, key=lambda i: (fit[i], i))
                if mig.internal_edges < fit[worst]:
                    pop.set_member(worst, mig)
                    fit[worst] = mig.internal_edges
                    accepted += 1
        pop.migrants_in += accepted
        pop.note_best()
        return accepted
