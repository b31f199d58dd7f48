"""The reference crossover: swapping a common sub-boundary region (the paper's SUB), found exactly.

Put the tets of T1 \\ T2 and T2 \\ T1 in a bipartite graph, joined where their
interiors overlap.  A connected component covers the same region in both
parents with the same boundary, so swapping it yields two valid children.
The region used is the one containing the tets of T1 around a random
internal edge of T1 that T2 lacks: the paper's region, computed exactly.

:func:`component` finds it without geometry: the smallest pair of regions
with one oriented boundary, by face lookups (three forced moves, see its
docstring).  That is the overlap component in general position, and on
degenerate input -- where a region's boundary may be triangulated
differently in the two parents -- it still gives valid children or none.

``overlap_component`` in tests/overlap_oracle.py is the paper's definition,
kept with the tests as the reference that :func:`component` is checked against:
two tets on points in convex general position overlap exactly when an edge of
one crosses the interior of a triangle of the other (a (2,3) Radon partition),
one cached predicate, :meth:`mintet.predicates.SignCache.crosses`.  The face
closure gives the same children with far fewer tests.

The compiled ``mintet._core.crossover`` draws the same number in the same way
(a uniform index into the sorted candidate edges): with a ``mintet._core.Rng``
in the same state, :func:`crossover` gives the same children.

Example::

    >>> import numpy as np
    >>> from mintet.problem import prepare
    >>> from mintet.points import sphere
    >>> from mintet.reference.placing import placing_tets, pulling_tets
    >>> from mintet.rngs import Stream
    >>> pr = prepare(sphere(12, 0))
    >>> A = Tetrahedralization(pr, placing_tets(pr, range(12)))
    >>> B = Tetrahedralization(pr, pulling_tets(pr))
    >>> x = crossover(A, B, Stream(np.random.default_rng(0)))
    >>> bool(x.child1.verify()) and bool(x.child2.verify())
    True
"""

from __future__ import annotations

import weakref
from collections import deque
from dataclasses import dataclass
from itertools import combinations

from .flips import refresh_tets
from .tetra import Tetrahedralization

__all__ = ["component", "crossover", "Crossed", "RegionTooLarge", "REGION_LIMIT"]


class RegionTooLarge(Exception):
    """The region grew past the size limit of a crossover."""


def component(T1: Tetrahedralization, T2: Tetrahedralization, seeds: list, limit: int | None = None) -> tuple[set, set]:
    """The smallest regions C1 of T1 \\ T2 and C2 of T2 \\ T1, C1 holding ``seeds``, with one oriented boundary.

    Found by face lookups alone, from three forced moves.  For a tet s of one
    side and a face f of it: (a) the other parent's tet on s's side of f
    overlaps s, so it joins the other side; (b) if the other parent has no
    tet there and f is interior, f cannot be on the common boundary, so s's
    own neighbour across f joins s's side; (c) if f lies on a polygonal hull
    facet that the other parent triangulates without f, the other parent's
    tets on the facet triangles overlapping f join the other side.  At the
    fixed point every interior boundary face of C1 is one of C2 with the same
    side and vice versa, and on every facet C1 and C2 cover the same area, so
    swapping C1 and C2 gives valid children on any input.  In general
    position this is the overlap-graph component (the crossover tests check it against
    ``overlap_component`` of tests/overlap_oracle.py).  Raises RegionTooLarge
    once it holds more than ``limit`` tets (None: no limit).
    """
    n = T1.problem.n
    orient = T1.problem.signs.orient
    faces = (T1.faces, T2.faces)
    C: tuple[set, set] = (set(), set())
    queue: deque = deque()
    for s in sorted(seeds):
        if s not in C[0]:
            C[0].add(s)
            queue.append((0, s))
    while queue:
        side, s = queue.popleft()
        own, other = faces[side], faces[1 - side]
        a, b, c, d = s
        for x, y, z, apex in ((a, b, c, d), (a, b, d, c), (a, c, d, b), (b, c, d, a)):
            fc = (x * n + y) * n + z
            ap = other.get(fc)
            if ap is not None:
                if len(ap) == 1:
                    w = ap[0]  # a boundary face there: its tet is inside, on s's side
                else:
                    sg = orient(x, y, z, apex)
                    w = ap[0] if orient(x, y, z, ap[0]) == sg else ap[1]
                into = 1 - side
            else:
                mine = own[fc]
                if len(mine) == 1:  # (c): a facet triangle the other parent does not use
                    for t in _facet_overlaps(T1.problem, fc, other):
                        if t not in C[1 - side]:
                            C[1 - side].add(t)
                            queue.append((1 - side, t))
                    continue
                w = mine[0] if mine[1] == apex else mine[1]
                into = side
            t = _with_apex(x, y, z, w)
            if t not in C[into]:
                C[into].add(t)
                queue.append((into, t))
        if limit is not None and len(C[0]) + len(C[1]) > limit:
            raise RegionTooLarge
    return C


_FACETS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _facet_triangles(problem) -> dict:
    """Triangle code -> (corner positions, the polygon's triangle codes with theirs), for polygonal facets."""
    out = _FACETS.get(problem)
    if out is None:
        n = problem.n
        out = {}
        for poly in problem.hull.polygons:
            if len(poly) < 4:
                continue
            pos = {v: i for i, v in enumerate(poly)}
            tris = []
            for a, b, c in combinations(sorted(int(v) for v in poly), 3):
                tris.append(((a * n + b) * n + c, tuple(sorted((pos[a], pos[b], pos[c])))))
            for code, p in tris:
                out[code] = (p, tris)
        _FACETS[problem] = out
    return out


def _facet_overlaps(problem, fc: int, other: dict) -> list:
    """The tets of ``other`` (a faces dict) on triangles of fc's polygonal facet overlapping fc.

    Corners of a convex polygon: two corner triangles have disjoint interiors
    iff one's corners lie on a single closed arc between two corners of the other.
    """
    n = problem.n
    (i, j, k), tris = _facet_triangles(problem)[fc]
    out = []
    for code, q in tris:
        ap = other.get(code)
        if ap is None:
            continue
        if all(i <= v <= j for v in q) or all(j <= v <= k for v in q) or all(v >= k or v <= i for v in q):
            continue
        a, r = divmod(code, n * n)
        b, c = divmod(r, n)
        out.append(_with_apex(a, b, c, ap[0]))
    return out


def _with_apex(x: int, y: int, z: int, w: int) -> tuple:
    """The sorted tet of the sorted triangle (x, y, z) and the apex w."""
    if w < y:
        return (w, x, y, z) if w < x else (x, w, y, z)
    return (x, y, w, z) if w < z else (x, y, z, w)


@dataclass
class Crossed:
    """Two children and whether they differ from both parents."""

    child1: Tetrahedralization
    child2: Tetrahedralization
    effective: bool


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
# The compiled core's value is mintet._core.REGION_LIMIT (a test checks that they are equal).
REGION_LIMIT = 400


def crossover(T1: Tetrahedralization, T2: Tetrahedralization, stream, limit: int | None = REGION_LIMIT) -> Crossed:
    """SUB crossover of two tetrahedralizations of the same points.

    Picks a random internal edge of T1 absent from T2 (or of T2 absent from T1
    when T1 has none; one ``stream.random()`` draw), grows its component and
    swaps it.  Parents are unchanged.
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
    # Valid by construction on any input (component's docstring): no verify needed.
    a = _swap(first, C1, C2)
    b = _swap(second, C2, C1)
    if first is T2:
        a, b = b, a
    return Crossed(a, b, True)
