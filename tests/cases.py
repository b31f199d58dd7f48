"""What the geometry tests share: problems, hypothesis strategies, oracles and assertions.

Problems: generator sets (sphere, stacked, bi-umbrella; n in 5..200, most
small) and, about one example in five, a degenerate solid (polygonal facets,
coplanar interior quadruples: the 2-2 / 4-4 flips).  Oracles are independent
of mintet: Fractions for signs and crossings, from-scratch rebuilds and
candidate recomputations.  Builders of reference tetrahedralizations
(:func:`random_peeling`, :func:`ordered_peeling`, :func:`pulling`,
:func:`placing`) give :class:`mintet.reference.tetra.Tetrahedralization`
objects on the same tets as the tool's compiled initializers; :func:`cpp`
builds the compiled twin of a tet list.
"""

from __future__ import annotations

import functools
import itertools
from fractions import Fraction

import numpy as np
from hypothesis import HealthCheck
from hypothesis import strategies as st

from mintet import initializers as I
from mintet.chromosome import chromosome, core_rng
from mintet.hull import edge_code
from mintet.points import bi_umbrella, generate, sphere, stacked
from mintet.problem import prepare
from mintet.reference import flips as F
from mintet.reference.placing import placing_tets, pulling_tets
from mintet.reference.tetra import Tetrahedralization
from mintet.reference.verify import verify
from mintet.rngs import Stream

AXIS_ORDERS = I.AXIS_ORDERS

SLOW_OK = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

# ---------------------------------------------------------------------------
# helpers and strategies
# ---------------------------------------------------------------------------

KINDS = ("sphere", "stacked", "bi-umbrella")
# Degenerate solids (polygonal facets, coplanar interior quadruples): 2-2 / 4-4 flips live here.
SOLID_CASES = [
    ("cube", None), ("octahedron", None), ("cuboctahedron", None), ("truncated-tetrahedron", None),
    ("rhombic-dodecahedron", None), ("icosahedron", None), ("prism", 6), ("prism", 10), ("antiprism", 8),
]


def _points(kind: str, n: int, seed: int) -> np.ndarray:
    if kind == "sphere":
        return sphere(n, seed)
    if kind == "stacked":
        return stacked(n, seed)
    if kind == "bi-umbrella":
        return bi_umbrella(n - 2, seed)  # n = k + 2 points
    return generate(kind, n)  # a solid


@functools.lru_cache(maxsize=256)
def problem_of(kind: str, n: int, seed: int):
    return prepare(_points(kind, n, seed))


# n in 5..200, most examples small: 5 + 195 u^3 for u uniform in [0, 1].
sizes = st.integers(0, 1000).map(lambda u: 5 + (195 * u**3) // 10**9)
small_sizes = st.integers(5, 14)
kinds = st.sampled_from(KINDS)
seeds = st.integers(0, 2**16)


@st.composite
def problems(draw, solids: bool = True):
    """A prepared problem: a generator set (n from ``sizes``) or, now and then, a degenerate solid."""
    if solids and draw(st.integers(0, 4)) == 0:
        name, n = draw(st.sampled_from(SOLID_CASES))
        return problem_of(name, n, 0)
    return problem_of(draw(kinds), draw(sizes), draw(st.integers(0, 7)))


def expected_delta(kind: str) -> int:
    return {"23": 1, "32": -1, "22": 0, "44": 0}[kind]


def stream(seed: int) -> Stream:
    return Stream(np.random.default_rng(seed))


def fvec(v):
    return [Fraction(float(x)) for x in v]


def sub(p, q):
    return [x - y for x, y in zip(p, q)]


def dot(p, q):
    return sum(x * y for x, y in zip(p, q))


def cross(p, q):
    return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]


def frac_orient(a, b, c, d) -> int:
    """Reference sign of det[b-a, c-a, d-a] with Fractions (independent of mintet)."""
    A, B, C, D = (fvec(x) for x in (a, b, c, d))
    det = dot(cross(sub(B, A), sub(C, A)), sub(D, A))
    return (det > 0) - (det < 0)


