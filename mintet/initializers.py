"""Initial tetrahedralizations: random / ordered peeling, pulling, and a Delaunay baseline.

Peeling (the paper's name) is the placing or beneath-beyond triangulation:
insert the points one at a time and cone each new point to the facets of the
current hull that it sees (strictly, exactly).  Random peeling uses a random
insertion order, ordered peeling the order sorted by one axis.  Pulling
(starring) from vertex v cones v to every hull facet not containing v, giving
2n - 4 - deg(v) tetrahedra on a simplicial polytope (a polygonal facet with k
corners gives k - 2).
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .hull import beneath_beyond
from .problem import Problem
from .rngs import Stream
from .tetra import Tetrahedralization, verify

__all__ = [
    "placing",
    "placing_tets",
    "random_order",
    "random_peeling",
    "ordered_peeling",
    "pulling",
    "pulling_tets",
    "triangulate_polygon",
    "max_degree_vertex",
    "pulling_order",
    "delaunay",
    "AXIS_ORDERS",
    "BASELINES",
    "baseline",
]

# The orders ordered peeling cycles through: (axis, descending).
AXIS_ORDERS = [("x", False), ("y", False), ("z", False), ("x", True), ("y", True), ("z", True)]


def placing_tets(problem: Problem, order) -> list[tuple[int, int, int, int]]:
    """The tets of the placing triangulation of the points inserted in ``order``."""
    tets, _ = beneath_beyond(problem.points, order)
    return tets


def placing(problem: Problem, order) -> Tetrahedralization:
    """The placing triangulation of the points inserted in ``order``."""
    return Tetrahedralization(problem, placing_tets(problem, order))


def random_order(problem: Problem, stream: Stream | np.random.Generator) -> np.ndarray:
    """A uniformly random insertion order (drawn from ``stream``): random peeling's."""
    rng = stream.rng if isinstance(stream, Stream) else stream
    return rng.permutation(problem.n)


def random_peeling(problem: Problem, stream: Stream | np.random.Generator) -> Tetrahedralization:
    """Placing in a uniformly random order (drawn from ``stream``)."""
    return placing(problem, random_order(problem, stream))


def axis_order(points: np.ndarray, axis: str = "x", descending: bool = False) -> np.ndarray:
    """Indices sorted by one coordinate, ties broken by the next ones (then by index)."""
    k = "xyz".index(axis)
    keys = [points[:, (k + 2) % 3], points[:, (k + 1) % 3], points[:, k]]
    if descending:
        keys = [-c for c in keys]
    return np.lexsort([np.arange(len(points))] + keys)


def ordered_peeling(problem: Problem, axis: str = "x", descending: bool = False) -> Tetrahedralization:
    """Placing in the order of one coordinate (the paper's ordered peeling)."""
    if axis not in ("x", "y", "z"):
        raise InputError(f"unknown axis {axis!r}; choose x, y or z")
    return placing(problem, axis_order(problem.points, axis, descending))


def max_degree_vertex(problem: Problem) -> int:
    """A hull vertex of maximum degree (the lowest index among ties)."""
    return int(np.argmax(problem.hull.degree))


def pulling_order(problem: Problem) -> list[int]:
    """Vertices by decreasing hull degree, ties by index: the order pulling apexes are tried."""
    deg = problem.hull.degree
    return sorted(range(problem.n), key=lambda v: (-int(deg[v]), v))


def triangulate_polygon(poly: tuple, stream: Stream | None = None) -> list[tuple[int, int, int]]:
    """Triangles of a convex polygon: a fan from its first corner, or random diagonal splits."""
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


def pulling_tets(problem: Problem, apex: int | None = None, stream: Stream | None = None) -> list[tuple[int, int, int, int]]:
    """The tets of the pulling from ``apex`` (see :func:`pulling`)."""
    v = max_degree_vertex(problem) if apex is None else int(apex)
    if not 0 <= v < problem.n:
        raise InputError(f"pulling apex {v} is not a point index (0..{problem.n - 1})")
    return [
        (a, b, c, v)
        for poly in problem.hull.polygons
        if v not in poly
        for a, b, c in triangulate_polygon(poly, stream)
    ]


def pulling(problem: Problem, apex: int | None = None, stream: Stream | None = None) -> Tetrahedralization:
    """Cone from ``apex`` (default: a maximum-degree vertex) to every facet not containing it.

    Polygonal facets are triangulated by a fan, or at random when ``stream`` is given.
    """
    return Tetrahedralization(problem, pulling_tets(problem, apex, stream))


def delaunay(problem: Problem) -> Tetrahedralization:
    """scipy's (Qhull's) Delaunay tetrahedralization, reported only if it passes ``verify``.

    On (nearly) cospherical points, such as the sphere sets, every tetrahedralization
    is (nearly) Delaunay and which one Qhull returns is decided by round-off: its
    tetrahedron count there is an artefact, not a property of Delaunay.
    """
    from scipy.spatial import Delaunay, QhullError

    try:
        simplices = Delaunay(problem.points).simplices
    except QhullError as exc:
        raise InputError(f"scipy's Delaunay failed on these points: {str(exc).splitlines()[0]}") from None
    verdict = verify(problem, simplices)
    if not verdict:
        raise InputError(f"scipy's Delaunay output fails the exact certificate: {verdict.reason}")
    return Tetrahedralization(problem, simplices)


BASELINES = ("rp", "op", "pulling", "delaunay")


def baseline(problem: Problem, method: str, seed=0, engine: str = "python"):
    """One baseline tetrahedralization by name: rp (seeded), op (x order), pulling, delaunay.

    ``engine`` "cpp" builds rp / op / pulling as compiled chromosomes (the same
    tets; the suites' runner only needs their counts); Delaunay is always Python's.
    """
    if engine == "cpp" and method in ("rp", "op", "pulling"):
        from .engine import chromosome, placing_tets

        if method == "pulling":
            return chromosome(problem, pulling_tets(problem), "cpp")
        order = random_order(problem, np.random.default_rng(seed)) if method == "rp" else axis_order(problem.points, "x")
        return chromosome(problem, placing_tets(problem, order, "cpp"), "cpp")
    if method == "rp":
        return random_peeling(problem, np.random.default_rng(seed))
    if method == "op":
        return ordered_peeling(problem, "x")
    if method == "pulling":
        return pulling(problem)
    if method == "delaunay":
        return delaunay(problem)
    raise InputError(f"unknown baseline method {method!r}; choose from: {', '.join(BASELINES)}")
