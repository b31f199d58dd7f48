"""Crossover by swapping a common sub-boundary region (the paper's SUB), found exactly.

Put the tets of T1 \\ T2 and T2 \\ T1 in a bipartite graph, joined where their
interiors overlap.  A connected component covers the same region in both
parents with the same boundary, so swapping it yields two valid children.
The component grown here is the one containing the tets of T1 around a random
internal edge of T1 that T2 lacks: the paper's region, computed exactly.

Two tets on points in convex general position overlap exactly when an edge of
one crosses the interior of a triangle of the other (a (2,3) Radon partition):
one cached predicate, :meth:`mintet.predicates.SignCache.crosses`.  The
tets of T2 overlapping a tet s of T1 tile s, so they are face-connected in T2
and one of them has a vertex of s: the search walks T2's faces from there.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from .flips import refresh_tets
from .predicates import det6_exact
from .rngs import Stream
from .tetra import Tetrahedralization

__all__ = ["overlap", "component", "crossover", "swap_is_valid", "Crossed"]

_EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
_TRIS = ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))


def overlap(signs, s: tuple, t: tuple) -> bool:
    """Do the interiors of sorted tets s and t overlap?  (Exact; general position; memoised.)"""
    n = signs.n
    ks = ((s[0] * n + s[1]) * n + s[2]) * n + s[3]
    kt = ((t[0] * n + t[1]) * n + t[2]) * n + t[3]
    key = ks * n**4 + kt if ks < kt else kt * n**4 + ks
    memo = signs.overlap_memo
    r = memo.get(key)
    if r is None:
        r = memo[key] = _overlap(signs, s, t)
    return r


def _overlap(signs, s: tuple, t: tuple) -> bool:
    X = signs._xyz
    common = set(s) & set(t)
    if len(common) == 3:
        # Across a shared face: overlap iff both apexes are on the same side of it.
        a, b, c = sorted(common)
        (p,) = set(s) - common
        (q,) = set(t) - common
        o = signs.orient
        return o(a, b, c, p) == o(a, b, c, q)
    if len(common) == 2:
        # Around a shared edge ab: the tets overlap iff their dihedral wedges do; two
        # wedges (< pi) around one axis are disjoint iff a boundary plane of one has
        # the other wedge weakly on its far side.
        a, b = sorted(common)
        c, d = sorted(set(s) - common)
        x, y = sorted(set(t) - common)
        o = signs.orient
        for (u, side), (p, q) in (((c, d), (x, y)), ((d, c), (x, y)), ((x, y), (c, d)), ((y, x), (c, d))):
            sg = o(a, b, u, side)
            if o(a, b, u, p) != sg and o(a, b, u, q) != sg:
                return False
        return True
    if not common:
        # Disjoint bounding boxes (compared exactly: no arithmetic) cannot overlap.
        for k in range(3):
            lo_s = min(X[v][k] for v in s)
            hi_s = max(X[v][k] for v in s)
            lo_t = min(X[v][k] for v in t)
            hi_t = max(X[v][k] for v in t)
            if hi_s <= lo_t or hi_t <= lo_s:
                return False
    cross = signs.crosses
    memo = signs.cross_memo
    n = signs.n
    for u, v in ((s, t), (t, s)):
        for i, j in _EDGES:
            d, e = u[i], u[j]  # d < e: tets are sorted
            shared = d in v or e in v
            for a, b, c in _TRIS:
                A, B, C = v[a], v[b], v[c]
                # An edge sharing a vertex with a triangle cannot cross it properly.
                if shared and (d == A or d == B or d == C or e == A or e == B or e == C):
                    continue
                r = memo.get((((A * n + B) * n + C) * n + d) * n + e)
                if r is None:
                    r = cross(A, B, C, d, e)
                if r:
                    return True
    return False


def _neighbours(T: Tetrahedralization, t: tuple):
    """The tets of T sharing a face with tet t (t in T)."""
    n = T.problem.n
    faces = T.faces
    a, b, c, d = t
    for (x, y, z), apex in (((a, b, c), d), ((a, b, d), c), ((a, c, d), b), ((b, c, d), a)):
        for w in faces[(x * n + y) * n + z]:
            if w != apex:
                yield tuple(sorted((x, y, z, w)))


def _by_vertex(tets) -> dict[int, list]:
    out: dict[int, list] = {}
    for t in sorted(tets):
        for v in t:
            out.setdefault(v, []).append(t)
    return out


def _overlapping(signs, s: tuple, other: Tetrahedralization, diff: set, by_vertex: dict) -> list:
    """The tets of ``diff`` (a part of ``other``) whose interiors overlap tet s."""
    start = None
    # The vertex with the fewest candidate tets first: high-degree hubs cost most.
    for v in sorted(s, key=lambda v: len(by_vertex.get(v, ()))):
        for t in by_vertex.get(v, ()):
            if overlap(signs, s, t):
                start = t
                break
        if start is not None:
            break
    if start is None:
        return []
    found = [start]
    seen = {start}
    queue = deque([start])
    while queue:
        t = queue.popleft()
        for u in _neighbours(other, t):
            if u not in seen and u in diff:
                seen.add(u)
                if overlap(signs, s, u):
                    found.append(u)
                    queue.append(u)
    return found


class RegionTooLarge(Exception):
    """The region grew past the size limit of a crossover."""


def component(T1: Tetrahedralization, T2: Tetrahedralization, seeds: list, limit: int | None = None) -> tuple[set, set]:
    """The overlap-graph component of T1 \\ T2 and T2 \\ T1 containing ``seeds`` (tets of T1 \\ T2).

    Raises RegionTooLarge once it holds more than ``limit`` tets (None: no limit).
    """
    signs = T1.problem.signs
    D1 = T1.tets - T2.tets
    D2 = T2.tets - T1.tets
    V1, V2 = _by_vertex(D1), _by_vertex(D2)
    C1, C2 = set(seeds), set()
    queue = deque((1, s) for s in sorted(seeds))
    while queue:
        side, s = queue.popleft()
        if side == 1:
            hits, mine, other_side = _overlapping(signs, s, T2, D2, V2), C2, 2
        else:
            hits, mine, other_side = _overlapping(signs, s, T1, D1, V1), C1, 1
        for t in hits:
            if t not in mine:
                mine.add(t)
                queue.append((other_side, t))
        if limit is not None and len(C1) + len(C2) > limit:
            raise RegionTooLarge
    return C1, C2


@dataclass
class Crossed:
    """Two children and whether they differ from both parents."""

    child1: Tetrahedralization
    child2: Tetrahedralization
    effective: bool


def swap_is_valid(parent: Tetrahedralization, child: Tetrahedralization, out: set, into: set) -> bool:
    """Is ``child`` = ``parent`` - ``out`` + ``into`` a tetrahedralization?  (parent valid; exact; O(|out| + |into|).)

    The certificate of :func:`~mintet.tetra.verify`, checked only where it can
    have changed: every face of a removed or added tet bounds one tet and lies
    on a hull facet, or two tets on opposite sides; the number of boundary
    triangles stays 2n - 4; and ``out`` and ``into`` have the same exact volume.
    Faces elsewhere are the parent's, which satisfied it already.
    """
    problem = parent.problem
    n = problem.n
    hull = problem.hull.facet_codes
    orient = problem.signs.orient
    touched = set()
    for a, b, c, d in (*out, *into):
        touched.update(((a * n + b) * n + c, (a * n + b) * n + d, (a * n + c) * n + d, (b * n + c) * n + d))
    boundary = 0
    for fc in touched:
        before = parent.faces.get(fc)
        if before is not None and len(before) == 1:
            boundary -= 1
        after = child.faces.get(fc)
        if after is None:
            continue
        if len(after) == 1:
            if fc not in hull:
                return False
            boundary += 1
        elif len(after) == 2:
            a, r = divmod(fc, n * n)
            b, c = divmod(r, n)
            if orient(a, b, c, after[0]) == orient(a, b, c, after[1]):
                return False
        else:
            return False
    if boundary:
        return False
    ints = problem.hull.exact_ints
    return sum(abs(v) for v in det6_exact(ints, sorted(out))) == sum(abs(v) for v in det6_exact(ints, sorted(into)))


def _swap(T: Tetrahedralization, out: set, into: set) -> Tetrahedralization:
    C = T.copy()
    for t in sorted(into):
        C.add_tet(t)
    for t in sorted(out):
        C.remove_tet(t)
    refresh_tets(C, sorted(out | into))
    return C


# A region of more tets than this is not swapped.  Growing a region costs about
# its size times the local degree in overlap tests; at n ~ 1000 whole-difference
# regions of thousands of tets made crossover 80% of a run (profiled), and such
# a swap exchanges most of the two parents anyway (the paper's "no SUB" case).
REGION_LIMIT = 400


def crossover(T1: Tetrahedralization, T2: Tetrahedralization, stream: Stream, limit: int | None = REGION_LIMIT) -> Crossed:
    """SUB crossover of two tetrahedralizations of the same points.

    Picks a random internal edge of T1 absent from T2 (or of T2 absent from T1
    when T1 has none), grows its component and swaps it.  Parents are unchanged.
    A component that is the whole difference, or larger than ``limit`` tets,
    gives copies of the parents (no swap).
    """
    n = T1.problem.n
    hull = T1.problem.hull.edge_codes
    first, second = T1, T2
    edges = sorted(e for e in T1.links if e not in T2.links and e not in hull)
    if not edges:
        first, second = T2, T1
        edges = sorted(e for e in T2.links if e not in T1.links and e not in hull)
    if not edges:
        return Crossed(T1.copy(), T2.copy(), False)
    d, e = divmod(edges[int(stream.random() * len(edges))], n)
    seeds = [t for t in first.tets - second.tets if d in t and e in t]
    try:
        C1, C2 = component(first, second, seeds, limit)
    except RegionTooLarge:
        return Crossed(T1.copy(), T2.copy(), False)
    if len(C1) == len(first.tets - second.tets):
        # The component is the whole difference: the swap would just exchange the parents.
        return Crossed(T1.copy(), T2.copy(), False)
    a = _swap(first, C1, C2)
    b = _swap(second, C2, C1)
    if not T1.problem.general_position and not (swap_is_valid(first, a, C1, C2) and swap_is_valid(second, b, C2, C1)):
        # With coplanar points a region's boundary may be triangulated differently in
        # the two parents (and (2,2) overlaps escape the (2,3) test): reject the swap.
        # Only a proven general position (Problem.general_position) skips the check.
        return Crossed(T1.copy(), T2.copy(), False)
    if first is T2:
        a, b = b, a
    return Crossed(a, b, True)
