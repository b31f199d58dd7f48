"""Convex hulls, decided exactly: Qhull proposes, exact signs dispose.

A hull is a list of outward-oriented facets: convex polygons (triangles in
general position) whose every other point p has ``orient(a, b, c, p) < 0`` for
three consecutive corners a, b, c.  ``facets`` is a fan triangulation of them,
``facet_codes`` every triangle on one facet's corners (the possible boundary
faces of a tetrahedralization), ``edge_codes`` every segment between corners
of one facet (the possible boundary edges).  Qhull's facets are accepted only after
every facet/point sign has been checked exactly (:func:`mintet.predicates.plane_signs`);
when Qhull's answer fails that check, an exact beneath-beyond construction is
used instead.  Every point must be a corner of the polyhedron: a point inside a
facet or in the middle of a hull edge is rejected by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np

from .errors import InputError
from .predicates import orient3d, det6_exact, exact_coordinates, plane_signs

__all__ = ["Hull", "convex_hull", "beneath_beyond", "face_code", "edge_code"]

_EPS = 2.0**-53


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
    facet_codes: frozenset[int]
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


class _Facets:
    """Growable arrays of outward facets with float planes for the visibility filter."""

    def __init__(self, points: np.ndarray, cap: int = 64):
        self.P = points
        self.xyz = points.tolist()
        self.v = np.zeros((cap, 3), dtype=np.int64)
        self.nrm = np.zeros((cap, 3))
        self.off = np.zeros(cap)
        self.absn = np.zeros((cap, 3))
        self.absoff = np.zeros(cap)
        self.alive = np.zeros(cap, dtype=bool)
        self.m = 0
        self.n_alive = 0
        self.edge = {}  # directed edge (u, v) -> facet id

    def add(self, a: int, b: int, c: int) -> None:
        if self.m == len(self.off):
            for name in ("v", "nrm", "off", "absn", "absoff", "alive"):
                arr = getattr(self, name)
                grown = np.zeros((2 * len(arr),) + arr.shape[1:], dtype=arr.dtype)
                grown[: len(arr)] = arr
                setattr(self, name, grown)
        i = self.m
        # Scalar arithmetic: numpy's per-call overhead dominates for one facet.
        X = self.xyz
        ax, ay, az = X[a]
        bx, by, bz = X[b]
        cx, cy, cz = X[c]
        vx, vy, vz = bx - ax, by - ay, bz - az
        wx, wy, wz = cx - ax, cy - ay, cz - az
        nx, ny, nz = vy * wz - vz * wy, vz * wx - vx * wz, vx * wy - vy * wx
        mx = abs(vy * wz) + abs(vz * wy)
        my = abs(vz * wx) + abs(vx * wz)
        mz = abs(vx * wy) + abs(vy * wx)
        self.v[i] = (a, b, c)
        self.nrm[i] = (nx, ny, nz)
        self.off[i] = nx * ax + ny * ay + nz * az
        self.absn[i] = (mx, my, mz)
        self.absoff[i] = mx * abs(ax) + my * abs(ay) + mz * abs(az)
        self.alive[i] = True
        self.edge[(a, b)] = i
        self.edge[(b, c)] = i
        self.edge[(c, a)] = i
        self.m += 1
        self.n_alive += 1

    def kill(self, i: int) -> None:
        a, b, c = self.v[i].tolist()
        for e in ((a, b), (b, c), (c, a)):
            if self.edge.get(e) == i:
                del self.edge[e]
        self.alive[i] = False
        self.n_alive -= 1

    def compact(self) -> None:
        keep = np.flatnonzero(self.alive[: self.m])
        for name in ("v", "nrm", "off", "absn", "absoff", "alive"):
            arr = getattr(self, name)
            arr[: len(keep)] = arr[keep]
        self.alive[len(keep) :] = False
        self.m = len(keep)
        self.edge = {}
        for i, (a, b, c) in enumerate(self.v[: self.m].tolist()):
            self.edge[(a, b)] = i
            self.edge[(b, c)] = i
            self.edge[(c, a)] = i

    def visible(self, p: int) -> np.ndarray:
        """Ids of live facets whose plane has point p strictly outside (exact)."""
        m = self.m
        q = self.P[p]
        val = self.nrm[:m] @ q - self.off[:m]
        bound = 64.0 * _EPS * (self.absn[:m] @ np.abs(q) + self.absoff[:m]) + 1e-300
        alive = self.alive[:m]
        vis = alive & (val > bound)
        unsure = np.flatnonzero(alive & (np.abs(val) <= bound))
        if len(unsure):
            P = self.P
            for i in unsure.tolist():
                a, b, c = self.v[i].tolist()
                if orient3d(P[a], P[b], P[c], q) > 0:
                    vis[i] = True
        return np.flatnonzero(vis)


def beneath_beyond(points: np.ndarray, order) -> tuple[list[tuple[int, int, int, int]], np.ndarray]:
    """Placing triangulation: insert points in ``order``, coning each to the facets it sees.

    Returns the tetrahedra (sorted 4-tuples) and the final outward hull facets.
    Visibility is strict and exact.  Raises InputError when a point sees no facet
    (it is inside or on the hull of the points placed before it).
    """
    P = np.ascontiguousarray(points, dtype=np.float64)
    order = [int(i) for i in order]
    a, b, c = order[:3]
    rest = order[3:]
    for j, d in enumerate(rest):
        if orient3d(P[a], P[b], P[c], P[d]) != 0:
            break
    else:
        raise InputError("all points are coplanar")
    rest = rest[:j] + rest[j + 1 :]
    F = _Facets(P)
    for tri, apex in (((a, b, c), d), ((a, b, d), c), ((a, c, d), b), ((b, c, d), a)):
        x, y, z = tri
        if orient3d(P[x], P[y], P[z], P[apex]) > 0:
            y, z = z, y
        F.add(x, y, z)
    tets = [tuple(sorted((a, b, c, d)))]
    for p in rest:
        vis = F.visible(p)
        if len(vis) == 0:
            raise InputError(f"point {p} is not a vertex of the hull (it lies inside or on the hull of the others)")
        visset = set(vis.tolist())
        horizon = []
        for i in vis.tolist():
            x, y, z = F.v[i].tolist()
            tets.append(tuple(sorted((x, y, z, p))))
            for u, w in ((x, y), (y, z), (z, x)):
                if F.edge.get((w, u)) not in visset:
                    horizon.append((u, w))
        for i in vis.tolist():
            F.kill(i)
        for u, w in horizon:
            F.add(u, w, p)
        if F.m > 2 * F.n_alive + 64:
            F.compact()
    F.compact()
    return tets, F.v[: F.m].copy()


def _qhull_facets(P: np.ndarray) -> np.ndarray | None:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return np.asarray(ConvexHull(P).simplices, dtype=np.int64)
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


def _polygon(P: np.ndarray, verts: list[int], inside: int):
    """The coplanar points ``verts`` as an outward polygon (cyclic tuple), or a point that is not a vertex."""
    Q = P[verts]
    nrm = np.cross(Q[1] - Q[0], Q[2] - Q[0])
    for drop in np.argsort(-np.abs(nrm)).tolist():
        keep = [k for k in range(3) if k != drop]
        pts = [tuple(Q[i, keep].tolist()) for i in range(len(verts))]
        # Projection along an axis is injective on the plane iff some projected triangle is not flat.
        if any(_orient2d(pts[0], pts[i], pts[j]) for i in range(1, len(pts)) for j in range(i + 1, len(pts))):
            break
    order = sorted(range(len(pts)), key=lambda i: (Fraction(pts[i][0]), Fraction(pts[i][1])))
    chain: list[int] = []
    for seq in (order, order[::-1]):  # Andrew's monotone chain, strict turns only
        part: list[int] = []
        for i in seq:
            while len(part) >= 2 and _orient2d(pts[part[-2]], pts[part[-1]], pts[i]) <= 0:
                part.pop()
            part.append(i)
        chain += part[:-1]
    if len(chain) != len(verts):
        bad = sorted(set(range(len(verts))) - set(chain))
        return ("facet", [verts[i] for i in bad])
    poly = [verts[i] for i in chain]
    if orient3d(P[poly[0]], P[poly[1]], P[poly[2]], P[inside]) > 0:
        poly.reverse()
    return tuple(poly)


def _checked(P: np.ndarray, facets: np.ndarray):
    """Outward facet polygons if ``facets`` exactly triangulate the hull's boundary, else a reason.

    Coplanar neighbouring triangles are merged into one polygonal facet; a point
    on a facet's plane that is not a corner of that facet is reported.
    """
    n = len(P)
    S = plane_signs(P, facets)
    own = np.zeros_like(S, dtype=bool)
    rows = np.arange(len(facets))
    for k in range(3):
        own[rows, facets[:, k]] = True
    other = ~own
    pos = ((S > 0) & other).any(axis=1)
    neg = ((S < 0) & other).any(axis=1)
    zero = (S == 0) & other
    if (pos & neg).any():
        return "mixed"
    out = facets.copy()
    flip = pos
    out[flip, 1], out[flip, 2] = facets[flip, 2], facets[flip, 1]
    polys: list[tuple[int, ...]] = []
    seen: set[frozenset] = set()
    for r in range(len(out)):
        tri = out[r].tolist()
        if not zero[r].any():
            polys.append(tuple(tri))
            continue
        verts = frozenset(tri) | frozenset(np.flatnonzero(zero[r]).tolist())
        if verts in seen:
            continue
        seen.add(verts)
        inside = int(np.flatnonzero(S[r] != 0)[0])
        poly = _polygon(P, sorted(verts), inside)
        if isinstance(poly, tuple) and poly and poly[0] == "facet":
            return poly
        polys.append(poly)
    used = np.zeros(n, dtype=bool)
    for poly in polys:
        used[list(poly)] = True
    if not used.all():
        return ("inside", np.flatnonzero(~used).tolist())
    # A closed, consistently oriented surface of supporting polygons is the whole hull.
    directed = set()
    for poly in polys:
        for i in range(len(poly)):
            e = (poly[i], poly[(i + 1) % len(poly)])
            if e in directed:
                return "mixed"
            directed.add(e)
    for a, b in directed:
        if (b, a) not in directed:
            return "mixed"
    return polys


def convex_hull(points: np.ndarray) -> Hull:
    """Exact hull of points in convex position; InputError names any point that is not a vertex.

    ``points`` must already have passed :func:`mintet.points.check_points`.
    """
    P = np.ascontiguousarray(points, dtype=np.float64)
    n = len(P)
    facets = _qhull_facets(P)
    res = _checked(P, facets) if facets is not None else "mixed"
    if isinstance(res, str):
        # Qhull's output failed the exact check: build the hull exactly instead
        # (beneath_beyond names a point that is not a vertex, if there is one).
        _, facets = beneath_beyond(P, range(n))
        res = _checked(P, facets)
        if isinstance(res, str):
            raise InputError("points are not in convex position")
    if isinstance(res, tuple):
        kind, what = res
        if kind == "facet":
            raise InputError(
                f"point{'s' if len(what) > 1 else ''} {_fmt(what)} lie{'' if len(what) > 1 else 's'} on a hull facet "
                "or edge without being a corner of it: not a vertex of the polyhedron"
            )
        raise InputError(f"points {_fmt(what)} are not in convex position (they lie inside the hull)")
    polygons = tuple(res)
    tris = [(p[0], p[i], p[i + 1]) for p in polygons for i in range(1, len(p) - 1)]
    facets = np.array(tris, dtype=np.int64)
    facet_codes = set()
    edges = set()
    diagonals = set()
    degree = np.zeros(n, dtype=np.int64)
    for p in polygons:
        k = len(p)
        for i in range(k):
            degree[p[i]] += 1
        # Any triangle or segment on a facet's corners lies in the facet: boundary faces
        # and edges of some triangulation of it (all of them, for triangular facets).
        for x, y, z in combinations(p, 3):
            facet_codes.add(face_code(n, x, y, z))
        for i, j in combinations(range(k), 2):
            ec = edge_code(n, p[i], p[j])
            edges.add(ec)
            if (j - i) % k not in (1, k - 1):
                diagonals.add(ec)
    ints, shift = exact_coordinates(P)
    # Cone from vertex 0 to the facets not containing it: every det has the same sign.
    cone = [(a, b, c, 0) for a, b, c in facets.tolist() if 0 not in (a, b, c)]
    vol6 = -sum(det6_exact(ints, cone))
    return Hull(P, facets, frozenset(facet_codes), frozenset(edges), degree, ints, shift, vol6,
                polygons, frozenset(diagonals))
