"""The prepare / verify path as it was before the local convexity check (commit 4aa9ab9).

Kept verbatim (only renamed imports) as the test oracle of the new exact local
hull check (tests/test_hull.py) and as the "old" column of
tests/bench/bench_prepare.py.  Not collected by pytest.  The all-pairs check here is
quadratic in time and memory: every hull facet is tested against every point.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

import numpy as np

from mintet.errors import InputError
from mintet.hull import Hull, edge_code, face_code
from mintet.points import check_points
from mintet.predicates import _det_int, orient3d, orient3d_signs, plane_signs
from mintet.problem import Problem
from mintet.reference.placing import beneath_beyond
from mintet.reference.verify import Verdict, as_tet_array


def prepare(points) -> Problem:
    """The old prepare(): check_points, then the all-pairs convex_hull."""
    P = check_points(points)
    return Problem(P, convex_hull(P))


def exact_coordinates(points: np.ndarray) -> tuple[list[tuple[int, int, int]], int]:
    """Points as exact integer triples and the shift k with point = ints / 2**k."""
    ratios = [[float(x).as_integer_ratio() for x in row] for row in np.asarray(points, dtype=float)]
    k = max(den.bit_length() - 1 for row in ratios for _, den in row)
    ints = [tuple(num << (k - (den.bit_length() - 1)) for num, den in row) for row in ratios]
    return ints, k


def det6_exact(ints: list[tuple[int, int, int]], quads) -> list[int]:
    """Exact 6x-volume determinants (integers, scaled by 2**(3k)) of index quadruples."""
    return [_det_int(ints[a], ints[b], ints[c], ints[d]) for a, b, c, d in quads]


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
        raise InputError(f"point{'s' if len(what) > 1 else ''} {_fmt(what)} "
                         f"{'are' if len(what) > 1 else 'is'} not in convex position "
                         f"({'they lie' if len(what) > 1 else 'it lies'} inside the hull)")
    polygons = tuple(res)
    tris = [(p[0], p[i], p[i + 1]) for p in polygons for i in range(1, len(p) - 1)]
    facets = np.array(tris, dtype=np.int64)
    edges = set()
    diagonals = set()
    degree = np.zeros(n, dtype=np.int64)
    for p in polygons:
        k = len(p)
        for i in range(k):
            degree[p[i]] += 1
        # Any segment on a facet's corners lies in the facet: a boundary edge of some
        # triangulation of it (all of them, for triangular facets).
        for i, j in combinations(range(k), 2):
            ec = edge_code(n, p[i], p[j])
            edges.add(ec)
            if (j - i) % k not in (1, k - 1):
                diagonals.add(ec)
    ints, shift = exact_coordinates(P)
    # Cone from vertex 0 to the facets not containing it: every det has the same sign.
    cone = [(a, b, c, 0) for a, b, c in facets.tolist() if 0 not in (a, b, c)]
    vol6 = -sum(det6_exact(ints, cone))
    return Hull(P, facets, frozenset(edges), degree, ints, shift, vol6,
                polygons, frozenset(diagonals))


def verify(problem: Problem, tets) -> Verdict:
    """The complete exact certificate that ``tets`` tetrahedralize the hull of ``problem``.

    Every tet is non-degenerate; every face of a tet is either a triangle on one
    hull facet used by exactly one tet (2n - 4 of them) or shared by exactly two
    tets on opposite sides of it; and the exact sum of tet volumes equals the
    exact hull volume.  (The local conditions make the tets cover the hull a
    constant number of times; the volume makes that number one.)
    """
    n = problem.n
    P = problem.points
    hull = problem.hull
    try:
        if np.size(tets) == 0:
            return Verdict(False, "no tetrahedra")
        T = as_tet_array(tets)
    except ValueError as exc:
        return Verdict(False, str(exc))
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
    apex = T[:, fidx[:, 3]].reshape(-1)
    codes = (F[:, 0] * n + F[:, 1]) * n + F[:, 2]
    order = np.argsort(codes, kind="stable")
    codes_s = codes[order]
    uniq, start, counts = np.unique(codes_s, return_index=True, return_counts=True)
    if (counts > 2).any():
        f = F[order[start[np.flatnonzero(counts > 2)[0]]]]
        return Verdict(False, f"face {f.tolist()} is shared by more than two tets")
    # Every triangle on one facet's corners, listed (quadratic, as the rest of this oracle).
    hull_codes = np.array(sorted({face_code(n, x, y, z) for p in hull.polygons for x, y, z in combinations(p, 3)}),
                          dtype=np.int64)
    single = uniq[counts == 1]
    on_hull = np.isin(single, hull_codes)
    if not on_hull.all():
        c = int(single[np.flatnonzero(~on_hull)[0]])
        return Verdict(False, f"face {[c // (n * n), (c // n) % n, c % n]} bounds one tet but is not a hull facet (a gap)")
    if len(single) != 2 * n - 4:
        # A triangulated sphere on the n hull vertices has 2n - 4 triangles.
        return Verdict(False, f"{len(single)} boundary triangles instead of {2 * n - 4}: the hull's facets are not tiled")
    pair = start[counts == 2]
    if len(pair):
        i1, i2 = order[pair], order[pair + 1]
        f = F[i1]
        s1 = orient3d_signs(P, np.column_stack([f, apex[i1]]))
        s2 = orient3d_signs(P, np.column_stack([f, apex[i2]]))
        bad = s1 == s2
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            return Verdict(False, f"the two tets on face {f[k].tolist()} lie on the same side of it (they overlap)")
    vol = sum(abs(v) for v in det6_exact(hull.exact_ints, T.tolist()))
    if vol != hull.volume6:
        return Verdict(False, "the tets' total volume differs from the hull's (exact): they cover it more than once")
    return Verdict(True)
