"""The paper's crossover region by its definition: the overlap-graph component (the tests' oracle).

mintet.reference.crossover.component finds the region by face lookups alone; this is the
definition it is checked against (tests/test_crossover.py and tests/test_crossover_core.py):
put the tets of T1 \\ T2 and T2 \\ T1 in a bipartite graph, joined where their
interiors overlap, and take the component of the seeds.  Two tets on points in
convex general position overlap exactly when they lie on one side of a shared
face, their dihedral wedges around a shared edge overlap, or an edge of one
crosses the interior of a triangle of the other (a (2,3) Radon partition: one
cached predicate, mintet.predicates.SignCache.crosses).  The shortcuts (shared
face, shared edge, bounding boxes, skipped edge-triangle pairs that share a
vertex) only save predicate calls; tests/test_crossover.py checks
``_overlap`` against an exact separating-axis test on every pair of 4-subsets.
Kept out of the package because the tool never runs it (it was the crossover
of round 1, slower than the face closure).
"""

from __future__ import annotations

from collections import deque

from mintet.reference.crossover import RegionTooLarge
from mintet.reference.tetra import Tetrahedralization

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


def overlap_component(T1: Tetrahedralization, T2: Tetrahedralization, seeds: list, limit: int | None = None) -> tuple[set, set]:
    """The overlap-graph component of T1 \\ T2 and T2 \\ T1 containing ``seeds`` (tets of T1 \\ T2).

    The paper's definition, by exact overlap tests; the reference that
    :func:`component` equals in general position.  Raises RegionTooLarge once
    it holds more than ``limit`` tets (None: no limit).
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
