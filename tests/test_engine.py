"""Property tests of the geometric engine: predicates, hull/prepare, initializers, flips, verify.

Every property here is checked against an independent reference (Fractions,
a from-scratch rebuild, a from-scratch candidate recomputation, the exact
certificate), so a wrong sign, a stale incidence entry or a missed candidate
makes a test fail.  Sizes range over 5..200 points, biased towards small ones;
about one example in five of the tetrahedralization properties is a degenerate
solid (polygonal facets, coplanar interior quadruples, 2-2 / 4-4 flips), and
rotated solids exercise nearly-coplanar (rounded) quadruples.

    /work/venv/bin/python -m pytest tests/test_engine.py -q
"""

from __future__ import annotations

import functools
import itertools
import random
import re
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mintet import flips as F
from mintet import initializers as I
from mintet.errors import InputError
from mintet.hull import edge_code, face_code
from mintet.points import bi_umbrella, generate, sphere, stacked
from mintet.predicates import SignCache, orient3d, orient3d_exact, orient3d_signs
from mintet.problem import prepare
from mintet.rngs import Stream
from mintet.tetra import IndexedSet, Tetrahedralization, verify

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


def edge_set(T: Tetrahedralization) -> set[int]:
    return set(T.links)


def internal_edges_from_tets(problem, tets) -> int:
    n = problem.n
    edges = {edge_code(n, t[i], t[j]) for t in tets for i, j in itertools.combinations(range(4), 2)}
    return len(edges - problem.hull.edge_codes)


# ---------------------------------------------------------------------------
# predicates
# ---------------------------------------------------------------------------

coord = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
vec = st.tuples(coord, coord, coord)
grid = st.integers(-2, 2)
gvec = st.tuples(grid, grid, grid).map(lambda v: tuple(float(x) for x in v))


@settings(database=None, max_examples=300, deadline=None)
@given(a=vec, b=vec, c=vec, d=vec)
def test_orient3d_matches_exact_random(a, b, c, d):
    s = orient3d(a, b, c, d)
    assert s == orient3d_exact(a, b, c, d) == frac_orient(a, b, c, d)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@settings(database=None, max_examples=400, deadline=None)
@given(
    a=vec, b=vec, c=vec,
    s=st.floats(-2, 2), t=st.floats(-2, 2),
    ulps=st.tuples(*[st.integers(-3, 3)] * 3),
    on_line=st.booleans(),
    # moderate scales, and scales where the filter's products fall into subnormals or overflow
    scale=st.one_of(st.integers(-60, 60), st.sampled_from([-360, -352, -348, -344, -340, -330, -320, 320, 330, 338])),
)
def test_orient3d_nearly_degenerate(a, b, c, s, t, ulps, on_line, scale):
    a, b, c = np.array(a), np.array(b), np.array(c)
    if on_line:  # a, b, c, d nearly collinear
        c = a + 0.37 * (b - a)
    d = a + s * (b - a) + t * (c - a)
    d = [ulp_shift(x, k) for x, k in zip(d, ulps)]
    pts = [np.asarray(p, dtype=float) * 2.0**scale for p in (a, b, c, d)]
    ex = orient3d_exact(*pts)
    assert ex == frac_orient(*pts)
    assert orient3d(*pts) == ex
    # plain tuples of Python floats take the same path
    assert orient3d(*[tuple(map(float, p)) for p in pts]) == ex


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@settings(database=None, max_examples=60, deadline=None)
@given(a=vec, b=vec, c=vec, d=vec, k=st.sampled_from([-1070, -1000, -900, -300, 300, 900, 1000]))
def test_orient3d_extreme_magnitudes(a, b, c, d, k):
    """Scaling by 2**k is exact (barring underflow to subnormals); the sign must survive under/overflow."""
    pts = [np.array(p) * 2.0**k for p in (a, b, c, d)]
    assume(all(np.isfinite(p).all() for p in pts))
    assert orient3d(*pts) == frac_orient(*pts)


def _nearly_coplanar_cases(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        # spread comparable to the coordinates' magnitude: the differences round too
        a, b, c = rng.uniform(-1, 1, (3, 3))
        s, t = rng.uniform(0, 1, 2)
        d = a + s * (b - a) + t * (c - a)
        d = np.array([ulp_shift(x, int(k)) for x, k in zip(d, rng.integers(-2, 3, 3))])
        yield a, b, c, d


def test_naive_float_sign_is_wrong_where_orient3d_is_exact():
    wrong_naive = wrong_linalg = opposite = 0
    for a, b, c, d in _nearly_coplanar_cases(12345, 400):
        ex = frac_orient(a, b, c, d)
        assert ex != 0  # d is a few ulps off the plane
        assert orient3d(a, b, c, d) == ex
        assert orient3d(tuple(a), tuple(b), tuple(c), tuple(d)) == ex
        assert orient3d_exact(a, b, c, d) == ex
        assert orient3d_signs(np.array([a, b, c, d]), np.array([[0, 1, 2, 3]]))[0] == ex
        nv = naive_sign(a, b, c, d)
        wrong_naive += nv != ex
        opposite += nv == -ex
        wrong_linalg += linalg_sign(a, b, c, d) != ex
    # The float determinant is garbage on these inputs (often the opposite sign);
    # the filter must notice every time.
    assert wrong_naive > 20 and wrong_linalg > 20 and opposite > 10


def test_explicit_exactness_example():
    """One fixed quadruple: d is two ulps (in z) off the float nearest to a point of plane abc.

    The textbook float determinant says -1; the exact sign is +1.
    """
    a = (0.1, 0.2, 0.3)
    b = (1.7, -0.4, 2.9)
    c = (-3.3, 5.1, 0.7)
    d = tuple(float.fromhex(h) for h in ("-0x1.e666666666667p-1", "0x1.1ccccccccccccp+1", "0x1.428f5c28f5c27p+0"))
    assert frac_orient(a, b, c, d) == 1
    assert naive_sign(a, b, c, d) == -1  # the plain float formula gets the sign wrong
    assert orient3d(a, b, c, d) == 1
    assert orient3d_exact(a, b, c, d) == 1
    assert orient3d(b, a, c, d) == -1
    P = np.array([a, b, c, d])
    assert orient3d_signs(P, [[0, 1, 2, 3], [1, 0, 2, 3], [3, 2, 1, 0]]).tolist() == [1, -1, 1]
    assert SignCache(P).orient(0, 1, 2, 3) == 1
    # Naively, d and its neighbour one ulp up in y are on the same side; exactly they are not.
    d2 = (d[0], ulp_shift(d[1], 1), d[2])
    assert frac_orient(a, b, c, d2) == -1 == orient3d(a, b, c, d2)


@settings(database=None, max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), m=st.integers(4, 12), near=st.booleans())
def test_orient3d_signs_equals_exact_per_quad(data, m, near):
    pts = data.draw(st.lists(st.one_of(vec, gvec), min_size=m, max_size=m))
    P = np.array(pts, dtype=float)
    if near:  # append points one ulp off the plane of the first three
        rng = np.random.default_rng(data.draw(seeds))
        extra = []
        for _ in range(4):
            s, t = rng.uniform(-1, 2, 2)
            q = P[0] + s * (P[1] - P[0]) + t * (P[2] - P[0])
            extra.append([ulp_shift(x, int(k)) for x, k in zip(q, rng.integers(-1, 2, 3))])
        P = np.vstack([P, extra])
    k = data.draw(st.integers(1, 40))
    quads = np.array(data.draw(st.lists(st.tuples(*[st.integers(0, len(P) - 1)] * 4), min_size=k, max_size=k)))
    got = orient3d_signs(P, quads)
    assert got.dtype == np.int8 and got.shape == (k,)
    want = [orient3d_exact(*(P[i] for i in q)) for q in quads]
    assert got.tolist() == want
    assert orient3d_signs(P, np.zeros((0, 4), dtype=np.int64)).shape == (0,)


