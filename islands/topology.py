"""Migration topologies: who sends migrants to whom in each epoch, as directed (src, dst) edges.

A topology is an object over k islands with ``edges(epoch, rng)``: the sorted
tuple of distinct (src, dst) pairs of that epoch, so that the delivery order
(destinations in island order, each receiving its sources in island order) is
a function of the topology, the epoch and the draws alone.  :class:`Random`
draws from ``rng`` (the archipelago's own generator); the others ignore both.

Example::

    >>> Ring(3).edges(0, None)
    ((0, 1), (1, 2), (2, 0))
    >>> sources(Ring(3).edges(0, None), 3)
    [(2,), (0,), (1,)]
"""

from __future__ import annotations

from dataclasses import dataclass

from mintet.errors import InputError

__all__ = ["TOPOLOGIES", "Edges", "Topology", "Ring", "Complete", "Random", "Unconnected", "Explicit",
           "topology", "sources"]

Edges = tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class Topology:
    """k islands and no edges (the base of the named topologies)."""

    k: int

    def edges(self, epoch: int, rng) -> Edges:
        return ()


class Unconnected(Topology):
    """No migration: independent islands."""


class Ring(Topology):
    """i -> i + 1 (mod k)."""

    def edges(self, epoch: int, rng) -> Edges:
        return tuple(sorted({(i, (i + 1) % self.k) for i in range(self.k)})) if self.k > 1 else ()


class Complete(Topology):
    """Every ordered pair of distinct islands."""

    def edges(self, epoch: int, rng) -> Edges:
        return tuple((i, j) for i in range(self.k) for j in range(self.k) if i != j)


class Random(Topology):
    """Drawn anew every epoch: every island sends to one other island, uniformly (one draw per island)."""

    def edges(self, epoch: int, rng) -> Edges:
        k = self.k
        if k < 2:
            return ()
        return tuple(sorted((i, (i + 1 + int(rng.integers(0, k - 1))) % k) for i in range(k)))


@dataclass(frozen=True)
class Explicit(Topology):
    """A fixed collection of (src, dst) pairs, validated (indices in 0..k-1, no self-loops; duplicates collapse)."""

    pairs: Edges = ()

    def __post_init__(self):
        out = set()
        for edge in self.pairs:
            try:
                src, dst = (int(v) for v in edge)
            except (TypeError, ValueError):
                raise InputError(f"a topology edge must be a pair of island indices, got {edge!r}") from None
            if not (0 <= src < self.k and 0 <= dst < self.k):
                raise InputError(f"topology edge {(src, dst)} refers to an island outside 0..{self.k - 1}")
            if src == dst:
                raise InputError(f"topology edge {(src, dst)} is a self-loop")
            out.add((src, dst))
        object.__setattr__(self, "pairs", tuple(sorted(out)))

    def edges(self, epoch: int, rng) -> Edges:
        return self.pairs


# The names a suite or ArchipelagoConfig may give.
TOPOLOGIES = {"ring": Ring, "complete": Complete, "random": Random, "none": Unconnected}


def topology(spec, k: int) -> Topology:
    """The topology on k islands that ``spec`` names: a name of TOPOLOGIES, (src, dst) pairs, or a Topology."""
    if isinstance(spec, Topology):
        if spec.k != k:
            raise InputError(f"the topology is for {spec.k} islands, the archipelago has {k}")
        return spec
    if isinstance(spec, str):
        if spec not in TOPOLOGIES:
            raise InputError(f"unknown topology {spec!r}; choose from: {', '.join(TOPOLOGIES)}, or give (src, dst) edges")
        return TOPOLOGIES[spec](k)
    try:
        pairs = tuple(spec)
    except TypeError:
        raise InputError(f"a topology is a name or a list of (src, dst) edges, got {spec!r}") from None
    return Explicit(k, pairs)


def sources(edges: Edges, k: int) -> list[tuple[int, ...]]:
    """For each destination island, its source islands in ascending order."""
    out: list[list[int]] = [[] for _ in range(k)]
    for src, dst in edges:
        out[dst].append(src)
    return [tuple(sorted(s)) for s in out]