def frac_crosses(a, b, c, d, e) -> bool:
    """Reference: does segment de meet the relative interior of triangle abc in one interior point?

    Computed by intersecting the segment with the plane and testing the
    intersection point's barycentric signs, all in Fractions.
    """
    A, B, C, D, E = (fvec(x) for x in (a, b, c, d, e))
    nrm = cross(sub(B, A), sub(C, A))
    sd, se = dot(nrm, sub(D, A)), dot(nrm, sub(E, A))
    if sd == 0 or se == 0 or (sd > 0) == (se > 0):
        return False  # an endpoint on the plane, both on one side, or a flat triangle
    t = sd / (sd - se)
    X = [d_ + t * (e_ - d_) for d_, e_ in zip(D, E)]
    for P, Q in ((A, B), (B, C), (C, A)):
        if dot(cross(sub(Q, P), sub(X, P)), nrm) <= 0:
            return False
    return True


def naive_sign(a, b, c, d) -> int:
    """The textbook float determinant, no error analysis."""
    a, b, c, d = ([float(x) for x in p] for p in (a, b, c, d))
    bx, by, bz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    cx, cy, cz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    dx, dy, dz = d[0] - a[0], d[1] - a[1], d[2] - a[2]
    det = bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx)
    return (det > 0) - (det < 0)


def linalg_sign(a, b, c, d) -> int:
    M = np.array([np.subtract(b, a), np.subtract(c, a), np.subtract(d, a)], dtype=float)
    return int(np.sign(np.linalg.det(M)))


def ulp_shift(x: float, k: int) -> float:
    x = np.float64(x)
    toward = np.inf if k > 0 else -np.inf
    for _ in range(abs(k)):
        x = np.nextafter(x, toward)
    return float(x)


def assert_incidence_consistent(T: Tetrahedralization) -> None:
    """faces / links / degree / zkey of T equal those of a from-scratch rebuild."""
    R = Tetrahedralization(T.problem, T.tets)
    assert {k: sorted(v) for k, v in T.faces.items()} == {k: sorted(v) for k, v in R.faces.items()}
    assert {k: sorted(v) for k, v in T.links.items()} == {k: sorted(v) for k, v in R.links.items()}
    assert list(T.degree) == list(R.degree)
    if hasattr(R, "zkey"):
        assert T.zkey == R.zkey
    for apexes in T.faces.values():
        assert 1 <= len(apexes) <= 2


def assert_candidates_fresh(T: Tetrahedralization) -> None:
    c23, c32 = F.recompute_candidates(T)
    pairs = [(T.c23, c23), (T.c32, c32)]
    if getattr(T, "c22", None) is not None:  # degenerate problems keep the count-neutral flips too
        c22, c44 = F.recompute_neutral(T)
        pairs += [(T.c22, c22), (T.c44, c44)]
    for inc, ref in pairs:
        assert len(inc.items) == len(set(inc.items)), "duplicate entries in a candidate set"
        assert set(inc.items) == ref
        assert {x: i for i, x in enumerate(inc.items)} == inc.pos


def assert_valid(T: Tetrahedralization) -> None:
    v = T.verify()
    assert v.ok, v.reason
    assert T.tetrahedra == T.internal_edges + T.n - 3


def snapshot(T: Tetrahedralization):
    cands = tuple(
        None if getattr(T, k, None) is None else (list(getattr(T, k).items), dict(getattr(T, k).pos))
        for k in ("c23", "c32", "c22", "c44")
    )
    return (set(T.tets), dict(T.faces), dict(T.links), list(T.degree), getattr(T, "zkey", None), cands)


def facet_codes(hull) -> set[int]:
    """Every triangle on one facet's corners, listed (C(k, 3) a facet): the definition ``Hull.on_facet`` tests."""
    n = hull.n
    return {(a * n + b) * n + c for p in hull.polygons for a, b, c in itertools.combinations(sorted(p), 3)}


def edge_set(T: Tetrahedralization) -> set[int]:
    return set(T.links)


def internal_edges_from_tets(problem, tets) -> int:
    n = problem.n
    edges = {edge_code(n, t[i], t[j]) for t in tets for i, j in itertools.combinations(range(4), 2)}
    return len(edges - problem.hull.edge_codes)


