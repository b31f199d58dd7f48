"""The reference tetrahedralization: tets with face and edge incidence and cheap copies.

A :class:`Tetrahedralization` stores its tets as sorted 4-tuples and two
incidence maps with immutable values, so that ``copy()`` is a handful of
shallow C-level container copies:

- ``faces``: face code -> tuple of apexes (the 4th vertex of each tet on it);
- ``links``: edge code -> tuple of link vertices (x with triangle (edge, x) a face).

Internal edges are ``len(links) - #hull edges``; for points in convex position
``tetrahedra == internal_edges + n - 3`` (Euler).  The compiled twin is
``mintet._core.Tetra``; tests compare the two flip by flip.

Example::

    >>> from mintet.problem import prepare
    >>> from mintet.points import sphere
    >>> from mintet.reference.placing import placing_tets
    >>> pr = prepare(sphere(10, 0))
    >>> T = Tetrahedralization(pr, placing_tets(pr, range(10)))
    >>> T.tetrahedra == T.internal_edges + pr.n - 3
    True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .verify import Verdict, verify

if TYPE_CHECKING:
    from ..problem import Problem

__all__ = ["Tetrahedralization", "IndexedSet"]


class IndexedSet:
    """A set of ints with O(1) add, discard and uniform choice by position."""

    __slots__ = ("items", "pos")

    def __init__(self, items=()):
        self.items: list[int] = []
        self.pos: dict[int, int] = {}
        for x in items:
            self.add(x)

    def add(self, x: int) -> None:
        if x not in self.pos:
            self.pos[x] = len(self.items)
            self.items.append(x)

    def discard(self, x: int) -> None:
        i = self.pos.pop(x, None)
        if i is not None:
            last = self.items.pop()
            if i < len(self.items):
                self.items[i] = last
                self.pos[last] = i

    def copy(self) -> "IndexedSet":
        new = IndexedSet.__new__(IndexedSet)
        new.items = self.items.copy()
        new.pos = self.pos.copy()
        return new

    def __len__(self) -> int:
        return len(self.items)

    def __contains__(self, x: int) -> bool:
        return x in self.pos

    def __iter__(self):
        return iter(self.items)


class Tetrahedralization:
    """A set of tetrahedra on the points of one :class:`~mintet.problem.Problem`."""

    __slots__ = ("problem", "tets", "faces", "links", "degree", "c23", "c32", "c22", "c44", "zkey")

    def __init__(self, problem: Problem, tets=()):
        self.problem = problem
        self.tets: set[tuple[int, int, int, int]] = set()
        self.faces: dict[int, tuple[int, ...]] = {}
        self.links: dict[int, tuple[int, ...]] = {}
        self.degree: list[int] = [0] * problem.n
        # XOR of the tets' hashes (tuples of ints hash deterministically): an O(1)
        # fingerprint of the tet set, for counting distinct chromosomes.
        self.zkey = 0
        # Flip candidate sets, computed lazily by mintet.reference.flips and kept incrementally.
        self.c23: IndexedSet | None = None
        self.c32: IndexedSet | None = None
        self.c22: IndexedSet | None = None  # degenerate problems only
        self.c44: IndexedSet | None = None
        for t in tets:
            self.add_tet(tuple(sorted(int(v) for v in t)))

    # -- counts ---------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.problem.n

    @property
    def tetrahedra(self) -> int:
        return len(self.tets)

    @property
    def internal_edges(self) -> int:
        return len(self.links) - self.problem.hull_edges

    def edges(self) -> list[tuple[int, int]]:
        n = self.problem.n
        return sorted(divmod(e, n) for e in self.links)

    def internal_edge_list(self) -> list[tuple[int, int]]:
        n = self.problem.n
        hull = self.problem.hull.edge_codes
        return sorted(divmod(e, n) for e in self.links if e not in hull)

    def tet_array(self) -> np.ndarray:
        """The tets as a sorted (t, 4) int64 array (canonical order)."""
        if not self.tets:
            return np.zeros((0, 4), dtype=np.int64)
        return np.array(sorted(self.tets), dtype=np.int64)

    def key(self) -> frozenset:
        """Hashable identity of the tet set (for counting distinct chromosomes)."""
        return frozenset(self.tets)

    # -- updates --------------------------------------------------------------
    def copy(self) -> "Tetrahedralization":
        new = Tetrahedralization.__new__(Tetrahedralization)
        new.problem = self.problem
        new.tets = self.tets.copy()
        new.faces = self.faces.copy()
        new.links = self.links.copy()
        new.degree = self.degree.copy()
        new.c23 = None if self.c23 is None else self.c23.copy()
        new.c32 = None if self.c32 is None else self.c32.copy()
        new.c22 = None if self.c22 is None else self.c22.copy()
        new.c44 = None if self.c44 is None else self.c44.copy()
        new.zkey = self.zkey
        return new

    def add_tet(self, t: tuple[int, int, int, int]) -> None:
        """Add a sorted tet; incidence is updated, candidate sets are not (see flips)."""
        a, b, c, d = t
        n = self.problem.n
        self.tets.add(t)
        self.zkey ^= hash(t)
        faces = self.faces
        for (x, y, z), apex in (((a, b, c), d), ((a, b, d), c), ((a, c, d), b), ((b, c, d), a)):
            fc = (x * n + y) * n + z
            old = faces.get(fc)
            if old is None:
                faces[fc] = (apex,)
                self._link_add(x, y, z)
            else:
                faces[fc] = old + (apex,)

    def remove_tet(self, t: tuple[int, int, int, int]) -> None:
        """Remove a sorted tet that is present."""
        a, b, c, d = t
        n = self.problem.n
        self.tets.remove(t)
        self.zkey ^= hash(t)
        faces = self.faces
        for (x, y, z), apex in (((a, b, c), d), ((a, b, d), c), ((a, c, d), b), ((b, c, d), a)):
            fc = (x * n + y) * n + z
            old = faces[fc]
            if len(old) == 1:
                del faces[fc]
                self._link_remove(x, y, z)
            elif len(old) == 2:
                faces[fc] = (old[1],) if old[0] == apex else (old[0],)
            else:  # transiently three apexes while a flip adds before it removes
                faces[fc] = tuple(v for v in old if v != apex)

    def _link_add(self, x: int, y: int, z: int) -> None:
        n = self.problem.n
        links = self.links
        for e, v in ((x * n + y, z), (x * n + z, y), (y * n + z, x)):
            old = links.get(e)
            if old is None:
                links[e] = (v,)
                u, w = divmod(e, n)
                self.degree[u] += 1
                self.degree[w] += 1
            else:
                links[e] = old + (v,)

    def _link_remove(self, x: int, y: int, z: int) -> None:
        n = self.problem.n
        links = self.links
        for e, v in ((x * n + y, z), (x * n + z, y), (y * n + z, x)):
            old = links[e]
            if len(old) == 1:
                del links[e]
                u, w = divmod(e, n)
                self.degree[u] -= 1
                self.degree[w] -= 1
            else:
                lst = list(old)
                lst.remove(v)
                links[e] = tuple(lst)

    def verify(self) -> Verdict:
        return verify(self.problem, self.tet_array())

    def __repr__(self) -> str:
        return f"Tetrahedralization(n={self.n}, tetrahedra={self.tetrahedra}, internal_edges={self.internal_edges})"
