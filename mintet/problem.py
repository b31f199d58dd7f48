"""A problem instance: validated points, their exact hull and the shared sign cache."""

from __future__ import annotations

import numpy as np

from .hull import Hull, convex_hull
from .points import check_points
from .predicates import SignCache, has_coplanar_quadruple

__all__ = ["Problem", "prepare"]


class Problem:
    """Points in convex position with everything every chromosome of them shares."""

    def __init__(self, points: np.ndarray, hull: Hull):
        self.points = points
        self.n = len(points)
        self.hull = hull
        self.signs = SignCache(points)
        self._degenerate: bool | None = None

    # Up to this n the whole set is scanned for coplanar quadruples (vectorised).
    COPLANAR_SCAN_MAX_N = 60

    @property
    def degenerate(self) -> bool:
        """Polygonal facets, or (for n <= COPLANAR_SCAN_MAX_N) four coplanar points anywhere.

        Only degenerate problems keep 2-2 / 4-4 flip candidates (tracking them
        costs flip throughput).  Above the scan limit a
        simplicial hull is not scanned, so coplanar quadruples inside go
        without 4-4 flips; results stay valid (flips test strict crossings,
        crossover's regions are valid on any input).
        """
        if self._degenerate is None:
            self._degenerate = self.hull.degenerate or (
                self.n <= self.COPLANAR_SCAN_MAX_N and _has_coplanar_quadruple(self.points)
            )
        return self._degenerate

    def __reduce__(self):
        # Ship only the points: the receiver rebuilds the hull and starts its own cache.
        return (prepare, (self.points,))

    @property
    def hull_edges(self) -> int:
        """Edges on the boundary of any tetrahedralization: a triangulated sphere on n vertices has 3n - 6."""
        return 3 * self.n - 6


def prepare(points) -> Problem:
    """The one validation every entry point uses: InputError (one line) or a Problem."""
    if isinstance(points, Problem):
        return points
    P = check_points(points)
    return Problem(P, convex_hull(P))


def _has_coplanar_quadruple(P: np.ndarray) -> bool:
    """Are some four points coplanar (exact)?  The compiled scan; the numpy one without the extension."""
    try:
        from . import _core
    except ImportError:  # the reference kernels run without the extension
        return has_coplanar_quadruple(P)
    return _core.Problem(np.ascontiguousarray(P, dtype=np.float64), [], [], [], False).has_coplanar_quadruple()