@settings(database=None, max_examples=200, deadline=None)
@given(pts=st.lists(st.one_of(vec, gvec), min_size=4, max_size=4), i=st.integers(0, 3), j=st.integers(0, 3))
def test_orient3d_antisymmetric_under_swaps(pts, i, j):
    assume(i != j)
    s = orient3d(*pts)
    q = list(pts)
    q[i], q[j] = q[j], q[i]
    assert orient3d(*q) == -s
    assert orient3d_exact(*q) == -orient3d_exact(*pts)


def _parity(p) -> int:
    inv = sum(p[x] > p[y] for x in range(4) for y in range(x + 1, 4))
    return -1 if inv % 2 else 1


@settings(database=None, max_examples=60, deadline=None)
@given(pts=st.lists(st.one_of(vec, gvec), min_size=6, max_size=6), quad=st.permutations(range(6)))
def test_signcache_orient_all_permutations(pts, quad):
    P = np.array(pts, dtype=float)
    # small sets are answered from a precomputed table, large ones from a memo: test both
    pad = np.random.default_rng(3).uniform(1e3, 2e3, size=(60, 3))
    q = quad[:4]
    base = orient3d(*(P[i] for i in q))
    for cache in (SignCache(P), SignCache(np.vstack([P, pad]))):
        for perm in itertools.permutations(range(4)):
            r = [q[k] for k in perm]
            s = cache.orient(*r)
            assert s == orient3d(*(P[i] for i in r))
            assert s == _parity(perm) * base
            assert cache.orient(*r) == s  # memoised answer is the same
        # repeated indices are flat
        assert cache.orient(q[0], q[0], q[1], q[2]) == 0
        assert cache.orient(q[1], q[2], q[1], q[3]) == 0


def _caches(pts):
    """SignCaches on the five points: as they are (small n) and padded with far points (large n).

    The cache answers small sets from a precomputed sign table and large ones from the
    coordinates; both paths must give the same exact answers on indices 0..4.
    """
    P = np.array(pts, dtype=float)
    pad = np.random.default_rng(7).uniform(1e3, 2e3, size=(60, 3))
    return [lambda: SignCache(P), lambda: SignCache(np.vstack([P, pad]))]


def _check_crossing(pts):
    want = frac_crosses(*pts)
    A, B, C, D, E = pts
    opposite = frac_orient(A, B, C, D) * frac_orient(A, B, C, E) < 0
    t = frac_orient(D, E, A, B)
    line_inside = t != 0 and frac_orient(D, E, B, C) == t and frac_orient(D, E, C, A) == t
    for make in _caches(pts):
        cache = make()
        assert cache.crosses(0, 1, 2, 3, 4) == want
        assert cache.crosses(0, 1, 2, 4, 3) == want  # memo is symmetric in d, e
        assert make().crosses(0, 1, 2, 4, 3) == want  # and so is the computation
        # the partial tests agree under their stated preconditions
        if opposite:
            assert make().crosses_face(0, 1, 2, 3, 4) == want
        if line_inside:
            assert make().crosses_link(0, 1, 2, 3, 4) == want
    return want


@settings(database=None, max_examples=200, deadline=None)
@given(pts=st.lists(st.one_of(gvec, gvec, vec), min_size=5, max_size=5, unique=True))
def test_signcache_crosses_matches_fraction_bruteforce(pts):
    _check_crossing(pts)


ivec = st.tuples(*[st.integers(-4, 4)] * 3).map(np.array)


@st.composite
def exact_crossing_configs(draw):
    """Segments de through exact points X of plane abc: inside, on an edge, at a corner, or outside.

    Coordinates are integers, so every degenerate case (an endpoint on the plane, the
    segment through an edge or a vertex, a segment in the plane) is represented exactly.
    """
    A, B, C = (6 * draw(ivec) for _ in range(3))
    al = draw(st.integers(-2, 8))
    be = draw(st.integers(-2, 8))
    X = (al * A + be * B + (6 - al - be) * C) // 6  # exact: A, B, C are multiples of 6
    v = draw(ivec)
    D = X + draw(st.integers(-3, 3)) * v
    E = X + draw(st.integers(-3, 3)) * v
    pts = [tuple(float(x) for x in p) for p in (A, B, C, D, E)]
    assume(len(set(pts)) == 5)
    return pts


