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

from ._core import Tetra
from .chromosome import chromosome, placing_tets
from .errors import InputError
from .problem import Problem
from .reference.placing import max_degree_vertex, pulling_tets, triangulate_polygon
from .reference.verify import verify
from .rngs import Stream

__all__ = [
    "placing",
    "random_order",
    "random_peeling",
    "axis_order",
    "ordered_peeling",
    "pulling",
    "pulling_tets",
    "triangulate_polygon",
    "max_degree_vertex",
    "pulling_order",
    "delaunay",
    "ear_tets",
    "initial_population",
    "AXIS_ORDERS",
    "BASELINES",
    "INITS",
    "baseline",
]

# The orders ordered peeling cycles through: (axis, descending).
AXIS_ORDERS = [("x", False), ("y", False), ("z", False), ("x", True), ("y", True), ("z", True)]
# The initializers of a population.
INITS = ("rp", "op", "pulling")


def placing(problem: Problem, order) -> Tetra:
    """The placing triangulation of the points inserted in ``order``."""
    return chromosome(problem, placing_tets(problem, order))


def random_order(problem: Problem, stream: Stream | np.random.Generator) -> np.ndarray:
    """A uniformly random insertion order (drawn from ``stream``): random peeling's."""
    rng = stream.rng if isinstance(stream, Stream) else stream
    return rng.permutation(problem.n)


def random_peeling(problem: Problem, stream: Stream | np.random.Generator) -> Tetra:
    """Placing in a uniformly random order (drawn from ``stream``)."""
    return placing(problem, random_order(problem, stream))


def axis_order(points: np.ndarray, axis: str = "x", descending: bool = False) -> np.ndarray:
    """Indices sorted by one coordinate, ties broken by the next ones (then by index)."""
    k = "xyz".index(axis)
    keys = [points[:, (k + 2) % 3], points[:, (k + 1) % 3], points[:, k]]
    if descending:
        keys = [-c for c in keys]
    return np.lexsort([np.arange(len(points))] + keys)


def ordered_peeling(problem: Problem, axis: str = "x", descending: bool = False) -> Tetra:
    """Placing in the order of one coordinate (the paper's ordered peeling)."""
    if axis not in ("x", "y", "z"):
        raise InputError(f"unknown axis {axis!r}; choose x, y or z")
    return placing(problem, axis_order(problem.points, axis, descending))


def pulling_order(problem: Problem) -> list[int]:
    """Vertices by decreasing hull degree, ties by index: the order pulling apexes are tried."""
    deg = problem.hull.degree
    return sorted(range(problem.n), key=lambda v: (-int(deg[v]), v))


def pulling(problem: Problem, apex: int | None = None, stream: Stream | None = None) -> Tetra:
    """Cone from ``apex`` (default: a maximum-degree vertex) to every facet not containing it.

    Polygonal facets are triangulated by a fan, or at random when ``stream`` is given.
    """
    return chromosome(problem, pulling_tets(problem, apex, stream))


def ear_tets(problem: Problem) -> np.ndarray | None:
    """Cut off hull vertices of degree 3 while there are any, then pull the rest; (t, 4) int64 tets.

    None on a hull with polygonal facets.  Cutting a degree-3 vertex v (links
    a, b, c) removes the one tet (v, a, b, c) and leaves the polytope on the
    other points with facet abc, whose edges are edges of the hull: an extreme
    point's cone has at least three facets, so v's three triangles are its
    facets and v lies strictly beyond abc.  So the cuts add no internal edge;
    a stacked polytope is cut down to one tetrahedron (n - 3 tets, the
    minimum), any other one is finished by pulling what remains from its
    maximum-degree vertex.  Combinatorial, O(n log n); the caller verifies.
    """
    hull = problem.hull
    if hull.degenerate:
        return None
    n = problem.n
    facets = [tuple(int(x) for x in f) for f in hull.facets]
    alive = [True] * len(facets)
    at: list[set[int]] = [set() for _ in range(n)]  # the live facets at each vertex
    for k, f in enumerate(facets):
        for v in f:
            at[v].add(k)
    left = n
    tets: list[tuple[int, ...]] = []
    ready = [v for v in range(n) if len(at[v]) == 3]
    while ready and left > 4:
        v = ready.pop()
        if len(at[v]) != 3:
            continue
        # Each facet at v, rotated to start at v, gives one directed link edge x -> y.
        link = {}
        for k in at[v]:
            f = facets[k]
            i = f.index(v)
            link[f[(i + 1) % 3]] = f[(i + 2) % 3]
            alive[k] = False
        a = next(iter(link))
        b = link[a]
        c = link[b]
        tets.append((v, a, b, c))
        at[v] = set()
        new = len(facets)
        facets.append((a, b, c))
        alive.append(True)
        for w in (a, b, c):
            at[w] = {k for k in at[w] if alive[k]} | {new}
            if len(at[w]) == 3:
                ready.append(w)
        left -= 1
    rest = [f for f, live in zip(facets, alive) if live]
    if left == 4:
        f = rest[0]
        apex = next(v for v in range(n) if at[v] and v not in f)
        tets.append((apex, *f))
    else:
        apex = max((v for v in range(n) if at[v]), key=lambda v: (len(at[v]), -v))
        tets.extend((apex, *f) for f in rest if apex not in f)
    return np.array(tets, dtype=np.int64)


