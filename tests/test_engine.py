"""Property tests of the geometric engine: predicates, hull/prepare, initializers, flips, verify.

Every property here is checked against an independent reference (Fractions,
a from-scratch rebuild, a from-scratch candidate recomputation, the exact
certificate), so a wrong sign, a stale incidence entry or a missed candidate
makes a test fail.  Sizes range over 5..200 points, biased towards small ones.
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
from mintet.points import bi_umbrella, sphere, stacked
from mintet.predicates import SignCache, orient3d, orient3d_exact, orient3d_signs
from mintet.problem import prepare
from mintet.rngs import Stream
from mintet.tetra import Tetrahedralization, verify

SLOW_OK = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

# ---------------------------------------------------------------------------
# helpers and strategies
# ---------------------------------------------------------------------------

KINDS = ("sphere", "stacked", "bi-umbrella")


def _points(kind: str, n: int, seed: int) -> np.ndarray:
    if kind == "sphere":
        return sphere(n, seed)
    if kind == "stacked":
        return stacked(n, seed)
    return bi_umbrella(n - 2, seed)  # n = k + 2 points


@functools.lru_cache(maxsize=256)
def problem_of(kind: str, n: int, seed: int):
    return prepare(_points(kind, n, seed))


# n in 5..200, most examples small: 5 + 195 u^3 for u uniform in [0, 1].
sizes = st.integers(0, 1000).map(lambda u: 5 + (195 * u**3) // 10**9)
small_sizes = st.integers(5, 14)
kinds = st.sampled_from(KINDS)
seeds = st.integers(0, 2**16)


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
    for inc, ref in ((T.c23, c23), (T.c32, c32)):
        assert len(inc.items) == len(set(inc.items)), "duplicate entries in a candidate set"
        assert set(inc.items) == ref
        assert {x: i for i, x in enumerate(inc.items)} == inc.pos


def assert_valid(T: Tetrahedralization) -> None:
    v = T.verify()
    assert v.ok, v.reason
    assert T.tetrahedra == T.internal_edges + T.n - 3


def snapshot(T: Tetrahedralization):
    return (
        set(T.tets),
        dict(T.faces),
        dict(T.links),
        list(T.degree),
        None if T.c23 is None else list(T.c23.items),
        None if T.c32 is None else list(T.c32.items),
    )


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


@settings(max_examples=300, deadline=None)
@given(a=vec, b=vec, c=vec, d=vec)
def test_orient3d_matches_exact_random(a, b, c, d):
    s = orient3d(a, b, c, d)
    assert s == orient3d_exact(a, b, c, d) == frac_orient(a, b, c, d)


@settings(max_examples=300, deadline=None)
@given(
    a=vec, b=vec, c=vec,
    s=st.floats(-2, 2), t=st.floats(-2, 2),
    ulps=st.tuples(*[st.integers(-3, 3)] * 3),
    on_line=st.booleans(),
    scale=st.integers(-60, 60),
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
@settings(max_examples=60, deadline=None)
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


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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


@settings(max_examples=200, deadline=None)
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


@settings(max_examples=60, deadline=None)
@given(pts=st.lists(st.one_of(vec, gvec), min_size=6, max_size=6), quad=st.permutations(range(6)))
def test_signcache_orient_all_permutations(pts, quad):
    P = np.array(pts, dtype=float)
    cache = SignCache(P)
    q = quad[:4]
    base = orient3d(*(P[i] for i in q))
    for perm in itertools.permutations(range(4)):
        r = [q[k] for k in perm]
        s = cache.orient(*r)
        assert s == orient3d(*(P[i] for i in r))
        assert s == _parity(perm) * base
        assert cache.orient(*r) == s  # memoised answer is the same
    # repeated indices are flat
    assert cache.orient(q[0], q[0], q[1], q[2]) == 0


@settings(max_examples=250, deadline=None)
@given(pts=st.lists(st.one_of(gvec, gvec, vec), min_size=5, max_size=5, unique=True))
def test_signcache_crosses_matches_fraction_bruteforce(pts):
    P = np.array(pts, dtype=float)
    cache = SignCache(P)
    # relabel so that abc = 0, 1, 2 is sorted; d, e = 3, 4
    want = frac_crosses(*pts)
    assert cache.crosses(0, 1, 2, 3, 4) == want
    assert cache.crosses(0, 1, 2, 4, 3) == want  # memo is symmetric in d, e
    assert SignCache(P).crosses(0, 1, 2, 4, 3) == want  # and so is the computation
    # the partial tests agree under their stated preconditions
    A, B, C, D, E = pts
    if frac_orient(A, B, C, D) * frac_orient(A, B, C, E) < 0:
        assert SignCache(P).crosses_face(0, 1, 2, 3, 4) == want
    line_inside = all(
        s == frac_orient(D, E, A, B) != 0 for s in (frac_orient(D, E, B, C), frac_orient(D, E, C, A))
    )
    if line_inside:
        assert SignCache(P).crosses_link(0, 1, 2, 3, 4) == want


@settings(max_examples=80, deadline=None)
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
    pts = [A, B, C, D, E]
    assume(len({tuple(p) for p in pts}) == 5)
    cache = SignCache(np.array(pts))
    assert cache.crosses(0, 1, 2, 3, 4) == frac_crosses(*pts)


# ---------------------------------------------------------------------------
# initializers
# ---------------------------------------------------------------------------


@settings(max_examples=30, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds)
def test_initializers_verify(kind, n, seed):
    pr = problem_of(kind, n, seed % 8)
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
        assert T.tetrahedra == T.internal_edges + n - 3, name
        assert T.internal_edges == internal_edges_from_tets(pr, T.tets), name
        assert T.internal_edges >= 0
    # placing with the same order twice is deterministic
    assert I.random_peeling(pr, np.random.default_rng(seed)).tets == results[f"rp{seed}"].tets


@settings(max_examples=25, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds)
def test_pulling_count(kind, n, seed):
    pr = problem_of(kind, n, seed % 8)
    deg = pr.hull.degree
    apexes = range(n) if n <= 14 else random.Random(seed).sample(range(n), 6) + [I.max_degree_vertex(pr)]
    for v in apexes:
        T = I.pulling(pr, v)
        assert T.tetrahedra == 2 * n - 4 - int(deg[v])
        assert all(v in t for t in T.tets)
        assert_valid(T)
    # the default apex has maximum degree, so the default pulling is the best one
    assert I.pulling(pr).tetrahedra == 2 * n - 4 - int(deg.max())
    order = I.pulling_order(pr)
    assert sorted(order) == list(range(n))
    assert [int(deg[v]) for v in order] == sorted((int(x) for x in deg), reverse=True)


@pytest.mark.parametrize("kind", KINDS)
def test_pulling_every_vertex_small(kind):
    for n in (5, 6, 7, 9, 12):
        pr = problem_of(kind, n, 3)
        assert pr.hull.degree.sum() == 2 * len(pr.hull.edge_codes) == 2 * (3 * n - 6)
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


# ---------------------------------------------------------------------------
# flips
# ---------------------------------------------------------------------------


def _start(pr, how: int, seed: int) -> Tetrahedralization:
    if how == 0:
        return I.random_peeling(pr, np.random.default_rng(seed))
    if how == 1:
        return I.ordered_peeling(pr, *I.AXIS_ORDERS[seed % 6])
    return I.pulling(pr, seed % pr.n)


@settings(max_examples=30, **SLOW_OK)
@given(
    kind=kinds, n=sizes, seed=seeds, how=st.integers(0, 2),
    p32=st.sampled_from([0.0, 0.3, 0.5, 0.8, 1.0]), ranking=st.booleans(), steps=st.integers(1, 60),
)
def test_random_flips_keep_everything_consistent(kind, n, seed, how, p32, ranking, steps):
    pr = problem_of(kind, n, seed % 8)
    T = _start(pr, how, seed)
    if n > 80:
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
        assert kind_ in ("23", "32")
        step = 1 if kind_ == "23" else -1
        assert T.internal_edges == e0 + step
        assert T.tetrahedra == t0 + step
        assert_candidates_fresh(T)
        assert_valid(T)
    assert_incidence_consistent(T)


@settings(max_examples=30, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds, steps=st.integers(1, 40))
def test_explicit_flips_and_inverses(kind, n, seed, steps):
    pr = problem_of(kind, n, seed % 8)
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


@settings(max_examples=30, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds)
def test_flip23_then_flip32_restores_exactly(kind, n, seed):
    pr = problem_of(kind, n, seed % 8)
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(min(10, n)):  # walk a little first, so candidate orders are not canonical
        F.mutate(T, s)
    ref = Tetrahedralization(pr, T.tets)
    snap_faces = {k: sorted(v) for k, v in T.faces.items()}
    snap_links = {k: sorted(v) for k, v in T.links.items()}
    snap_deg, snap_c23, snap_c32 = list(T.degree), set(T.c23.items), set(T.c32.items)
    for fc in sorted(T.c23.items)[:5]:
        d, e = T.faces[fc]
        F.flip23(T, fc)
        F.flip32(T, edge_code(n, d, e))
        assert T.tets == ref.tets
        assert {k: sorted(v) for k, v in T.faces.items()} == snap_faces
        assert {k: sorted(v) for k, v in T.links.items()} == snap_links
        assert list(T.degree) == snap_deg
        assert set(T.c23.items) == snap_c23 and set(T.c32.items) == snap_c32
    for ec in sorted(T.c32.items)[:5]:
        a, b, c = sorted(T.links[ec])
        F.flip32(T, ec)
        F.flip23(T, face_code(n, a, b, c))
        assert T.tets == ref.tets
        assert set(T.c23.items) == snap_c23 and set(T.c32.items) == snap_c32


@settings(max_examples=25, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds, early=st.booleans())
def test_copy_is_independent(kind, n, seed, early):
    pr = problem_of(kind, n, seed % 8)
    T = I.random_peeling(pr, np.random.default_rng(seed))
    if not early:
        F.ensure_candidates(T)
    snap = snapshot(T)
    C = T.copy()
    assert snapshot(C) == snap
    s = stream(seed)
    flips = 0
    for _ in range(30):
        if F.mutate(C, s) is None:
            break
        flips += 1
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


@settings(max_examples=25, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds, warm=st.integers(0, 30))
def test_choose_ranked_extremes(kind, n, seed, warm):
    pr = problem_of(kind, n, seed % 8)
    T = I.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(warm):
        F.mutate(T, s)
    deg = T.degree
    # the degree list is the degree in the current edge graph
    dref = [0] * n
    for ec in T.links:
        u, w = divmod(ec, n)
        dref[u] += 1
        dref[w] += 1
    assert list(deg) == dref
    fresh = Tetrahedralization(pr, T.tets)
    F.ensure_candidates(fresh)  # same candidates, canonical (different) order
    if T.c23:
        scores = {fc: sum(deg[v] for v in T.faces[fc]) for fc in T.c23.items}
        for k in range(5):
            fc = F.choose_ranked(T, "23", stream(seed + k))
            assert fc in scores and scores[fc] == max(scores.values())
            assert F.choose_ranked(fresh, "23", stream(seed + k)) == fc  # ties broken by key, not history
    if T.c32:
        scores = {ec: deg[ec // n] + deg[ec % n] for ec in T.c32.items}
        for k in range(5):
            ec = F.choose_ranked(T, "32", stream(seed + k))
            assert ec in scores and scores[ec] == min(scores.values())
            assert F.choose_ranked(fresh, "32", stream(seed + k)) == ec


@settings(max_examples=20, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds)
def test_refresh_tets_after_manual_flip(kind, n, seed):
    """A flip done by add_tet/remove_tet plus refresh_tets leaves the candidate sets exact."""
    pr = problem_of(kind, n, seed % 8)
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


# ---------------------------------------------------------------------------
# verify rejects broken inputs
# ---------------------------------------------------------------------------


def _rejected(pr, tets) -> str:
    v = verify(pr, tets)
    assert not v.ok and not bool(v)
    assert isinstance(v.reason, str) and v.reason
    return v.reason


@settings(max_examples=30, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds, data=st.data())
def test_verify_rejects_gap_and_duplicate(kind, n, seed, data):
    pr = problem_of(kind, n, seed % 8)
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


@settings(max_examples=30, **SLOW_OK)
@given(kind=kinds, n=sizes, seed=seeds, data=st.data())
def test_verify_rejects_overlaps(kind, n, seed, data):
    pr = problem_of(kind, n, seed % 8)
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


@settings(max_examples=25, deadline=None)
@given(scale=st.tuples(*[st.integers(1, 50).map(float)] * 6))
def test_verify_rejects_flat_tet(scale):
    pr = prepare(_octahedron(scale))  # four coplanar points, but not on a facet: accepted
    good = [(0, 1, 2, 4), (0, 2, 3, 4), (0, 1, 2, 5), (0, 2, 3, 5)]
    assert verify(pr, good).ok
    assert verify(pr, [(0, 1, 3, 4), (1, 2, 3, 4), (0, 1, 3, 5), (1, 2, 3, 5)]).ok
    flat = (0, 1, 2, 3)
    reason = _rejected(pr, good + [flat])
    assert "degenerate" in reason or "coplanar" in reason
    # a flat tet in place of real ones: still rejected
    _rejected(pr, [flat] + good[1:])
    # repeated index
    reason = _rejected(pr, good[:-1] + [(0, 0, 3, 5)])
    assert "repeat" in reason
    # pulling and peeling on this set (with a non-facet coplanar quadruple) still verify
    for T in (I.pulling(pr, 4), I.pulling(pr, 0), I.random_peeling(pr, np.random.default_rng(1)), I.ordered_peeling(pr)):
        assert_valid(T)


def test_verify_rejects_index_and_shape_errors():
    pr = problem_of("sphere", 12, 0)
    tets = sorted(I.pulling(pr).tets)
    n = pr.n
    assert verify(pr, tets).ok
    assert verify(pr, np.array(tets)).ok
    assert verify(pr, [list(t) for t in reversed(tets)]).ok  # order does not matter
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


@pytest.mark.xfail(
    strict=True,
    reason="BUG mintet/tetra.py verify(): a ragged tets list raises ValueError from np.asarray "
    "instead of returning Verdict(False, reason)",
)
def test_verify_ragged_tets_gives_verdict():
    pr = problem_of("sphere", 12, 0)
    tets = [list(t) for t in sorted(I.pulling(pr).tets)]
    tets[-1] = tets[-1][:3]
    assert not verify(pr, tets).ok


@pytest.mark.xfail(
    strict=True,
    reason="BUG mintet/tetra.py verify(): non-integer indices are silently truncated by "
    "np.asarray(..., dtype=int64), so [[0.25, 1.25, ...]] certifies as valid",
)
def test_verify_rejects_fractional_indices():
    pr = problem_of("sphere", 12, 0)
    tets = np.array(sorted(I.pulling(pr).tets), dtype=float) + 0.25
    try:
        v = verify(pr, tets)
    except InputError:
        return
    assert not v.ok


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


@settings(max_examples=20, deadline=None)
@given(m=st.integers(0, 3), seed=seeds)
def test_prepare_too_few_points(m, seed):
    _raises_input_error(np.random.default_rng(seed).normal(size=(m, 3)))


@settings(max_examples=20, deadline=None)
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
    assert str(min(i, j)) in msg and str(max(i, j)) in msg


@settings(max_examples=20, deadline=None)
@given(n=st.integers(4, 40), seed=seeds, line=st.booleans())
def test_prepare_all_coplanar(n, seed, line):
    rng = np.random.default_rng(seed)
    xy = rng.integers(-1000, 1000, size=(n, 2)).astype(float)
    if line:
        xy[:, 1] = 3 * xy[:, 0]
    P = np.column_stack([xy, 2 * xy[:, 0] - 5 * xy[:, 1] + 7])  # exactly on a plane
    assume(len({tuple(p) for p in P.tolist()}) == n)
    _raises_input_error(P)


@settings(max_examples=20, **SLOW_OK)
@given(n=sizes, seed=seeds, data=st.data())
def test_prepare_point_strictly_inside(n, seed, data):
    P = sphere(n, seed)
    i = data.draw(st.integers(0, n))
    inside = P.mean(axis=0)  # the centroid of the vertices is interior
    Q = np.insert(P, i, inside, axis=0)
    msg = _raises_input_error(Q)
    assert re.search(rf"\b{i}\b", msg), msg


@settings(max_examples=20, deadline=None)
@given(
    verts=st.lists(st.tuples(*[st.integers(-20, 20).map(lambda x: 3.0 * x)] * 3), min_size=4, max_size=4, unique=True),
    which=st.integers(0, 3),
    pos=st.integers(0, 4),
    edge=st.booleans(),
)
def test_prepare_point_on_hull_facet(verts, which, pos, edge):
    T = np.array(verts)
    assume(orient3d(*T) != 0)
    a, b, c = [T[k] for k in range(4) if k != which]
    p = (a + b) / 2 if edge else (a + b + c) / 3  # exact: coordinates are multiples of 6 / 3
    P = np.insert(T, pos, p, axis=0)
    assert frac_orient(a, b, c, p) == 0
    msg = _raises_input_error(P)
    assert re.search(rf"\b{pos}\b", msg), msg


def test_prepare_point_on_facet_of_a_larger_set():
    """A facet centroid of a sphere polytope, pushed exactly onto the facet plane: rejected."""
    pr = problem_of("sphere", 30, 2)
    # Build exactly representable points: scale to integers, keep the hull.
    P = np.round(pr.points * 2**20) * 3
    pr2 = prepare(P)
    f = pr2.hull.facets[0]
    p = P[f].sum(axis=0) / 3
    assert frac_orient(*P[f], p) == 0
    msg = _raises_input_error(np.vstack([P, p]))
    assert "30" in msg


@pytest.mark.parametrize("shift", [(0.0, 0.0, 0.0), (0.5, -3.0, 7.25)])
@pytest.mark.parametrize("size", [1.0, 2.0**-10, 3.0])
def test_prepare_cube_not_supported(shift, size):
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float) * size + shift
    msg = _raises_input_error(cube)
    assert "not supported" in msg
    pyramid = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.5, 0.5, 1.0]]) * size + shift
    assert "not supported" in _raises_input_error(pyramid)


def test_prepare_accepts_the_generators():
    for kind in KINDS:
        for n in (5, 6, 17, 64):
            pr = problem_of(kind, n, 0)
            assert pr.n == n
            assert len(pr.hull.facets) == 2 * n - 4
            assert len(pr.hull.edge_codes) == 3 * n - 6