@settings(database=None, max_examples=300, deadline=None)
@given(pts=exact_crossing_configs())
def test_signcache_crosses_exact_degenerate_cases(pts):
    _check_crossing(pts)


def test_signcache_crosses_fixed_cases():
    A, B, C = (0.0, 0.0, 0.0), (6.0, 0.0, 0.0), (0.0, 6.0, 0.0)
    up, down = 1.0, -1.0
    cases = {
        ((1.0, 1.0, up), (1.0, 1.0, down)): True,  # through the interior
        ((1.0, 1.0, 0.0), (1.0, 1.0, down)): False,  # an endpoint inside the triangle
        ((3.0, 0.0, up), (3.0, 0.0, down)): False,  # through an edge
        ((0.0, 0.0, up), (0.0, 0.0, down)): False,  # through a corner
        ((5.0, 5.0, up), (5.0, 5.0, down)): False,  # outside
        ((1.0, 1.0, up), (1.0, 1.0, 2.0)): False,  # both above
        ((-1.0, 1.0, 0.0), (3.0, 1.0, 0.0)): False,  # in the plane, across the triangle
        ((1.0, 1.0, up), (2.0, 2.0, down)): True,  # slanted through the interior
        ((2.9, 2.9, up), (3.1, 3.1, down)): False,  # through the hypotenuse at (3, 3)
    }
    for (D, E), want in cases.items():
        assert frac_crosses(A, B, C, D, E) == want
        assert _check_crossing([A, B, C, D, E]) == want


@settings(database=None, max_examples=80, deadline=None)
@given(
    a=vec, b=vec, c=vec,
    s=st.floats(0, 1), t=st.floats(0, 1), off=st.floats(-1, 1), ulps=st.tuples(*[st.integers(-2, 2)] * 3),
)
def test_signcache_crosses_nearly_degenerate(a, b, c, s, t, off, ulps):
    """Segments through (or one ulp beside) an edge or the inside of the triangle."""
    A, B, C = np.array(a), np.array(b), np.array(c)
    X = A + s * (B - A) + t * (C - A)  # may be outside when s + t > 1
    X = np.array([ulp_shift(x, k) for x, k in zip(X, ulps)])
    nrm = np.cross(B - A, C - A)
    nn = np.linalg.norm(nrm)
    assume(nn > 1e-9)
    D, E = X + off * nrm / nn * 10, X - (1 + off) * nrm / nn * 3
    pts = [tuple(map(float, p)) for p in (A, B, C, D, E)]
    assume(len(set(pts)) == 5)
    _check_crossing(pts)


# ---------------------------------------------------------------------------
# initializers
# ---------------------------------------------------------------------------


def pulling_count(pr, v) -> int:
    """Tets of the cone from v: 2n - 4 - deg(v) on simplicial hulls, sum of (k - 2) over k-gons without v."""
    polys = getattr(pr.hull, "polygons", None) or [tuple(f) for f in pr.hull.facets.tolist()]
    return sum(len(p) - 2 for p in polys if v not in p)


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_initializers_verify(pr, seed):
    n = pr.n
    results = {}
    for s in (seed, seed + 1, seed + 2):
        results[f"rp{s}"] = I.random_peeling(pr, np.random.default_rng(s))
    results["rp-stream"] = I.random_peeling(pr, stream(seed))
    for axis, desc in I.AXIS_ORDERS:
        results[f"op{axis}{desc}"] = I.ordered_peeling(pr, axis, desc)
    results["pulling"] = I.pulling(pr)
    try:
        results["delaunay"] = I.delaunay(pr)
    except InputError:
        pass  # allowed: delaunay reports only certified output
    for name, T in results.items():
        v = T.verify()
        assert v.ok, (name, v.reason)
        assert verify(pr, sorted(T.tets)).ok
        assert T.tetrahedra == T.internal_edges + n - 3, name  # Euler
        assert T.internal_edges == internal_edges_from_tets(pr, T.tets), name
        assert_incidence_consistent(T)
    # placing with the same order twice is deterministic
    assert I.random_peeling(pr, np.random.default_rng(seed)).tets == results[f"rp{seed}"].tets