def _unit_scale(P: np.ndarray) -> np.ndarray:
    """P scaled by a power of two to at most 1 in absolute value (exact), then centred on its box.

    Delaunay tetrahedralizations are invariant under similarities, and Qhull's
    float arithmetic fails at the ends of the float range (it cannot scale
    coordinates near 1e300 or 1e-300).  Only the result's indices are used,
    and they are verified exactly on the input's own coordinates.
    """
    top = float(np.abs(P).max()) if P.size else 0.0
    Q = np.ldexp(P, -np.frexp(top)[1]) if top > 0 else np.array(P, dtype=np.float64)
    return Q - (Q.min(axis=0) + Q.max(axis=0)) / 2


def delaunay(problem: Problem) -> Tetra:
    """scipy's (Qhull's) Delaunay tetrahedralization, reported only if it passes ``verify``.

    On (nearly) cospherical points, such as the sphere sets, every tetrahedralization
    is (nearly) Delaunay and which one Qhull returns is decided by round-off: its
    tetrahedron count there is an artefact, not a property of Delaunay.
    """
    from scipy.spatial import Delaunay, QhullError

    try:
        simplices = Delaunay(_unit_scale(problem.points)).simplices
    except QhullError as exc:
        raise InputError(f"scipy's Delaunay failed on these points: {str(exc).splitlines()[0]}") from None
    verdict = verify(problem, simplices)
    if not verdict:
        raise InputError(f"scipy's Delaunay output fails the exact certificate: {verdict.reason}")
    return chromosome(problem, simplices)


def initial_population(problem: Problem, init: str, size: int, stream: Stream, offset: int = 0) -> list[Tetra]:
    """``size`` compiled chromosomes from one initializer.

    rp: a fresh random order each; op: cycling through the axis orders (x, y, z,
    ascending then descending); pulling: cycling through the vertices by
    decreasing hull degree.  ``offset`` starts the cycle elsewhere (islands).
    Duplicates are kept (as one shared object); the statistics count distinct
    chromosomes.
    """
    out: list[Tetra] = []
    cache: dict = {}
    apexes = pulling_order(problem) if init == "pulling" else None
    for i in range(size):
        if init == "rp":
            T = random_peeling(problem, stream)
        elif init == "op":
            key = AXIS_ORDERS[(i + offset) % len(AXIS_ORDERS)]
            if key not in cache:
                cache[key] = ordered_peeling(problem, *key)
            T = cache[key]
        elif init == "pulling":
            key = apexes[(i + offset) % len(apexes)]
            if problem.hull.degenerate:
                # A fresh random triangulation of the polygonal facets per chromosome,
                # so the population does not start with one frozen choice.
                T = pulling(problem, key, stream)
            else:
                if key not in cache:
                    cache[key] = pulling(problem, key)
                T = cache[key]
        else:
            raise InputError(f"unknown initializer {init!r}; choose from: {', '.join(INITS)}")
        out.append(T)
    return out


BASELINES = ("rp", "op", "pulling", "delaunay")


def baseline(problem: Problem, method: str, seed=0) -> Tetra:
    """One baseline tetrahedralization by name: rp (seeded), op (x order), pulling, delaunay.

    Example::

        >>> from mintet.problem import prepare
        >>> from mintet.points import sphere
        >>> pr = prepare(sphere(20, 0))
        >>> baseline(pr, "pulling").tetrahedra == 2 * pr.n - 4 - int(pr.hull.degree.max())
        True
    """
    if method == "rp":
        return random_peeling(problem, np.random.default_rng(seed))
    if method == "op":
        return ordered_peeling(problem, "x")
    if method == "pulling":
        return pulling(problem)
    if method == "delaunay":
        return delaunay(problem)
    raise InputError(f"unknown baseline method {method!r}; choose from: {', '.join(BASELINES)}")