def nearly_coplanar_cases(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        # spread comparable to the coordinates' magnitude: the differences round too
        a, b, c = rng.uniform(-1, 1, (3, 3))
        s, t = rng.uniform(0, 1, 2)
        d = a + s * (b - a) + t * (c - a)
        d = np.array([ulp_shift(x, int(k)) for x, k in zip(d, rng.integers(-2, 3, 3))])
        yield a, b, c, d


# ---------------------------------------------------------------------------
# reference tetrahedralizations (the same tets as the tool's initializers)
# ---------------------------------------------------------------------------


def placing(pr, order) -> Tetrahedralization:
    return Tetrahedralization(pr, placing_tets(pr, order))


def random_peeling(pr, rng) -> Tetrahedralization:
    return placing(pr, I.random_order(pr, rng))


def ordered_peeling(pr, axis: str = "x", descending: bool = False) -> Tetrahedralization:
    return placing(pr, I.axis_order(pr.points, axis, descending))


def pulling(pr, apex=None, stream=None) -> Tetrahedralization:
    return Tetrahedralization(pr, pulling_tets(pr, apex, stream))


def start(pr, how: int, seed: int) -> Tetrahedralization:
    """A random peeling (how 0), an ordered peeling (1) or a pulling (2), by ``seed``."""
    if how == 0:
        return random_peeling(pr, np.random.default_rng(seed))
    if how == 1:
        return ordered_peeling(pr, *AXIS_ORDERS[seed % 6])
    return pulling(pr, seed % pr.n)


# ---------------------------------------------------------------------------
# the compiled twins
# ---------------------------------------------------------------------------


def reference(pr, tets) -> Tetrahedralization:
    """The reference twin of a tet list, its candidate sets built (in canonical order, as the core's)."""
    T = Tetrahedralization(pr, tets)
    F.ensure_candidates(T)
    return T


def cpp(pr, tets):
    """The compiled chromosome on ``tets`` (a tet list, a set, or a reference tetrahedralization's tets)."""
    return chromosome(pr, sorted(tets) if isinstance(tets, (set, frozenset)) else tets)


def rng(seed: int):
    """A compiled generator seeded from numpy's ``default_rng(seed)``."""
    return core_rng(np.random.default_rng(seed))


def tets_of(T) -> list[tuple[int, ...]]:
    return [tuple(t) for t in np.asarray(T.tet_array()).tolist()]


def assert_same_state(C, T: Tetrahedralization) -> None:
    """The compiled chromosome C and the reference T hold the same tetrahedralization and candidates."""
    assert tets_of(C) == sorted(T.tets)
    assert C.tetrahedra == T.tetrahedra and C.internal_edges == T.internal_edges
    assert C.degree().tolist() == list(T.degree)
    codes, a0, a1 = C.faces()
    faces = {int(k): sorted(x for x in (int(p), int(q)) if x >= 0) for k, p, q in zip(codes, a0, a1)}
    assert faces == {k: sorted(v) for k, v in T.faces.items()}
    ecodes, counts = C.edges()
    assert dict(zip(ecodes.tolist(), counts.tolist())) == {k: len(v) for k, v in T.links.items()}
    assert sorted(C.c23().tolist()) == sorted(T.c23.items)
    assert sorted(C.c32().tolist()) == sorted(T.c32.items)
    if T.c22 is not None:
        assert sorted(C.c22().tolist()) == sorted(T.c22.items)
        assert sorted(C.c44().tolist()) == sorted(T.c44.items)


def assert_fresh(C) -> None:
    """The compiled incremental candidate sets equal a from-scratch recomputation (no duplicates)."""
    r23, r32, r22, r44 = C.recompute()
    for inc, ref in ((C.c23(), r23), (C.c32(), r32), (C.c22(), r22), (C.c44(), r44)):
        assert len(set(inc.tolist())) == len(inc)
        assert sorted(inc.tolist()) == ref.tolist()


def assert_valid_compiled(pr, C) -> None:
    v = verify(pr, C.tet_array())
    assert v.ok, v.reason
    assert C.tetrahedra == C.internal_edges + pr.n - 3