@settings(database=None, max_examples=25, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_pulling_count(pr, seed):
    n = pr.n
    deg = pr.hull.degree
    simplicial = all(len(p) == 3 for p in getattr(pr.hull, "polygons", ()))
    apexes = range(n) if n <= 14 else random.Random(seed).sample(range(n), 6) + [I.max_degree_vertex(pr)]
    for v in apexes:
        T = I.pulling(pr, v)
        assert T.tetrahedra == pulling_count(pr, v)
        if simplicial:
            assert T.tetrahedra == 2 * n - 4 - int(deg[v])
        assert all(v in t for t in T.tets)
        assert_valid(T)
    # the default apex has maximum degree
    assert int(deg[I.max_degree_vertex(pr)]) == int(deg.max())
    if simplicial:
        assert I.pulling(pr).tetrahedra == 2 * n - 4 - int(deg.max())
    order = I.pulling_order(pr)
    assert sorted(order) == list(range(n))
    assert [int(deg[v]) for v in order] == sorted((int(x) for x in deg), reverse=True)


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_ordered_peeling_is_placing_in_coordinate_order(pr, seed):
    """OP inserts by one coordinate (ties by the next ones): compare with an explicit sort."""
    P = pr.points
    for axis, desc in I.AXIS_ORDERS:
        k = "xyz".index(axis)
        sign = -1.0 if desc else 1.0
        order = sorted(range(pr.n), key=lambda i: (sign * P[i, k], sign * P[i, (k + 1) % 3], sign * P[i, (k + 2) % 3], i))
        assert I.ordered_peeling(pr, axis, desc).tets == I.placing(pr, order).tets, (axis, desc)
    rng = np.random.default_rng(seed)
    assert I.random_peeling(pr, rng).tets == I.placing(pr, np.random.default_rng(seed).permutation(pr.n)).tets
    with pytest.raises(InputError):
        I.ordered_peeling(pr, "w")


@settings(database=None, max_examples=15, **SLOW_OK)
@given(n=sizes, seed=seeds, data=st.data())
def test_beneath_beyond_names_a_point_that_is_not_a_vertex(n, seed, data):
    from mintet.hull import beneath_beyond

    P = sphere(n, seed)
    tets, facets = beneath_beyond(P, np.random.default_rng(seed).permutation(n))
    assert len(tets) >= n - 3 and len(facets) == 2 * n - 4
    i = data.draw(st.integers(0, n))
    Q = np.insert(P, i, P.mean(axis=0), axis=0)
    order = [j for j in range(n + 1) if j != i] + [i]  # the interior point comes last: it sees no facet
    with pytest.raises(InputError, match=rf"\b{i}\b"):
        beneath_beyond(Q, order)


ROTATABLE = ["cube", "octahedron", "cuboctahedron", "rhombic-dodecahedron", "icosahedron", "truncated-octahedron"]


@settings(database=None, max_examples=12, **SLOW_OK)
@given(name=st.sampled_from(ROTATABLE), seed=seeds)
def test_rotated_solids_are_exactly_handled(name, seed):
    """A rotated solid: its coplanar quadruples become nearly (not exactly) coplanar after rounding.

    Every corner stays a vertex, so prepare must accept it; which quadrilaterals stayed flat
    and which folded is decided by exact signs only, and every initializer and flip must verify.
    """
    from scipy.spatial.transform import Rotation

    R = Rotation.random(random_state=seed).as_matrix()
    P = generate(name) @ R.T + np.random.default_rng(seed).uniform(-3, 3, 3)
    pr = prepare(P)
    assert pr.n == len(P)
    for poly in pr.hull.polygons:  # facets are exactly flat and exactly supporting
        for q in range(pr.n):
            if q not in poly:
                assert frac_orient(P[poly[0]], P[poly[1]], P[poly[2]], P[q]) < 0
        for q in poly[3:]:
            assert frac_orient(P[poly[0]], P[poly[1]], P[poly[2]], P[q]) == 0
    Ts = [I.random_peeling(pr, np.random.default_rng(seed)), I.ordered_peeling(pr, *I.AXIS_ORDERS[seed % 6])]
    Ts += [I.pulling(pr, v) for v in range(0, pr.n, 3)]
    for T in Ts:
        assert_valid(T)
    T = Ts[0]
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(25):
        if F.mutate(T, s) is None:
            break
        assert_valid(T)
    assert_candidates_fresh(T)


@pytest.mark.parametrize("kind", KINDS)
def test_pulling_every_vertex_small(kind):
    for n in (5, 6, 7, 9, 12):
        pr = problem_of(kind, n, 3)
        assert len(pr.hull.facets) == 2 * n - 4
        assert int(pr.hull.degree.sum()) == 2 * (3 * n - 6)
        for v in range(n):
            T = I.pulling(pr, v)
            assert T.tetrahedra == 2 * n - 4 - int(pr.hull.degree[v])
            assert_valid(T)


def test_pulling_bad_apex():
    pr = problem_of("sphere", 10, 0)
    for v in (-1, 10):
        with pytest.raises(InputError):
            I.pulling(pr, v)


def test_bi_umbrella_structure():
    for k in (4, 7, 20):
        pr = problem_of("bi-umbrella", k + 2, 1)
        T = Tetrahedralization(pr, [(0, 1, 2 + i, 2 + (i + 1) % k) for i in range(k)])
        assert_valid(T)
        assert T.internal_edges == 1 and T.tetrahedra == k


def test_stacked_polytope_has_a_degree_three_vertex_to_pull():
    """Pulling from the last stacked vertex (degree 3) of a small stacked polytope removes it cleanly."""
    for n in (5, 6, 8):
        pr = problem_of("stacked", n, 0)
        assert int(pr.hull.degree.min()) == 3
        v = int(np.argmin(pr.hull.degree))
        assert I.pulling(pr, v).tetrahedra == 2 * n - 7


# ---------------------------------------------------------------------------
# flips
# ---------------------------------------------------------------------------


def _start(pr, how: int, seed: int) -> Tetrahedralization:
    if how == 0:
        return I.random_peeling(pr, np.random.default_rng(seed))
    if how == 1:
        return I.ordered_peeling(pr, *I.AXIS_ORDERS[seed % 6])
    return I.pulling(pr, seed % pr.n)


@settings(database=None, max_examples=35, **SLOW_OK)
@given(
    pr=problems(), seed=seeds, how=st.integers(0, 2),
    p32=st.sampled_from([0.0, 0.3, 0.5, 0.8, 1.0]), ranking=st.booleans(), steps=st.integers(1, 60),
)
def test_random_flips_keep_everything_consistent(pr, seed, how, p32, ranking, steps):
    T = _start(pr, how, seed)
    if pr.n > 80:
        steps = min(steps, 15)
    F.ensure_candidates(T)
    assert_candidates_fresh(T)
    s = stream(seed)
    for _ in range(steps):
        e0, t0 = T.internal_edges, T.tetrahedra
        kind_ = F.mutate(T, s, p32=p32, ranking=ranking)
        if kind_ is None:
            assert not T.c23 and not T.c32
            break
        step = expected_delta(kind_)
        assert T.internal_edges == e0 + step
        assert T.tetrahedra == t0 + step
        assert_candidates_fresh(T)
        assert_valid(T)
    assert_incidence_consistent(T)


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds, steps=st.integers(1, 40))
def test_explicit_flips_and_inverses(pr, seed, steps):
    n = pr.n
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    rnd = random.Random(seed)
    nn = n * n
    if n > 80:
        steps = min(steps, 10)
    for _ in range(steps):
        c23, c32 = sorted(T.c23.items), sorted(T.c32.items)
        if not c23 and not c32:
            break
        before = frozenset(T.tets)
        e0 = T.internal_edges
        if c23 and (not c32 or rnd.random() < 0.5):
            fc = rnd.choice(c23)
            assert F.legal23(T, fc)
            d, e = sorted(T.faces[fc])
            a, r = divmod(fc, nn)
            b, c = divmod(r, n)
            assert edge_code(n, d, e) not in T.links  # de is not an edge yet
            F.flip23(T, fc)
            assert T.internal_edges == e0 + 1
            assert {tuple(sorted(x)) for x in ((a, b, d, e), (b, c, d, e), (a, c, d, e))} <= T.tets
            assert tuple(sorted((a, b, c, d))) not in T.tets and tuple(sorted((a, b, c, e))) not in T.tets
            assert fc not in T.faces
            assert_candidates_fresh(T)
            assert_valid(T)
            ec = edge_code(n, d, e)
            assert ec in T.c32 and sorted(T.links[ec]) == [a, b, c]
            if rnd.random() < 0.5:  # undo: the 3-2 flip of the created edge restores the tet set
                F.flip32(T, ec)
                assert frozenset(T.tets) == before
                assert T.internal_edges == e0
                assert_candidates_fresh(T)
        else:
            ec = rnd.choice(c32)
            assert F.legal32(T, ec)
            d, e = divmod(ec, n)
            a, b, c = sorted(T.links[ec])
            F.flip32(T, ec)
            assert T.internal_edges == e0 - 1
            assert ec not in T.links
            assert {tuple(sorted(x)) for x in ((a, b, c, d), (a, b, c, e))} <= T.tets
            fc = face_code(n, a, b, c)
            assert sorted(T.faces[fc]) == [d, e] and fc in T.c23
            assert_candidates_fresh(T)
            assert_valid(T)
            if rnd.random() < 0.5:
                F.flip23(T, fc)
                assert frozenset(T.tets) == before
                assert_candidates_fresh(T)
    assert_incidence_consistent(T)
    assert_valid(T)


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_flip23_then_flip32_restores_exactly(pr, seed):
    n = pr.n
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(min(10, n)):  # walk a little first, so candidate orders are not canonical
        F.mutate(T, s)
    ref = Tetrahedralization(pr, T.tets)
    snap_faces = {k: sorted(v) for k, v in T.faces.items()}
    snap_links = {k: sorted(v) for k, v in T.links.items()}
    snap_deg, snap_c23, snap_c32 = list(T.degree), set(T.c23.items), set(T.c32.items)
    snap_zkey = getattr(T, "zkey", None)
    for fc in sorted(T.c23.items)[:5]:
        d, e = T.faces[fc]
        F.flip23(T, fc)
        F.flip32(T, edge_code(n, d, e))
        assert T.tets == ref.tets
        assert {k: sorted(v) for k, v in T.faces.items()} == snap_faces
        assert {k: sorted(v) for k, v in T.links.items()} == snap_links
        assert list(T.degree) == snap_deg
        assert getattr(T, "zkey", None) == snap_zkey
        assert set(T.c23.items) == snap_c23 and set(T.c32.items) == snap_c32
    for ec in sorted(T.c32.items)[:5]:
        a, b, c = sorted(T.links[ec])
        F.flip32(T, ec)
        F.flip23(T, face_code(n, a, b, c))
        assert T.tets == ref.tets
        assert set(T.c23.items) == snap_c23 and set(T.c32.items) == snap_c32
    assert_candidates_fresh(T)


