"""Tetrahedralizations: tets with face and edge incidence, cheap copies, and the certificate.

A :class:`Tetrahedralization` stores its tets as sorted 4-tuples and two
incidence maps with immutable values, so that ``copy()`` is a handful of
shallow C-level container copies:

- ``faces``: face code -> tuple of apexes (the 4th vertex of each tet on it);
- ``links``: edge code -> tuple of link vertices (x with triangle (edge, x) a face).

Internal edges are ``len(links) - #hull edges``; for points in convex position
``tetrahedra == internal_edges + n - 3`` (Euler).  :func:`verify` checks the
complete certificate of DESIGN.md independently of how the tets were built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .predicates import det6_array, orient3d_signs
from .problem import Problem

__all__ = ["Tetrahedralization", "IndexedSet", "verify", "Verdict", "as_tet_array", "edge_count"]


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
        # Flip candidate sets, computed lazily by mintet.flips and kept incrementally.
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

    def verify(self) -> "Verdict":
        return verify(self.problem, self.tet_array())

    def __repr__(self) -> str:
        return f"Tetrahedralization(n={self.n}, tetrahedra={self.tetrahedra}, internal_edges={self.internal_edges})"


@dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`verify`: ``ok`` and, when not ok, the condition that failed."""

    ok: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


def as_tet_array(tets) -> np.ndarray:
    """``tets`` as a (t, 4) int64 array; ValueError (one line) if it is not a list of 4 integers each."""
    try:
        A = np.asarray(tets)
    except ValueError:
        raise ValueError("tets must be a list of 4 indices each (the list is ragged)") from None
    if A.dtype == object:
        raise ValueError("tets must be a list of 4 integer indices each")
    if A.size and not np.issubdtype(A.dtype, np.integer):
        if not np.issubdtype(A.dtype, np.number) or not np.isfinite(A).all() or (A != np.round(A)).any():
            raise ValueError("tet indices must be integers")
    if A.ndim != 2 or A.shape[1] != 4:
        raise ValueError(f"tets must be a list of 4 indices each, got shape {A.shape}")
    return A.astype(np.int64)


_VOLUME_CHUNK = 32768  # tets per exact-volume block: bounds the object arrays' memory


def verify(problem: Problem, tets) -> Verdict:
    """The complete exact certificate that ``tets`` tetrahedralize the hull of ``problem``.

    Every tet is non-degenerate; every face of a tet is either a triangle on one
    hull facet used by exactly one tet (2n - 4 of them) or shared by exactly two
    tets on opposite sides of it; and the exact sum of tet volumes equals the
    exact hull volume.  (The local conditions make the tets cover the hull a
    constant number of times; the volume makes that number one.)
    Vectorised: O(t log t) for t tets.
    """
    # Overflow in the float filters sends signs to exact arithmetic: not worth a warning.
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        return _verify(problem, tets)


def _verify(problem: Problem, tets) -> Verdict:
    n = problem.n
    P = problem.points
    hull = problem.hull
    try:
        # Not np.size(tets): on a ragged list it raises numpy's own message, not as_tet_array's.
        if isinstance(tets, (list, tuple)) and len(tets) == 0:
            return Verdict(False, "no tetrahedra")
        T = as_tet_array(tets)
    except ValueError as exc:
        return Verdict(False, str(exc))
    if T.size == 0:
        return Verdict(False, "no tetrahedra")
    if T.min() < 0 or T.max() >= n:
        return Verdict(False, f"a tet refers to a point index outside 0..{n - 1}")
    T = np.sort(T, axis=1)
    if ((T[:, 1:] - T[:, :-1]) == 0).any():
        i = int(np.flatnonzero(((T[:, 1:] - T[:, :-1]) == 0).any(axis=1))[0])
        return Verdict(False, f"tet {T[i].tolist()} repeats a vertex")
    s = orient3d_signs(P, T)
    if (s == 0).any():
        i = int(np.flatnonzero(s == 0)[0])
        return Verdict(False, f"tet {T[i].tolist()} is degenerate (its four points are coplanar)")
    # The four faces of every tet, with the apex opposite each.
    fidx = np.array([[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]])
    F = T[:, fidx[:, :3]].reshape(-1, 3)
    codes = (F[:, 0] * n + F[:, 1]) * n + F[:, 2]
    order = np.argsort(codes, kind="stable")
    codes_s = codes[order]
    start = np.flatnonzero(np.r_[True, codes_s[1:] != codes_s[:-1]])
    counts = np.diff(np.r_[start, len(codes_s)])
    uniq = codes_s[start]
    if (counts > 2).any():
        f = F[order[start[np.flatnonzero(counts > 2)[0]]]]
        return Verdict(False, f"face {f.tolist()} is shared by more than two tets")
    hull_codes = hull.facet_code_array
    single = uniq[counts == 1]
    at = np.minimum(np.searchsorted(hull_codes, single), max(len(hull_codes) - 1, 0))
    on_hull = hull_codes[at] == single if len(hull_codes) else np.zeros(len(single), dtype=bool)
    if not on_hull.all():
        c = int(single[np.flatnonzero(~on_hull)[0]])
        return Verdict(False, f"face {[c // (n * n), (c // n) % n, c % n]} bounds one tet but is not a hull facet (a gap)")
    if len(single) != 2 * n - 4:
        # A triangulated sphere on the n hull vertices has 2n - 4 triangles.
        return Verdict(False, f"{len(single)} boundary triangles instead of {2 * n - 4}: the hull's facets are not tiled")
    pair = start[counts == 2]
    if len(pair):
        # orient(face, apex) of sorted tet abcd is +s, -s, +s, -s for the faces abc, abd, acd, bcd
        # (abd|c swaps two points, acd|b is a 3-cycle, bcd|a a 4-cycle): exact, no new signs.
        side = (s.astype(np.int8)[:, None] * np.array([1, -1, 1, -1], dtype=np.int8)).reshape(-1)
        i1, i2 = order[pair], order[pair + 1]
        bad = side[i1] == side[i2]
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            return Verdict(False, f"the two tets on face {F[i1[k]].tolist()} lie on the same side of it (they overlap)")
    # Exact integers, elementwise in numpy object arrays (in chunks: Python ints are big);
    # |det| is det times the sign known above.
    vol = 0
    for lo in range(0, len(T), _VOLUME_CHUNK):
        part = det6_array(hull.int_coords, T[lo : lo + _VOLUME_CHUNK])
        vol += int((part * s[lo : lo + _VOLUME_CHUNK].astype(np.int64).astype(object)).sum())
    if vol != hull.volume6:
        return Verdict(False, "the tets' total volume differs from the hull's (exact): they cover it more than once")
    return Verdict(True)


def edge_count(tets) -> int:
    """Number of distinct edges of the tets (rows of 4 distinct point indices), vectorised."""
    T = np.sort(as_tet_array(tets), axis=1)
    if len(T) == 0:
        return 0
    E = T[:, [0, 0, 0, 1, 1, 2]] * (int(T.max()) + 1) + T[:, [1, 2, 3, 2, 3, 3]]
    return len(np.unique(E))
