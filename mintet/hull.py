"""Convex hulls, decided exactly: Qhull proposes, exact local checks dispose.

A hull is a list of outward-oriented facets: convex polygons (triangles in
general position) whose every other point p has ``orient(a, b, c, p) < 0`` for
three consecutive corners a, b, c.  ``facets`` is a fan triangulation of them,
:meth:`Hull.on_facet` says which triangles lie on one facet's corners (the
possible boundary faces of a tetrahedralization; they are never listed, since a
facet with k corners has C(k, 3) of them), ``edge_codes`` holds every segment
between corners of one facet (the possible boundary edges).  Every point must be a corner of
the polyhedron: a point inside it, inside a facet or in the middle of a hull
edge is rejected by name.

How a proposal is accepted (:func:`_certify`: sorts and linear passes, O(n log n))
--------------------------------------------------------------------------------
Qhull proposes triangles T on the points P.  Let o be a point strictly inside
a tetrahedron of four points of P (a float point checked exactly, or the exact
rational centroid when no float point is strictly inside, see :class:`_Centre`).
Every sign below is exact (Shewchuk's filter, exact fallback: :class:`_Planes`,
:func:`mintet.predicates.orient3d_signs`):

1. *o strictly inside every triangle*: orient(t, o) != 0; each triangle is
   oriented so that orient(a, b, c, o) < 0 (outward).
2. *Closed and consistently oriented*: every directed edge (u, v) occurs in
   exactly one triangle and (v, u) in exactly one.
3. *Convex at every edge*: for triangles (u, v, w) and (v, u, x),
   orient(u, v, w, x) <= 0 (0: coplanar neighbours, merged into one polygonal facet).
4. *Winding once at every vertex*: around the line through v and o the link of
   v (the triangles (v, a, b) at v) winds exactly once.  By 1 every step a -> b
   turns the same way by less than a half turn, so the winding number is the
   number of steps that cross one fixed half-plane bounded by the line: with
   s(x) = orient(v, r, x, o) for a fixed neighbour r, the steps with
   s(a) > 0 >= s(b).  Summed over all triangles at v, so several link cycles
   (a pinched vertex) count at least once each.
5. *One piece*: |T| = 2V - 4 for the V points used.
6. *Strict corners*: at least three edges at every vertex are strictly convex
   (sign < 0 in 3).  A vertex with fewer lies inside a facet or on an edge.
7. *Every point used*: a point of P that is no vertex of T is located against
   all triangles; inside or on the surface it is reported, outside means Qhull
   missed a vertex.

What is proven: if 1-7 hold, P is in convex position, the triangles tile the
boundary of conv(P) exactly once, and the classes of coplanar neighbouring
triangles are exactly the facets of conv(P), convex polygons whose vertices
are all corners.  Nothing is assumed about Qhull.  Conversely every correct
triangulation of the hull's boundary passes (o is interior, so 1; every
vertex of a polytope is a pointed cone with at least three facets, so 4 and 6).

Why.  2 and 4 make T a closed oriented surface M (each vertex has one link
cycle).  Project M radially from o onto the unit sphere: by 1 each triangle
maps to a non-degenerate spherical triangle, all with the same orientation; by
2 the two triangles on an edge map to opposite sides of it; by 4 the
triangles at a vertex cover a neighbourhood of its image exactly once.  So
the projection is a local homeomorphism of the compact surface onto the
sphere, hence a covering, hence a homeomorphism on each component (the sphere
is simply connected); each component is then a sphere (Euler characteristic
2, with 3|T|/2 edges by 2), and 5 (V - 3|T|/2 + |T| = 2) leaves one
component.  So T is an embedded sphere S, met exactly once by every ray from
o; it bounds a compact region R, star-shaped from o.

R is locally convex: inside facets trivially, at edges by 3, and at a vertex v
as follows.  Let d point from v to o, and describe the link of v on the unit
sphere around v by the angle psi around d and u = tan(latitude) towards d.
Great circles missing +-d are the graphs u = a cos psi + b sin psi, solutions of
u'' + u = 0, and the closed inner half-space of triangle t_i at v (which
contains d strictly, by 1) is u >= s_i(psi).  By 4 the link is the graph of a
2 pi-periodic function g made of arcs of such s_i, and by 3 each corner bends
towards d, i.e. g'' + g is a non-negative measure mu.  For h = g - s_i, zero
on the arc of t_i, the variation-of-constants formula h(psi) = integral of
sin(psi - tau) dmu(tau) shows h >= 0 for half a turn after the arc, and
symmetrically half a turn before it: together the whole circle.  So every
neighbour of v lies in the closed inner half-space of every triangle at v
(the vertex condition), the link is the boundary of the convex cone K_v
they bound, and near v R equals K_v.  A closed connected locally convex set is
convex (Tietze 1928, Nakajima 1928; for surfaces, Hadamard and van Heijenoort
1952), so R is a convex polytope with boundary S whose facets are the
components of coplanar triangles.  By 6, K_v has at least three facets (one
per maximal run of coplanar triangles at v; distinct runs lie on distinct
facets because the link winds once), so K_v contains no line and v is an
extreme point of R.  So R = conv(vertices), every vertex is a corner, and
with 7 every point of P is a vertex.

Why the vertex condition excludes a star winding twice: the directions of v's
neighbours lie on the boundary of L = K_v cut with the unit sphere, and each
maximal run of coplanar triangles at v sweeps one whole edge of L from corner
to corner; a star winding m times sweeps every edge of L m times, so for
m >= 2 a neighbour from one run lies in the plane of another run's facet
without being its corner (in the example below, strictly outside it).  The
check tests the winding number itself, in O(deg v) signs per vertex: the
vertex condition pair by pair would cost the sum of deg(v)**2, quadratic for a
vertex of degree ~n such as a bi-umbrella apex or the fan centre of a large
polygon; the lemma above shows that winding once and convex edges give it.

Condition 4 is where a purely edge-local check fails.  The "doubly wound
bipyramid" -- apexes N, S and a rim visiting the five corners of a pentagon in
the order of a pentagram -- passes 1, 2, 3, 5, 6 (every edge strictly convex,
o = centre inside every plane), yet its triangles cover the sphere twice; at N
the link winds twice around the axis, and the vertex condition fails (a rim
point lies outside the plane of N and a pentagram edge).  With one rim point
of a heptagram moved inside, the same surface lies on a set that is not in
convex position, and still only condition 4 (or an all-pairs check) rejects
it.  Both are tested in tests/test_hull.py.

A rejected proposal means Qhull erred (then an exact beneath-beyond
construction is certified instead) or the input is not in convex position
(one error line naming the points).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property
from itertools import combinations

import numpy as np

from .errors import NotConvexError
from .predicates import _O3D_ERRBOUND_A, _TINY, exact_coordinates, int_array, orient3d, orient3d_signs
from .reference.placing import beneath_beyond

__all__ = ["Hull", "convex_hull", "face_code", "edge_code"]


def face_code(n: int, a: int, b: int, c: int) -> int:
    """Integer key of the unordered triangle {a, b, c} among n points."""
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
        if a > b:
            a, b = b, a
    return (a * n + b) * n + c


def edge_code(n: int, a: int, b: int) -> int:
    """Integer key of the unordered edge {a, b} among n points."""
    return a * n + b if a < b else b * n + a


@dataclass(frozen=True, eq=False)
class Hull:
    """The exact convex hull of points in convex position (triangular facets)."""

    points: np.ndarray
    facets: np.ndarray  # (F, 3) int64, outward oriented
    edge_codes: frozenset[int]
    degree: np.ndarray  # hull (surface graph) degree of each vertex
    exact_ints: list  # points as exact integer triples, = ints / 2**shift
    shift: int
    volume6: int  # 6 * volume * 2**(3*shift), exact
    polygons: tuple = ()  # facets as outward cyclic vertex tuples (triangles when simplicial)
    diagonals: frozenset = frozenset()  # segments across a polygonal facet (not its edges)

    @property
    def degenerate(self) -> bool:
        """Does some facet have four or more corners?"""
        return len(self.polygons) != len(self.facets)

    @property
    def n(self) -> int:
        return len(self.points)

    def on_facet(self, codes) -> np.ndarray:
        """Which triangle codes ``(a * n + b) * n + c`` (a < b < c) have their three corners on one facet.

        Linear in the codes and in the facets' sizes.  Example: on the cube, a
        square's half is on a facet, a diagonal section is not::

            >>> from mintet.solids import cube
            >>> h = convex_hull(cube())
            >>> h.on_facet([face_code(8, 0, 1, 2), face_code(8, 0, 3, 5)]).tolist()
            [True, False]
        """
        codes = np.asarray(codes, dtype=np.int64).reshape(-1)
        if not self.degenerate:  # a hull has four facets or more: keys is never empty
            keys = self._facet_keys
            return keys[np.minimum(np.searchsorted(keys, codes), len(keys) - 1)] == codes
        n = self.n
        abc = np.stack([codes // (n * n), (codes // n) % n, codes % n], axis=1)
        start, polygon, keys = self._corner_index
        deg = np.diff(start)
        # Try the facets of the corner on fewest of them; the other two must be on one of those.
        pick = np.argmin(deg[abc], axis=1)
        v = abc[np.arange(len(abc)), pick]
        rows = np.repeat(np.arange(len(abc)), deg[v])
        offs = np.arange(len(rows)) - np.repeat(np.cumsum(deg[v]) - deg[v], deg[v])
        pid = polygon[start[v][rows] + offs]
        hit = np.ones(len(rows), dtype=bool)
        for col in range(3):
            key = abc[rows, col] * len(self.polygons) + pid
            at = np.minimum(np.searchsorted(keys, key), len(keys) - 1)
            hit &= keys[at] == key
        return np.bincount(rows[hit], minlength=len(abc)) > 0

    @cached_property
    def _facet_keys(self) -> np.ndarray:
        """The facets' triangle codes, sorted (a simplicial hull's boundary faces)."""
        S = np.sort(np.asarray(self.facets, dtype=np.int64).reshape(-1, 3), axis=1)
        return np.sort((S[:, 0] * self.n + S[:, 1]) * self.n + S[:, 2])

    @cached_property
    def _corner_index(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each vertex's facets (CSR: start, facet ids) and the sorted keys vertex * F + facet."""
        F = len(self.polygons)
        vert = np.concatenate([np.asarray(p, dtype=np.int64) for p in self.polygons])
        pid = np.repeat(np.arange(F, dtype=np.int64), [len(p) for p in self.polygons])
        keys = vert * F + pid
        order = np.argsort(keys, kind="stable")
        start = np.r_[0, np.cumsum(np.bincount(vert, minlength=self.n))]
        return start, pid[order], keys[order]

    @cached_property
    def int_coords(self) -> np.ndarray:
        """``exact_ints`` as an (n, 3) object array of Python ints (for det6_array)."""
        return int_array(self.exact_ints)