@settings(database=None, max_examples=25, **SLOW_OK)
@given(pr=problems(), seed=seeds, early=st.booleans())
def test_copy_is_independent(pr, seed, early):
    T = I.random_peeling(pr, np.random.default_rng(seed))
    if not early:
        F.ensure_candidates(T)
    snap = snapshot(T)
    C = T.copy()
    assert snapshot(C) == snap
    assert C.tets is not T.tets and C.faces is not T.faces and C.links is not T.links and C.degree is not T.degree
    s = stream(seed)
    for _ in range(30):
        if F.mutate(C, s) is None:
            break
    assert snapshot(T) == snap  # the original is untouched
    assert_candidates_fresh(C)
    assert_valid(C)
    # and the other way round
    snapC = snapshot(C)
    F.ensure_candidates(T)
    for _ in range(10):
        if F.mutate(T, s) is None:
            break
    assert snapshot(C) == snapC
    assert_incidence_consistent(T)
    assert_incidence_consistent(C)
    assert_candidates_fresh(T)


def _score23(T, fc):
    return sum(T.degree[v] for v in T.faces[fc])


def _score32(T, ec):
    n = T.problem.n
    return T.degree[ec // n] + T.degree[ec % n]


@settings(database=None, max_examples=25, **SLOW_OK)
@given(pr=problems(), seed=seeds, warm=st.integers(0, 30))
def test_choose_ranked_extremes(pr, seed, warm):
    n = pr.n
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(warm):
        F.mutate(T, s)
    # the degree list is the degree in the current edge graph
    dref = [0] * n
    for ec in T.links:
        u, w = divmod(ec, n)
        dref[u] += 1
        dref[w] += 1
    assert list(T.degree) == dref
    # the same candidates in the opposite order: ties must be broken by key, not by history
    R = T.copy()
    R.c23 = IndexedSet(reversed(T.c23.items))
    R.c32 = IndexedSet(reversed(T.c32.items))
    if T.c23:
        scores = {fc: _score23(T, fc) for fc in T.c23.items}
        for k in range(6):
            fc = F.choose_ranked(T, "23", stream(seed + k))
            assert fc in scores and scores[fc] == max(scores.values())
            assert F.choose_ranked(R, "23", stream(seed + k)) == fc
    if T.c32:
        scores = {ec: _score32(T, ec) for ec in T.c32.items}
        for k in range(6):
            ec = F.choose_ranked(T, "32", stream(seed + k))
            assert ec in scores and scores[ec] == min(scores.values())
            assert F.choose_ranked(R, "32", stream(seed + k)) == ec


def test_choose_ranked_ties_are_uniform_and_order_free():
    """Find states with tied top scores; every tied candidate is reachable, whatever the set order."""
    ties_seen = 0
    for seed in range(40):
        pr = problem_of("sphere", 12 + seed % 7, seed % 3)
        T = I.random_peeling(pr, np.random.default_rng(seed))
        F.ensure_candidates(T)
        for kind, cands, score, pick in (("23", T.c23, _score23, max), ("32", T.c32, _score32, min)):
            if not cands:
                continue
            scores = {x: score(T, x) for x in cands.items}
            top = sorted(x for x in scores if scores[x] == pick(scores.values()))
            if len(top) < 2:
                continue
            ties_seen += 1
            R = T.copy()
            setattr(R, "c" + kind, IndexedSet(reversed(cands.items)))
            got = set()
            for k in range(60):
                x = F.choose_ranked(T, kind, stream(1000 + k))
                assert x == F.choose_ranked(R, kind, stream(1000 + k))
                got.add(x)
            assert got == set(top) or len(top) > 8
    assert ties_seen >= 5


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(solids=False), seed=seeds, steps=st.integers(1, 25))
def test_mutate_ranked_flips_the_ranked_candidate(pr, seed, steps):
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(steps):
        edges0 = edge_set(T)
        s23 = {fc: _score23(T, fc) for fc in T.c23.items}
        s32 = {ec: _score32(T, ec) for ec in T.c32.items}
        faces0 = dict(T.faces)
        kind_ = F.mutate(T, s, p32=0.5, ranking=True)
        if kind_ is None:
            break
        if kind_ == "23":
            (de,) = edge_set(T) - edges0
            flipped = [fc for fc in s23 if fc not in T.faces and edge_code(pr.n, *faces0[fc]) == de]
            assert len(flipped) == 1 and s23[flipped[0]] == max(s23.values())
        else:
            (de,) = edges0 - edge_set(T)
            assert s32[de] == min(s32.values())


