"""Exact orientation and crossing signs: the Python predicates and the compiled core, against Fractions."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cases import (
    frac_crosses,
    frac_orient,
    linalg_sign,
    naive_sign,
    nearly_coplanar_cases,
    problem_of,
    seeds,
    ulp_shift,
)
from mintet import _core
from mintet.predicates import (
    SignCache,
    has_coplanar_quadruple,
    orient3d,
    orient3d_exact,
    orient3d_signs,
    plane_signs,
)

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


def test_naive_float_sign_is_wrong_where_orient3d_is_exact():
    wrong_naive = wrong_linalg = opposite = 0
    for a, b, c, d in nearly_coplanar_cases(12345, 400):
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
# the compiled core's signs
# ---------------------------------------------------------------------------


def test_core_orient_is_exact_where_the_float_sign_is_wrong():
    exact_needed = 0
    for a, b, c, d in nearly_coplanar_cases(12345, 300):
        ex = frac_orient(a, b, c, d)
        assert _core.orient_exact(a, b, c, d) == ex
        f = _core.orient_filtered(a, b, c, d)
        assert f in (0, ex)  # the filter is silent or right, never wrong
        exact_needed += f == 0
        P = np.array([a, b, c, d], dtype=float)
        cp = _core.Problem(P, [], [], [], False)
        assert cp.orient(0, 1, 2, 3) == ex and cp.orient(1, 0, 2, 3) == -ex and cp.orient(3, 2, 1, 0) == ex
    assert exact_needed > 100  # these cases do reach the exact fallback


def test_core_orient_explicit_example_goes_through_the_fallback():
    """d is two ulps off plane abc: the textbook float determinant says -1, the exact sign is +1."""
    a, b, c = (0.1, 0.2, 0.3), (1.7, -0.4, 2.9), (-3.3, 5.1, 0.7)
    d = tuple(float.fromhex(h) for h in ("-0x1.e666666666667p-1", "0x1.1ccccccccccccp+1", "0x1.428f5c28f5c27p+0"))
    assert _core.orient_filtered(a, b, c, d) == 0
    cp = _core.Problem(np.array([a, b, c, d]), [], [], [], False)
    assert cp.exact_calls == 0
    assert cp.orient(0, 1, 2, 3) == 1 == frac_orient(a, b, c, d)
    assert cp.exact_calls == 1
    assert cp.orient(2, 1, 0, 3) == -1 and cp.exact_calls == 1  # memoised by sorted quadruple


def _float_orient(a, b, c, d) -> int:
    """The sign the core's float determinant (orient_det, Shewchuk's expression) gives, no error bound."""
    (ax, ay, az), (bx, by, bz), (cx, cy, cz), (dx, dy, dz) = ([float(v) for v in p] for p in (a, b, c, d))
    adx, ady, adz, bdx, bdy, bdz = ax - dx, ay - dy, az - dz, bx - dx, by - dy, bz - dz
    cdx, cdy, cdz = cx - dx, cy - dy, cz - dz
    det = adx * (bdy * cdz - bdz * cdy) + bdx * (cdy * adz - cdz * ady) + cdx * (ady * bdz - adz * bdy)
    return (det < 0) - (det > 0)  # det[a-d, b-d, c-d] = -det[b-a, c-a, d-a]


def test_core_orient_is_exact_when_the_static_filter_under_or_overflows():
    """Extents so small (2^-290) or a box so large (a corner at 1e120) that the set's static bound
    is 0: the core must then fall back to the per-quadruple filter and exact arithmetic."""
    far = np.array([[1e120, 1e120, 1e120]])
    wrong = {"tiny": 0, "huge": 0}
    for a, b, c, d in nearly_coplanar_cases(777, 200):
        quad = np.array([a, b, c, d], dtype=float)
        tiny = np.ldexp(quad, -290)  # a power of two: the exact and the float signs do not change
        for kind, P in (("tiny", tiny), ("huge", np.vstack([quad, far]))):
            ex = orient3d_exact(*(tuple(map(float, p)) for p in P[:4]))
            wrong[kind] += _float_orient(*P[:4]) == -ex != 0
            cp = _core.Problem(np.ascontiguousarray(P), [], [], [], False)
            assert cp.orient(0, 1, 2, 3) == ex and cp.orient(1, 0, 2, 3) == -ex
    assert min(wrong.values()) >= 5, wrong  # cases where accepting the float sign would be wrong


@settings(database=None, max_examples=200, deadline=None)
@given(
    st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=12, max_size=12),
    st.integers(-1000, 1000),
)
def test_core_orient_exact_any_magnitudes(xs, k):
    with np.errstate(over="ignore"):
        scaled = [float(np.ldexp(x, k)) for x in xs]
    xs = [y if np.isfinite(y) else x for x, y in zip(xs, scaled)]
    pts = [tuple(xs[i : i + 3]) for i in range(0, 12, 3)]
    assert _core.orient_exact(*pts) == frac_orient(*pts)


@pytest.mark.parametrize("axes", [(0, 0, 0), (-30, 0, 30), (30, -30, 0), (0, 30, -30)])
def test_the_array_filters_are_exact_where_the_float_plane_test_is_wrong(axes):
    """plane_signs' BLAS filter and orient3d_signs against Fractions on points a few ulps off the planes
    of triangles (each case's d against its plane abc, and every other case's point besides).  The
    axes scaled by different powers of two keep every sign and make the rounding errors of the
    coordinates differ by 2^60, so an error bound built from the wrong products fails somewhere."""
    cases = list(nearly_coplanar_cases(4242, 120))
    P = np.ldexp(np.array([p for case in cases for p in case]), np.array(axes))
    tris = np.arange(len(P)).reshape(-1, 4)[:, :3]
    idx = np.arange(3, len(P), 4)  # the d of every case
    got = plane_signs(P, tris, idx)
    want = np.array([[frac_orient(*P[t], P[j]) for j in idx] for t in tris])
    assert np.array_equal(got, want)
    own = np.array([frac_orient(*P[t], P[t[2] + 1]) for t in tris])
    naive = np.array([naive_sign(*P[t], P[t[2] + 1]) for t in tris])
    assert (naive != own).sum() > 10  # the plain float test is wrong there: the filter must notice
    assert np.array_equal(plane_signs(P, tris[:2]), [[frac_orient(*P[t], p) for p in P] for t in tris[:2]])
    quads = np.column_stack([tris, tris[:, 2] + 1])
    assert np.array_equal(orient3d_signs(P, quads), own)


@pytest.mark.parametrize("k", [-1000, 1000, 1021])
def test_the_array_filters_hand_overflowed_entries_to_exact_arithmetic(k):
    """plane_signs' BLAS filter and orient3d_signs at 2**k: the unscaled signs (scaling by a power of two
    keeps them), no warning.  Near 2**1021 the products overflow to inf and their differences to NaN."""
    import warnings

    rng = np.random.default_rng(5)
    P = rng.normal(size=(12, 3))
    P[8:] = P[:4] + P[4:8]  # affine combinations: some planes through exact points, zero signs
    tris = np.array(list(itertools.combinations(range(12), 3))[:60])
    quads = np.column_stack([tris, np.arange(60) % 12])
    Q = np.ldexp(P, k)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.array_equal(plane_signs(Q, tris), plane_signs(P, tris))
        assert np.array_equal(orient3d_signs(Q, quads), orient3d_signs(P, quads))


def test_core_orient_coplanar_and_repeated():
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=float)
    cp = _core.Problem(P, [], [], [], False)
    assert cp.orient(0, 1, 2, 3) == 0
    assert cp.orient(0, 1, 2, 2) == 0
    assert cp.orient(0, 1, 2, 4) == frac_orient(P[0], P[1], P[2], P[4]) != 0


@pytest.mark.parametrize("kind,n", [("sphere", 12), ("stacked", 20), ("cube", None), ("prism", 8), ("icosahedron", None)])
def test_the_coplanar_scans_agree(kind, n):
    """The compiled scan, the pure-Python one (:func:`has_coplanar_quadruple`) and all signs at once agree."""
    pr = problem_of(kind, n, 1)
    quads = np.array(list(itertools.combinations(range(pr.n), 4)))
    want = bool((orient3d_signs(pr.points, quads) == 0).any())
    assert has_coplanar_quadruple(pr.points) == want
    assert has_coplanar_quadruple(pr.points, chunk=7) == want  # the chunks' seams
    assert _core.Problem(pr.points, [], [], [], False).has_coplanar_quadruple() == want
    assert pr.degenerate == (pr.hull.degenerate or want)
