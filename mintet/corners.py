"""The corners of the convex hull of any point set, decided exactly: what ``--hull`` keeps.

:func:`hull_corners` returns the indices of the points that are vertices of
their hull (extreme points).  Qhull proposes them; the proposal is accepted
only when :func:`mintet.hull.convex_hull` certifies the proposed points as
strict corners in convex position and every other point lies inside or on
that hull (exact signs against each of its facets).  Then the set is
exactly the extreme points: a point outside the hull of the others is
extreme, and the hull of the proposal contains every point.  A point
found outside joins the proposal; a proposal that does not certify (Qhull
listed a point on a facet, say) is replaced by an exact placing
construction that skips every point inside or on the current hull.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError
from .hull import convex_hull
from .points import check_points
from .predicates import orient3d_signs, plane_signs

__all__ = ["hull_corners"]


def hull_corners(points: ArrayLike) -> np.ndarray:
    """Sorted int64 indices of the points that are corners (vertices) of their convex hull, exactly.

    ``points`` must pass :func:`mintet.points.check_points` (distinct, not
    flat); the corners are then at least 4 and in convex position, so
    ``points[hull_corners(points)]`` is a valid input of every command.

    >>> import numpy as np
    >>> cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    >>> hull_corners(np.vstack([cube, [[0.5, 0.5, 0.5], [0.5, 0.5, 1.0]]])).tolist()  # centre and a face centre
    [0, 1, 2, 3, 4, 5, 6, 7]
    """
    P = check_points(points)
    n = len(P)
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        V = _qhull_vertices(P)
        for _ in range(n + 1):  # each round adds a point for good or ends; see the module docstring
            try:
                hull = convex_hull(P[V])
            except InputError:
                V = _placing_corners(P, V)
                hull = convex_hull(P[V])  # exact corners in convex position: certifies
            outside = _outside(P, V[hull.facets], np.setdiff1d(np.arange(n), V))
            if not len(outside):
                return V
            V = np.union1d(V, outside)
    raise AssertionError("hull_corners did not converge")  # unreachable: V only grows between placings


def _qhull_vertices(P: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull, QhullError

    centre = (P.max(axis=0) + P.min(axis=0)) / 2
    size = float(np.max(P.max(axis=0) - P.min(axis=0)))
    try:  # Qhull wants moderate coordinates; its combinatorics do not depend on the scale
        return np.sort(ConvexHull((P - centre) / size).vertices).astype(np.int64)
    except (QhullError, ValueError, ZeroDivisionError, FloatingPointError):
        return np.arange(len(P), dtype=np.int64)


def _outside(P: np.ndarray, facets: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The points of idx strictly outside some outward facet (exact)."""
    out = []
    step = max(1, 2_000_000 // max(1, len(facets)))
    for lo in range(0, len(idx), step):
        chunk = idx[lo:lo + step]
        S = plane_signs(P, facets, chunk)
        out.append(chunk[(S > 0).any(axis=0)])
    return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)


def _placing_corners(P: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The corners among the points idx (which span 3D), by exact placing.

    Points are placed in order; one strictly beyond no facet of the current
    hull is inside or on it, so not a corner of the whole set, and is
    skipped.  The surviving surface's vertices include every corner; a vertex
    whose incident triangles lie in fewer than three planes sits inside a
    facet or an edge and is dropped.
    """
    idx = np.asarray(idx, dtype=np.int64)
    a, b = int(idx[0]), int(idx[1])  # distinct points: check_points
    c = next(int(i) for i in idx[2:] if not _collinear(P, a, b, int(i)))
    d = next(int(i) for i in idx if orient3d_signs(P, [[a, b, c, int(i)]])[0] != 0)
    facets: list[tuple[int, int, int]] = []
    for tri, apex in (((a, b, c), d), ((a, b, d), c), ((a, c, d), b), ((b, c, d), a)):
        x, y, z = tri
        # outward: the opposite corner strictly beneath (orient < 0)
        facets.append((x, y, z) if orient3d_signs(P, [[x, y, z, apex]])[0] < 0 else (x, z, y))
    F = np.array(facets, dtype=np.int64)
    for p in idx.tolist():
        if p in (a, b, c, d):
            continue
        seen = plane_signs(P, F, [p])[:, 0] > 0
        if not seen.any():
            continue
        visible = {(int(u), int(w)) for f in F[seen] for u, w in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
        horizon = [(u, w) for u, w in visible if (w, u) not in visible]
        F = np.vstack([F[~seen], np.array([(u, w, p) for u, w in horizon], dtype=np.int64)])
    return np.array(sorted(v for v in np.unique(F).tolist() if _planes_at(P, F, v) >= 3), dtype=np.int64)


def _collinear(P: np.ndarray, a: int, b: int, c: int) -> bool:
    from .points import _collinear_mask

    return bool(_collinear_mask(P[[a, b, c]], 0, 1)[2])


def _planes_at(P: np.ndarray, F: np.ndarray, v: int) -> int:
    """How many distinct planes (up to 3) the surface triangles at vertex v lie in (exact)."""
    reps: list[np.ndarray] = []
    for f in F[(F == v).any(axis=1)]:
        if not any((orient3d_signs(P, [[*r, f[0]], [*r, f[1]], [*r, f[2]]]) == 0).all() for r in reps):
            reps.append(f)
            if len(reps) == 3:
                break
    return len(reps)