@settings(database=None, max_examples=15, **SLOW_OK)
@given(pr=problems(solids=False), seed=seeds)
def test_mutate_obeys_p32(pr, seed):
    """p32 = 1 flips 3-2 whenever one is legal, p32 = 0 flips 2-3 whenever one is legal."""
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    s = stream(seed)
    for p32, want, other in ((1.0, "32", "23"), (0.0, "23", "32")) * 3:
        for _ in range(8):
            has = {"23": bool(T.c23), "32": bool(T.c32)}
            k = F.mutate(T, s, p32=p32)
            if has[want]:
                assert k == want
            elif has[other]:
                assert k == other
            else:
                assert k is None


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_refresh_tets_after_manual_flip(pr, seed):
    """A flip done by add_tet/remove_tet plus refresh_tets leaves the candidate sets exact."""
    n = pr.n
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    rnd = random.Random(seed)
    for _ in range(min(10, 2 * n)):
        if not T.c23:
            break
        fc = rnd.choice(sorted(T.c23.items))
        d, e = T.faces[fc]
        a, r = divmod(fc, n * n)
        b, c = divmod(r, n)
        old = [tuple(sorted((a, b, c, d))), tuple(sorted((a, b, c, e)))]
        new = [tuple(sorted(x)) for x in ((a, b, d, e), (b, c, d, e), (a, c, d, e))]
        for t in new:
            T.add_tet(t)
        for t in old:
            T.remove_tet(t)
        F.refresh_tets(T, old + new)
        assert_candidates_fresh(T)
        assert_incidence_consistent(T)
    assert_valid(T)


def test_bipyramid_flips_back_and_forth():
    """n = 5 bipyramid: 2 tets (one 2-3 candidate) <-> 3 tets (one 3-2 candidate)."""
    pr = problem_of("bi-umbrella", 5, 0)
    T = I.random_peeling(pr, np.random.default_rng(0))
    F.ensure_candidates(T)
    s = stream(0)
    seen = set()
    for _ in range(6):
        seen.add(frozenset(T.tets))
        assert len(T.c23) + len(T.c32) == 1
        assert F.mutate(T, s) is not None
        assert_valid(T)
    assert len(seen) == 2
    assert sorted(len(t) for t in seen) == [2, 3]


# ---------------------------------------------------------------------------
# verify rejects broken inputs
# ---------------------------------------------------------------------------


def _rejected(pr, tets) -> str:
    v = verify(pr, tets)
    assert not v.ok and not bool(v)
    assert isinstance(v.reason, str) and v.reason
    return v.reason


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds, data=st.data())
def test_verify_rejects_gap_and_duplicate(pr, seed, data):
    T = _start(pr, data.draw(st.integers(0, 2)), seed)
    tets = sorted(T.tets)
    i = data.draw(st.integers(0, len(tets) - 1))
    assert verify(pr, tets).ok
    _rejected(pr, tets[:i] + tets[i + 1 :])  # a gap
    _rejected(pr, tets + [tets[i]])  # a duplicate
    perm = list(tets[i])
    data.draw(st.randoms(use_true_random=False)).shuffle(perm)
    _rejected(pr, tets + [tuple(perm)])  # a duplicate written in another vertex order
    if len(tets) > 1:
        j = data.draw(st.integers(0, len(tets) - 1))
        assume(i != j)
        # replace one tet by another: duplicated tet j, and a gap where tet i was
        _rejected(pr, tets[:i] + [tets[j]] + tets[i + 1 :])


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds, data=st.data())
def test_verify_rejects_overlaps(pr, seed, data):
    n = pr.n
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    cands = sorted(T.c23.items)
    assume(cands)
    fc = data.draw(st.sampled_from(cands))
    d, e = T.faces[fc]
    a, r = divmod(fc, n * n)
    b, c = divmod(r, n)
    two = [tuple(sorted(x)) for x in ((a, b, c, d), (a, b, c, e))]
    three = [tuple(sorted(x)) for x in ((a, b, d, e), (b, c, d, e), (a, c, d, e))]
    base = sorted(T.tets)
    rest = [t for t in base if t not in two]
    assert verify(pr, rest + three).ok  # the flip itself is fine
    _rejected(pr, rest + two + three)  # both configurations of the flip: covered twice
    for t in three:  # one extra tet overlapping the 2-configuration
        _rejected(pr, base + [t])
    # the 3-configuration with one of the 2-configuration's tets: overlap and a gap
    _rejected(pr, rest + three[:2] + two[:1])
    # two tetrahedralizations of the whole hull at once
    other = sorted(I.pulling(pr).tets)
    if set(other) != set(base):
        _rejected(pr, base + [t for t in other if t not in T.tets])


