"""A problem instance: validated points, their exact hull and the shared sign cache."""

from __future__ import annotations

import numpy as np

from .hull import Hull, convex_hull
from .points import check_points
from .predicates import SignCache

__all__ = ["Problem", "prepare"]


class Problem:
    """Points in convex position with everything every chromosome of them shares."""

    def __init__(self, points: np.ndarray, hull: Hull):
        self.points = points
        self.n = len(points)
        self.hull = hull
        self.signs = SignCache(points)

    def __reduce__(self):
        # Ship only the points: the receiver rebuilds the hull and starts its own cache.
        return (prepare, (self.points,))

    @property
    def hull_edges(self) -> int:
        return len(self.hull.edge_codes)


def prepare(points) -> Problem:
    """The one validation every entry point uses: InputError (one line) or a Problem."""
    if isinstance(points, Problem):
        return points
    P = check_points(points)
    return Problem(P, convex_hull(P))
