"""Migration topologies: who sends migrants to whom, as directed (src, dst) edges.

An edge list is normalised to a sorted tuple of distinct pairs, so that the
delivery order (destinations in island order, each receiving its sources in
island order) is a function of the topology alone.
"""

from __future__ import annotations

from mintet.errors import InputError

__all__ = ["TOPOLOGIES", "Edges", "topology_edges", "random_edges", "sources"]

TOPOLOGIES = ("ring", "complete", "random", "none")

Edges = tuple[tuple[int, int], ...]


def topology_edges(topology: str | tuple | list, k: int) -> Edges:
    """The directed edges of ``topology`` on k islands, sorted.

    "ring": i -> i+1 (mod k); "complete": every ordered pair; "none": no edges;
    "random": drawn anew every epoch (:func:`random_edges`; here, for
    validation, the complete graph it draws from); or an explicit collection
    of (src, dst) pairs, validated (indices in 0..k-1, no self-loops;
    duplicates collapse).
    """
    if isinstance(topology, str):
        if topology == "random":
            topology = "complete"
        if topology == "ring":
            pairs = {(i, (i + 1) % k) for i in range(k)} if k > 1 else set()
        elif topology == "complete":
            pairs = {(i, j) for i in range(k) for j in range(k) if i != j}
        elif topology == "none":
            pairs = set()
        else:
            raise InputError(f"unknown topology {topology!r}; choose from: {', '.join(TOPOLOGIES)}, or give (src, dst) edges")
        return tuple(sorted(pairs))
    pairs = set()
    for edge in topology:
        try:
            src, dst = (int(v) for v in edge)
        except (TypeError, ValueError):
            raise InputError(f"a topology edge must be a pair of island indices, got {edge!r}") from None
        if not (0 <= src < k and 0 <= dst < k):
            raise InputError(f"topology edge {(src, dst)} refers to an island outside 0..{k - 1}")
        if src == dst:
            raise InputError(f"topology edge {(src, dst)} is a self-loop")
        pairs.add((src, dst))
    return tuple(sorted(pairs))


def sources(edges: Edges, k: int) -> list[tuple[int, ...]]:
    """For each destination island, its source islands in ascending order."""
    out: list[list[int]] = [[] for _ in range(k)]
    for src, dst in edges:
        out[dst].append(src)
    return [tuple(sorted(s)) for s in out]


def random_edges(rng, k: int) -> Edges:
    """One epoch of the random topology: every island sends to one other island, uniformly."""
    if k < 2:
        return ()
    return tuple(sorted((i, (i + 1 + int(rng.integers(0, k - 1))) % k) for i in range(k)))