def _octahedron(scale=(1.0, 1.0, 1.0, 1.0, 1.0, 1.0)):
    r1, r2, r3, r4, h1, h2 = scale
    # 0..3: the square (coplanar, z = 0, not a facet), 4/5: apexes
    return np.array([[r1, 0, 0], [0, r2, 0], [-r3, 0, 0], [0, -r4, 0], [0, 0, h1], [0, 0, -h2]], dtype=float)


@settings(database=None, max_examples=25, deadline=None)
@given(scale=st.tuples(*[st.integers(1, 50).map(float)] * 6))
def test_verify_rejects_flat_tet(scale):
    pr = prepare(_octahedron(scale))  # four coplanar points, but not on a facet: accepted
    good = [(0, 1, 2, 4), (0, 2, 3, 4), (0, 1, 2, 5), (0, 2, 3, 5)]
    assert verify(pr, good).ok
    assert verify(pr, [(0, 1, 3, 4), (1, 2, 3, 4), (0, 1, 3, 5), (1, 2, 3, 5)]).ok
    flat = (0, 1, 2, 3)
    reason = _rejected(pr, good + [flat])
    assert "degenerate" in reason or "coplanar" in reason
    _rejected(pr, [flat] + good[1:])  # a flat tet in place of a real one
    # the axis tetrahedralization (4 tets around edge 4-5) is valid too; a flat tet added to it is not
    axis = [(0, 1, 4, 5), (1, 2, 4, 5), (2, 3, 4, 5), (0, 3, 4, 5)]
    assert verify(pr, axis).ok
    _rejected(pr, axis + [flat])
    # repeated index
    assert "repeat" in _rejected(pr, good[:-1] + [(0, 0, 3, 5)])
    # initializers on this set (a non-facet coplanar quadruple) still verify, and flips never go flat
    s = stream(0)
    for T in (I.pulling(pr, 4), I.pulling(pr, 0), I.random_peeling(pr, np.random.default_rng(1)), I.ordered_peeling(pr)):
        assert_valid(T)
        F.ensure_candidates(T)
        for _ in range(10):
            if F.mutate(T, s) is None:
                break
            assert_valid(T)
            assert_candidates_fresh(T)


def test_verify_rejects_index_and_shape_errors():
    pr = problem_of("sphere", 12, 0)
    tets = sorted(I.pulling(pr).tets)
    n = pr.n
    assert verify(pr, tets).ok
    assert verify(pr, np.array(tets)).ok
    assert verify(pr, np.array(tets, dtype=np.int32)).ok
    assert verify(pr, [list(t) for t in reversed(tets)]).ok  # order does not matter
    assert verify(pr, [t[::-1] for t in tets]).ok  # nor the vertex order within a tet
    for bad in (n, n + 5, -1):
        broken = [list(t) for t in tets]
        broken[3][2] = bad
        assert "index" in _rejected(pr, broken)
    _rejected(pr, [])
    _rejected(pr, np.zeros((0, 4), dtype=np.int64))
    assert "shape" in _rejected(pr, [t[:3] for t in tets])
    assert "shape" in _rejected(pr, list(tets[0]))
    assert "shape" in _rejected(pr, [[list(t)] for t in tets])
    assert "shape" in _rejected(pr, [list(t) + [0] for t in tets])


def test_verify_rejects_ragged_and_non_integer_tets():
    pr = problem_of("sphere", 12, 0)
    tets = [list(t) for t in sorted(I.pulling(pr).tets)]
    ragged = tets[:-1] + [tets[-1][:3]]
    _rejected(pr, ragged)
    _rejected(pr, np.array(tets, dtype=float) + 0.25)  # fractional indices must not be truncated
    _rejected(pr, [[str(v) for v in t] for t in tets])
    _rejected(pr, np.ones((len(tets), 4), dtype=bool))
    v = verify(pr, np.array(tets, dtype=float))  # integral floats: either answer, but a Verdict, no crash
    assert isinstance(v.ok, bool)


def test_verify_survives_non_sequences():
    """verify promises a Verdict for any input; a missing tets list must not crash it."""
    pr = problem_of("sphere", 12, 0)
    for bad in (None, 5, 2.5):
        try:
            v = verify(pr, bad)
        except (TypeError, ValueError) as exc:
            pytest.fail(f"verify({bad!r}) raised {type(exc).__name__}: {exc}")
        assert not v.ok and v.reason


def test_verify_rejects_tets_of_another_point_set():
    pr = problem_of("sphere", 30, 0)
    other = problem_of("sphere", 30, 1)
    T = I.random_peeling(other, np.random.default_rng(0))
    assert T.verify().ok
    _rejected(pr, sorted(T.tets))


# ---------------------------------------------------------------------------
# bad input to prepare
# ---------------------------------------------------------------------------


def _raises_input_error(points) -> str:
    with pytest.raises(InputError) as info:
        prepare(points)
    assert type(info.value) is InputError
    msg = str(info.value)
    assert msg and "\n" not in msg
    return msg


@settings(database=None, max_examples=20, deadline=None)
@given(m=st.integers(0, 3), seed=seeds)
def test_prepare_too_few_points(m, seed):
    _raises_input_error(np.random.default_rng(seed).normal(size=(m, 3)))