def _qhull_facets(P: np.ndarray) -> np.ndarray | None:
    """Qhull's triangles (a proposal, certified exactly later), or None if Qhull fails."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return np.asarray(ConvexHull(P).simplices, dtype=np.int64)
    except (QhullError, ValueError):
        pass
    # Qhull's tolerances want moderate coordinates (it fails near 1e200); a proposal's
    # combinatorics do not depend on the scale.  Only on failure: the facet order
    # Qhull returns, which the hull keeps, depends on the coordinates.
    centre = (P.max(axis=0) + P.min(axis=0)) / 2
    size = float(np.max(P.max(axis=0) - P.min(axis=0)))
    if not (np.isfinite(size) and size > 0 and np.isfinite(centre).all()):
        return None
    try:
        return np.asarray(ConvexHull((P - centre) / size).simplices, dtype=np.int64)
    except (QhullError, ValueError):
        return None


def _fmt(idx, limit: int = 10) -> str:
    idx = sorted(int(i) for i in idx)
    s = ", ".join(map(str, idx[:limit]))
    return s + (", ..." if len(idx) > limit else "")


def _orient2d(p, q, r) -> int:
    """Exact sign of the 2D orientation of three points (rational arithmetic)."""
    px, py = Fraction(p[0]), Fraction(p[1])
    det = (Fraction(q[0]) - px) * (Fraction(r[1]) - py) - (Fraction(q[1]) - py) * (Fraction(r[0]) - px)
    return (det > 0) - (det < 0)


class _Planes:
    """Exact orient(a, b, c, x) for fixed planes (a, b, c) and many points x.

    det[b - a, c - a, x - a] evaluated as N . (x - a) with N = (b - a) x (c - a)
    is Shewchuk's orient3d expression with a as the common vertex, so his
    stage-A bound (7 + 56 eps) eps * (|x - a| . absn) applies; N and absn are
    computed once per plane.  Uncertain rows (and every row that might have
    underflowed or overflowed) go to :func:`orient3d_signs`.
    """

    def __init__(self, P: np.ndarray, tri: np.ndarray):
        self.P = P
        self.tri = np.array(tri, dtype=np.int64).reshape(-1, 3)  # a copy: callers reorient theirs
        A = P[self.tri[:, 0]]
        v = P[self.tri[:, 1]] - A
        w = P[self.tri[:, 2]] - A
        with np.errstate(over="ignore", invalid="ignore"):
            self.N = np.column_stack([v[:, 1] * w[:, 2] - v[:, 2] * w[:, 1],
                                      v[:, 2] * w[:, 0] - v[:, 0] * w[:, 2],
                                      v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]])
            self.absn = np.column_stack([np.abs(v[:, 1] * w[:, 2]) + np.abs(v[:, 2] * w[:, 1]),
                                         np.abs(v[:, 2] * w[:, 0]) + np.abs(v[:, 0] * w[:, 2]),
                                         np.abs(v[:, 0] * w[:, 1]) + np.abs(v[:, 1] * w[:, 0])])
        self.A = A

    def signs(self, plane: np.ndarray, x: np.ndarray) -> np.ndarray:
        """int8 signs of orient(tri[plane], x), row by row."""
        plane = np.asarray(plane, dtype=np.int64)
        x = np.asarray(x, dtype=np.int64)
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            u = self.P[x] - self.A[plane]
            N = self.N[plane]
            val = u[:, 0] * N[:, 0] + u[:, 1] * N[:, 1] + u[:, 2] * N[:, 2]
            absn = self.absn[plane]
            perm = np.abs(u[:, 0]) * absn[:, 0] + np.abs(u[:, 1]) * absn[:, 1] + np.abs(u[:, 2]) * absn[:, 2]
            sure = (np.abs(val) > _O3D_ERRBOUND_A * perm) & (perm > _TINY)
        out = np.where(sure, np.sign(np.where(sure, val, 0.0)), 0).astype(np.int8)
        unsure = np.flatnonzero(~sure)
        if len(unsure):
            out[unsure] = orient3d_signs(self.P, np.column_stack([self.tri[plane[unsure]], x[unsure]]))
        return out


class _Centre:
    """Exact signs orient(x, y, z, o) for a fixed point o strictly inside the hull.

    o is strictly inside a tetrahedron of four points of P, hence strictly
    inside conv(P) and strictly on the inner side of every hull facet.  It is a
    float point when one is found strictly inside the tetrahedron (checked
    exactly); otherwise (points within rounding of a plane, where no float lies
    strictly inside) the exact centroid, with signs from integer arithmetic.
    """

    def __init__(self, P: np.ndarray, ints: list, exact_only: bool = False):
        self.P = P
        self.n = n = len(P)
        self.tet = tet = _spread_tetrahedron(P)
        self.ints = ints
        self.Pe: np.ndarray | None = None
        a, b, c, d = (P[i] for i in tet)
        with np.errstate(over="ignore", invalid="ignore"):
            candidates = [(a + b + c + d) / 4, a / 4 + b / 4 + c / 4 + d / 4, a + ((b - a) + (c - a) + (d - a)) / 4]
        faces = np.array([[tet[1], tet[2], tet[3], tet[0]], [tet[0], tet[2], tet[3], tet[1]],
                          [tet[0], tet[1], tet[3], tet[2]], [tet[0], tet[1], tet[2], tet[3]]], dtype=np.int64)
        for o in [] if exact_only else candidates:
            if not np.isfinite(o).all():
                continue
            Pe = np.vstack([P, o[None, :]])
            want = orient3d_signs(Pe, faces)  # the opposite vertex's side of each face
            got = orient3d_signs(Pe, np.column_stack([faces[:, :3], np.full(4, n)]))
            if np.array_equal(want, got):
                self.Pe = Pe
                break
        if self.Pe is None:
            self._I = int_array(ints)
            self._o4 = self._I[list(tet)].sum(axis=0)  # 4 o, exact

    def signs(self, tri: np.ndarray) -> np.ndarray:
        """int8 signs of orient(x, y, z, o) for the rows (x, y, z) of ``tri`` (0 if two coincide)."""
        tri = np.asarray(tri, dtype=np.int64).reshape(-1, 3)
        if self.Pe is not None:
            return orient3d_signs(self.Pe, np.column_stack([tri, np.full(len(tri), self.n)]))
        I = self._I
        x = I[tri[:, 0]]
        b, c = I[tri[:, 1]] - x, I[tri[:, 2]] - x
        d = self._o4 - 4 * x  # = 4 (o - x): same sign
        det = (b[:, 0] * (c[:, 1] * d[:, 2] - c[:, 2] * d[:, 1]) - b[:, 1] * (c[:, 0] * d[:, 2] - c[:, 2] * d[:, 0])
               + b[:, 2] * (c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0]))
        return np.array([(v > 0) - (v < 0) for v in det.tolist()], dtype=np.int8)


def _spread_tetrahedron(P: np.ndarray) -> tuple[int, int, int, int]:
    """Four points of P spanning a non-degenerate tetrahedron (exact), chosen far apart.

    Far apart keeps the float interior point well inside and the filters sure.
    P must not be coplanar (check_points).
    """
    n = len(P)
    with np.errstate(over="ignore", invalid="ignore"):
        scale = float(np.max(np.abs(P)))
        Q = P / scale if np.isfinite(scale) and scale > 0 else P
        i0 = int(np.argmin(Q[:, 0]))
        d2 = ((Q - Q[i0]) ** 2).sum(axis=1)
        i1 = int(np.nanargmax(d2))
        u = Q[i1] - Q[i0]
        w = np.cross(Q - Q[i0], u)
        i2 = int(np.nanargmax((w**2).sum(axis=1)))
        nrm = np.cross(u, Q[i2] - Q[i0])
        i3 = int(np.nanargmax(np.abs((Q - Q[i0]) @ nrm)))
    quad = (i0, i1, i2, i3)
    if len(set(quad)) == 4 and orient3d(*(P[i] for i in quad)) != 0:
        return quad
    # Rounding chose badly (a set very close to a line or plane): find one exactly.
    from .points import _collinear_mask

    i1 = i1 if i1 != i0 else (i0 + 1) % n
    k = int(np.flatnonzero(~_collinear_mask(P, i0, i1))[0])
    quads = np.column_stack([np.full(n, i0), np.full(n, i1), np.full(n, k), np.arange(n)])
    return (i0, i1, k, int(np.flatnonzero(orient3d_signs(P, quads))[0]))


class _Rejected(Exception):
    """Internal: the proposed triangles are not certified (Qhull erred, or the input is not convex)."""


def _certify(P: np.ndarray, tris, centre: _Centre):
    """Certify proposed triangles as the boundary of conv(P) (the module docstring's checks 1-7).

    Returns the outward triangles (F, 3) and the facet label of each triangle
    (coplanar neighbours share one), or ``("facet", points)`` / ``("inside",
    points)`` for points that are not vertices, or raises _Rejected when the
    proposal itself is wrong.
    """
    n = len(P)
    T = np.array(tris, dtype=np.int64).reshape(-1, 3)
    F = len(T)
    if F < 4 or T.min() < 0 or T.max() >= n:
        raise _Rejected("not a surface")
    # 1. o strictly inside every triangle's plane; orient outward.
    fast = centre.Pe is not None
    Q = centre.Pe if fast else P
    planes = _Planes(Q, T)  # plane of each triangle as Qhull gave it
    rows = np.arange(F)
    s = planes.signs(rows, np.full(F, n)) if fast else centre.signs(T)
    if (s == 0).any():
        raise _Rejected("a triangle's plane passes through the interior point")
    flip = s > 0
    T[flip, 1], T[flip, 2] = T[flip, 2], T[flip, 1]
    # Half-edge h = 3f + j runs from T[f, j] to T[f, j+1]; third[h] is the triangle's other corner.
    tail = T.ravel()
    head = T[:, [1, 2, 0]].ravel()
    third = T[:, [2, 0, 1]].ravel()
    # 2. closed, consistently oriented: each directed edge once, its reverse once.
    code = tail * n + head
    order = np.argsort(code)
    cs = code[order]
    if (cs[1:] == cs[:-1]).any():
        raise _Rejected("a directed edge is used twice")
    rev = head * n + tail
    rorder = np.argsort(rev)
    if not np.array_equal(cs, rev[rorder]):
        raise _Rejected("an edge bounds only one triangle")
    twin = np.empty(3 * F, dtype=np.int64)
    twin[order] = rorder  # rev(twin[h]) = code(h): twin[h] runs the other way
    used = np.zeros(n, dtype=bool)
    used[tail] = True
    # 5. one piece (given the rest, each component is a sphere with |T| = 2V - 4).
    if F != 2 * int(used.sum()) - 4:
        raise _Rejected("not one sphere")
    # 3. convex (or flat) at every edge: the far corner of the neighbour against the
    # triangle's plane (a cyclic rotation of the triangle has the same plane sign).
    e = np.flatnonzero(tail < head)
    fe = e // 3
    es = planes.signs(fe, third[twin[e]])
    es[flip[fe]] *= -1
    if (es > 0).any():
        raise _Rejected("a reflex edge")
    # 4. the link of every vertex winds once around the line through it and o.
    first = np.empty(n, dtype=np.int64)
    first[tail[::-1]] = np.arange(3 * F)[::-1]  # some half-edge leaving each used vertex
    if fast:
        verts = np.flatnonzero(used)
        vplanes = _Planes(Q, np.column_stack([verts, head[first[verts]], np.full(len(verts), n)]))
        slot = np.empty(n, dtype=np.int64)
        slot[verts] = np.arange(len(verts))
        sig = vplanes.signs(slot[tail], head)
    else:
        sig = centre.signs(np.column_stack([tail, head[first[tail]], head]))
    h = np.arange(3 * F)
    prev = h - h % 3 + (h + 2) % 3  # the half-edge third -> tail of the same triangle
    sig_next = sig[twin[prev]]  # s(b) for the step a -> b of triangle (v, a, b)
    winding = np.bincount(tail[(sig > 0) & (sig_next <= 0)], minlength=n)
    if (winding[used] != 1).any():
        raise _Rejected("a vertex star does not wind once")
    # 6. strict corners: three strictly convex edges at every vertex.
    strict = es < 0
    corners = np.bincount(tail[e[strict]], minlength=n) + np.bincount(head[e[strict]], minlength=n)
    on_surface = np.flatnonzero(used & (corners < 3)).tolist()
    # 7. every point a vertex: locate the others against the certified polytope.
    inside: list[int] = []
    unused = np.flatnonzero(~used)
    if len(unused):
        top, touch = _locate(P, T, unused)
        if (top > 0).any():
            raise _Rejected("a point outside the proposed hull")
        on_surface += unused[touch].tolist()
        inside = unused[~touch].tolist()
    if on_surface:
        return ("facet", sorted(on_surface))
    if inside:
        return ("inside", inside)
    label = np.arange(F)
    flat = e[es == 0]
    if len(flat):
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        g = coo_matrix((np.ones(len(flat), dtype=np.int8), (flat // 3, twin[flat] // 3)), shape=(F, F))
        _, label = connected_components(g, directed=False)
    return T, label, twin


def _locate(P: np.ndarray, T: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For points idx: the largest sign against the outward triangles T, and whether it is 0 with some.

    Every point against every triangle (exact, Shewchuk's filter): only points
    that are no vertex of the proposal come here, i.e. bad input or a Qhull slip.
    """
    planes = _Planes(P, T)
    F = len(T)
    top = np.full(len(idx), -1, dtype=np.int8)
    touch = np.zeros(len(idx), dtype=bool)
    step = max(1, 1_000_000 // F)
    for lo in range(0, len(idx), step):
        chunk = idx[lo : lo + step]
        S = planes.signs(np.tile(np.arange(F), len(chunk)), np.repeat(chunk, F)).reshape(len(chunk), F)
        top[lo : lo + step] = S.max(axis=1)
        touch[lo : lo + step] = (S == 0).any(axis=1)
    return top, touch & (top == 0)


def _polygons(P: np.ndarray, T: np.ndarray, label: np.ndarray, twin: np.ndarray) -> list[tuple[int, ...]]:
    """The facets as outward cyclic tuples, in the order of their first triangle.

    A facet of several triangles is the cycle of its boundary half-edges,
    started where the former construction (Andrew's monotone chain in a
    coordinate projection) started it, so hulls are reproduced exactly.
    """
    F = len(T)
    tris = T.tolist()
    if len(label) == F and (label == np.arange(F)).all():
        return list(map(tuple, tris))
    first = np.full(F, F, dtype=np.int64)
    np.minimum.at(first, label, np.arange(F))
    size = np.bincount(label, minlength=F)
    polys: list[tuple[int, ...]] = []
    merged = np.flatnonzero(size > 1)
    cycles: dict[int, tuple[int, ...]] = {}
    if len(merged):
        h = np.arange(3 * F)
        lab_h = label[h // 3]
        bnd = np.flatnonzero((size[lab_h] > 1) & (lab_h != label[twin // 3]))
        tail = T.ravel()
        head = T[:, [1, 2, 0]].ravel()
        bnd = bnd[np.argsort(lab_h[bnd], kind="stable")]
        groups = np.split(bnd, np.flatnonzero(np.diff(lab_h[bnd])) + 1)
        for g in groups:
            nxt = dict(zip(tail[g].tolist(), head[g].tolist()))
            start = int(tail[g[0]])
            cyc = [start]
            v = nxt[start]
            while v != start:
                cyc.append(v)
                v = nxt[v]
            cycles[int(lab_h[g[0]])] = _old_start(P, cyc)
    for f in np.sort(first[first < F]).tolist():
        c = int(label[f])
        polys.append(cycles[c] if c in cycles else tuple(tris[f]))
    return polys


def _old_start(P: np.ndarray, cyc: list[int]) -> tuple[int, ...]:
    """Rotate an outward facet cycle to start where the monotone-chain construction started it.

    That construction projected the facet along the axis of the largest normal
    component of its three lowest-indexed corners (the next axis if that
    projection is degenerate), started its counter-clockwise chain at the
    lexicographically smallest projected corner, and reversed the chain when
    it was not outward.
    """
    verts = sorted(cyc)
    Q = P[verts[:3]]
    nrm = np.cross(Q[1] - Q[0], Q[2] - Q[0])
    for drop in np.argsort(-np.abs(nrm)).tolist():
        keep = [k for k in range(3) if k != drop]
        tri = [tuple(q) for q in Q[:, keep].tolist()]
        if _orient2d(*tri):
            break
    k = len(cyc)
    proj = P[cyc][:, keep]
    low = min(range(k), key=lambda i: (proj[i, 0], proj[i, 1]))
    ccw = _orient2d(*(tuple(proj[(low + j) % k]) for j in range(3))) > 0
    start = low if ccw else (low + 1) % k
    return tuple(cyc[start:] + cyc[:start])


def _volume6(I: np.ndarray, facets: np.ndarray) -> int:
    """6 x the exact volume (scaled by 2**(3 shift)) bounded by the outward triangles ``facets``.

    The cone from vertex 0: with coordinates relative to it, det[b-a, c-a, 0-a]
    = -det[a, b, c], and triangles through vertex 0 contribute 0.
    """
    J = I - I[0]
    total = 0
    for lo in range(0, len(facets), 32768):  # blocks bound the object arrays' memory
        f = facets[lo : lo + 32768]
        a, b, c = J[f[:, 0]], J[f[:, 1]], J[f[:, 2]]
        cross_x = b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1]
        cross_y = b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2]
        cross_z = b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]
        total += int((a[:, 0] * cross_x + a[:, 1] * cross_y + a[:, 2] * cross_z).sum())
    return total


def convex_hull(points: np.ndarray) -> Hull:
    """Exact hull of points in convex position; a NotConvexError (an InputError) names any point that is
    not a vertex.

    ``points`` must already have passed :func:`mintet.points.check_points`.
    Linear in the number of points and facets apart from Qhull's and the
    sorts' n log n (see the module docstring for what is checked and why it
    suffices); a polygonal facet with k corners adds its C(k, 2) segments to
    ``edge_codes``.
    """
    # Huge or tiny coordinates may overflow or underflow the float filters; every
    # such sign is then decided exactly, so the warnings are noise.
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        return _convex_hull(np.ascontiguousarray(points, dtype=np.float64))


def _convex_hull(P: np.ndarray) -> Hull:
    n = len(P)
    ints, shift = exact_coordinates(P)
    centre = _Centre(P, ints)
    facets = _qhull_facets(P)
    try:
        if facets is None:
            raise _Rejected("Qhull failed")
        res = _certify(P, facets, centre)
    except _Rejected:
        # Qhull's output failed the exact check: build the hull exactly instead
        # (beneath_beyond names a point that is not a vertex, if there is one).
        _, facets = beneath_beyond(P, range(n))
        try:
            res = _certify(P, facets, centre)
        except _Rejected:
            raise NotConvexError("points are not in convex position") from None
    if isinstance(res[0], str) and res[0] == "facet":
        what = res[1]
        raise NotConvexError(
            f"point{'s' if len(what) > 1 else ''} {_fmt(what)} lie{'' if len(what) > 1 else 's'} on a hull facet "
            "or edge without being a corner of it: not a vertex of the polyhedron"
        )
    if isinstance(res[0], str):
        what = res[1]
        raise NotConvexError(f"point{'s' if len(what) > 1 else ''} {_fmt(what)} "
                             f"{'are' if len(what) > 1 else 'is'} not in convex position "
                             f"({'they lie' if len(what) > 1 else 'it lies'} inside the hull)")
    T, label, twin = res
    polygons = tuple(_polygons(P, T, label, twin))
    simplicial = len(polygons) == len(T)
    degree = np.zeros(n, dtype=np.int64)
    if simplicial:
        facets = np.array(polygons, dtype=np.int64).reshape(-1, 3)
        S = np.sort(facets, axis=1)
        E = np.concatenate([S[:, [0, 1]], S[:, [0, 2]], S[:, [1, 2]]])
        edges = frozenset((E[:, 0] * n + E[:, 1]).tolist())
        diagonals: frozenset[int] = frozenset()
        degree = np.bincount(facets.ravel(), minlength=n).astype(np.int64)
    else:
        tris = [(p[0], p[i], p[i + 1]) for p in polygons for i in range(1, len(p) - 1)]
        facets = np.array(tris, dtype=np.int64)
        ec_all: set[int] = set()
        dg: set[int] = set()
        for p in polygons:
            k = len(p)
            for i in range(k):
                degree[p[i]] += 1
            # Any segment on a facet's corners lies in the facet: a boundary edge of some
            # triangulation of it (all of them, for triangular facets).
            for i, j in combinations(range(k), 2):
                ec = edge_code(n, p[i], p[j])
                ec_all.add(ec)
                if (j - i) % k not in (1, k - 1):
                    dg.add(ec)
        edges, diagonals = frozenset(ec_all), frozenset(dg)
    I = int_array(ints)
    vol6 = _volume6(I, facets)
    hull = Hull(P, facets, edges, degree, ints, shift, vol6, polygons, diagonals)
    hull.__dict__["int_coords"] = I  # cached_property's slots: computed once, here
    return hull
