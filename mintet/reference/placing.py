"""The reference placing and pulling constructions (pure Python, exact).

Placing (beneath-beyond): insert the points one at a time and cone each new
point to the facets of the current hull that it sees, strictly and exactly
(:func:`beneath_beyond`).  Random and ordered peeling are placings in a random
or a coordinate order.  The compiled ``mintet._core.placing`` builds the same
tets (the tests compare them order by order); :mod:`mintet.hull` uses
:func:`beneath_beyond` to build a hull exactly when Qhull's proposal fails.
Pulling from vertex v cones v to every hull facet not containing v
(:func:`pulling_tets`): 2n - 4 - deg(v) tetrahedra on a simplicial polytope, a
polygonal facet of k corners giving k - 2.

Example::

    >>> from mintet.problem import prepare
    >>> from mintet.points import sphere
    >>> pr = prepare(sphere(12, 0))
    >>> len(pulling_tets(pr, 0)) == 2 * pr.n - 4 - int(pr.hull.degree[0])
    True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..predicates import orient3d, orient3d_signs

if TYPE_CHECKING:
    from ..problem import Problem

__all__ = ["beneath_beyond", "placing_tets", "pulling_tets", "triangulate_polygon", "max_degree_vertex"]

_EPS = 2.0**-53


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
        # ~(|val| > bound), not |val| <= bound: an overflowed (NaN) value is unsure, not invisible.
        unsure = np.flatnonzero(alive & ~(np.abs(val) > bound))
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
    a, b = order[:2]
    # The first simplex: the first point of the order off the line ab, then the first off
    # that plane (in convex position these are simply the third and fourth points).
    from ..points import _collinear_mask

    idx = np.array(order[2:], dtype=np.int64)
    off_line = np.flatnonzero(~_collinear_mask(P, a, b)[idx]) if len(idx) else idx
    if len(off_line) == 0:
        raise InputError("all points are collinear")
    j = int(off_line[0])
    c = order[2 + j]
    rest = order[2 : 2 + j] + order[3 + j :]
    quads = np.column_stack([np.full(len(rest), a), np.full(len(rest), b), np.full(len(rest), c), rest])
    off_plane = np.flatnonzero(orient3d_signs(P, quads)) if rest else []
    if len(off_plane) == 0:
        raise InputError("all points are coplanar")
    j = int(off_plane[0])
    d = rest[j]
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


def placing_tets(problem: "Problem", order) -> list[tuple[int, int, int, int]]:
    """The tets (sorted 4-tuples, in creation order) of the placing triangulation for insertion ``order``."""
    tets, _ = beneath_beyond(problem.points, order)
    return tets


def max_degree_vertex(problem: "Problem") -> int:
    """A hull vertex of maximum degree (the lowest index among ties)."""
    return int(np.argmax(problem.hull.degree))


def triangulate_polygon(poly: tuple, stream=None) -> list[tuple[int, int, int]]:
    """Triangles of a convex polygon: a fan from its first corner, or random diagonal splits.

    ``stream``: anything with ``random()`` (one draw per split), or None for the fan.
    """
    if stream is None:
        return [(poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1)]
    out = []
    stack = [tuple(poly)]
    while stack:
        p = stack.pop()
        if len(p) == 3:
            out.append(p)
            continue
        j = 1 + int(stream.random() * (len(p) - 2))  # the corner joined to edge (p[0], p[-1])
        out.append((p[0], p[j], p[-1]))
        if j > 1:
            stack.append(p[: j + 1])
        if j < len(p) - 2:
            stack.append(p[j:])
    return out


def pulling_tets(problem: "Problem", apex: int | None = None, stream=None) -> list[tuple[int, int, int, int]]:
    """The tets of the pulling from ``apex`` (default: a maximum-degree vertex).

    Polygonal facets are triangulated by a fan, or at random when ``stream`` is given.
    """
    v = max_degree_vertex(problem) if apex is None else int(apex)
    if not 0 <= v < problem.n:
        raise InputError(f"pulling apex {v} is not a point index (0..{problem.n - 1})")
    return [
        (a, b, c, v)
        for poly in problem.hull.polygons
        if v not in poly
        for a, b, c in triangulate_polygon(poly, stream)
    ]