@settings(database=None, max_examples=20, deadline=None)
@given(n=st.integers(5, 60), seed=seeds, data=st.data())
def test_prepare_nan_inf_duplicates(n, seed, data):
    P = sphere(n, seed)
    i = data.draw(st.integers(0, n - 1))
    j = data.draw(st.integers(0, n - 1))
    for bad in (np.nan, np.inf, -np.inf):
        Q = P.copy()
        Q[i, j % 3] = bad
        msg = _raises_input_error(Q)
        assert re.search(rf"\b{i}\b", msg), msg
    assume(i != j)
    Q = P.copy()
    Q[j] = Q[i]
    msg = _raises_input_error(Q)
    assert re.search(rf"\b{min(i, j)}\b", msg) and re.search(rf"\b{max(i, j)}\b", msg), msg


@settings(database=None, max_examples=20, deadline=None)
@given(n=st.integers(4, 40), seed=seeds, line=st.booleans())
def test_prepare_all_coplanar(n, seed, line):
    rng = np.random.default_rng(seed)
    xy = rng.integers(-1000, 1000, size=(n, 2)).astype(float)
    if line:
        xy[:, 1] = 3 * xy[:, 0]
    P = np.column_stack([xy, 2 * xy[:, 0] - 5 * xy[:, 1] + 7])  # exactly on a plane
    assume(len({tuple(p) for p in P.tolist()}) == n)
    msg = _raises_input_error(P)
    assert ("collinear" if line else "coplanar") in msg


@settings(database=None, max_examples=20, **SLOW_OK)
@given(n=sizes, seed=seeds, data=st.data())
def test_prepare_point_strictly_inside(n, seed, data):
    P = sphere(n, seed)
    i = data.draw(st.integers(0, n))
    w = data.draw(st.floats(0.05, 1.0))
    # the centroid of the vertices is interior; so is any mix of it (weight w > 0) with hull points
    inside = w * P.mean(axis=0) + (1 - w) * P[: min(n, 4)].mean(axis=0)
    Q = np.insert(P, i, inside, axis=0)
    msg = _raises_input_error(Q)
    assert re.search(rf"\b{i}\b", msg), msg


@settings(database=None, max_examples=20, deadline=None)
@given(
    verts=st.lists(st.tuples(*[st.integers(-20, 20).map(lambda x: 6.0 * x)] * 3), min_size=4, max_size=4, unique=True),
    which=st.integers(0, 3),
    pos=st.integers(0, 4),
    edge=st.booleans(),
)
def test_prepare_point_on_hull_facet(verts, which, pos, edge):
    T = np.array(verts)
    assume(orient3d(*T) != 0)
    a, b, c = [T[k] for k in range(4) if k != which]
    p = (a + b) / 2 if edge else (a + b + c) / 3  # exact: coordinates are multiples of 6
    P = np.insert(T, pos, p, axis=0)
    assert frac_orient(a, b, c, p) == 0
    msg = _raises_input_error(P)
    assert re.search(rf"\b{pos}\b", msg), msg


def test_prepare_point_on_facet_of_a_larger_set():
    """A facet centroid of a sphere polytope, exactly on the facet plane: rejected by index."""
    pr = problem_of("sphere", 30, 2)
    P = np.round(pr.points * 2**20) * 3  # exactly representable, centroids too
    pr2 = prepare(P)
    f = pr2.hull.facets[0]
    p = P[f].sum(axis=0) / 3
    assert frac_orient(*P[f], p) == 0
    msg = _raises_input_error(np.vstack([P, p]))
    assert re.search(r"\b30\b", msg), msg
    e = (P[f[0]] + P[f[1]]) / 2  # the midpoint of a hull edge
    msg = _raises_input_error(np.vstack([P[:7], e[None, :], P[7:]]))
    assert re.search(r"\b7\b", msg), msg


@pytest.mark.parametrize("shift", [(0.0, 0.0, 0.0), (0.5, -3.0, 7.25)])
@pytest.mark.parametrize("size", [1.0, 2.0**-10, 3.0])
def test_prepare_cube(shift, size):
    """The brief asked for "cube -> InputError: not supported"; polygonal facets are supported now.

    So the cube must be accepted with its six square facets, every initializer must
    verify on it, and a point in the middle of one of its faces must be rejected by index.
    """
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float) * size + shift
    pr = prepare(cube)
    assert sorted(len(p) for p in pr.hull.polygons) == [4] * 6
    five = [(0, 1, 2, 4), (1, 2, 3, 7), (1, 4, 5, 7), (2, 4, 6, 7), (1, 2, 4, 7)]  # corner cuts + middle
    assert verify(pr, five).ok
    assert Tetrahedralization(pr, five).internal_edges == 0
    for T in [I.pulling(pr, v) for v in range(8)] + [I.random_peeling(pr, np.random.default_rng(k)) for k in range(4)]:
        assert_valid(T)
    face_centre = cube[[0, 1, 2, 3]].mean(axis=0)  # x = 0 face
    assert re.search(r"\b8\b", _raises_input_error(np.vstack([cube, face_centre])))
    pyramid = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.5, 0.5, 1.0]]) * size + shift
    assert sorted(len(p) for p in prepare(pyramid).hull.polygons) == [3, 3, 3, 3, 4]


def test_prepare_accepts_the_generators():
    for kind in KINDS:
        for n in (5, 6, 17, 64):
            pr = problem_of(kind, n, 0)
            assert pr.n == n
            assert len(pr.hull.facets) == 2 * n - 4
            assert len(pr.hull.edge_codes) == 3 * n - 6


def test_prepare_is_idempotent_and_type_checked():
    pr = problem_of("sphere", 10, 0)
    assert prepare(pr) is pr
    for bad in ("points", [[1, 2], [3, 4], [5, 6], [7, 8]], [[1, 2, "x"]] * 4, np.zeros((5, 3, 1))):
        _raises_input_error(bad)
