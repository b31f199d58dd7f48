"""Tests for mintet.points: validation and generators (the file formats: tests/test_readers.py)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from mintet import points as points_module
from mintet.errors import InputError
from mintet.points import (
    GENERATORS,
    MIN_POINTS,
    bi_umbrella,
    check_points,
    generate,
    sphere,
    stacked,
)
from mintet.predicates import orient3d, orient3d_signs, plane_signs

TET = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def raises_one_line(fn, *needles: str) -> str:
    """Call fn, expect InputError with a one-line message containing every needle."""
    with pytest.raises(InputError) as info:
        fn()
    msg = str(info.value)
    assert "\n" not in msg and msg.strip() == msg and msg
    for needle in needles:
        assert needle in msg, (needle, msg)
    return msg


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


# ---------------------------------------------------------------------------
# check_points
# ---------------------------------------------------------------------------


def test_check_points_returns_contiguous_float64():
    P = check_points([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    assert P.dtype == np.float64 and P.shape == (4, 3) and P.flags.c_contiguous
    F = np.asfortranarray(np.array(TET) * 3.0)
    Q = check_points(F)
    assert Q.flags.c_contiguous and np.array_equal(Q, F)
    assert np.array_equal(check_points(np.array(TET, dtype=np.float32)), TET)


@pytest.mark.parametrize(
    "bad, needle",
    [
        ("abc", "(n, 3)"),
        ([[1.0, 2.0], [3.0, 4.0]], "shape (2, 2)"),
        (np.zeros((4, 3, 1)), "shape (4, 3, 1)"),
        (np.zeros(12), "shape (12,)"),
        ([[1, 2, 3], [4, 5]], "ragged"),
        ([[True, False, True]] * 4, "booleans"),
        ([[1, 2, "x"]] * 4, "text"),
        ([[1j, 0, 0]] * 4, "complex"),
        ([[1, 2, None]] + TET[1:], "non-numeric"),
        ([[10**400, 0, 0]] + TET[1:], "too large"),
    ],
)
def test_check_points_rejects_non_arrays(bad, needle):
    raises_one_line(lambda: check_points(bad), "(n, 3)", needle)


def test_check_points_too_few():
    raises_one_line(lambda: check_points(TET[:3]), "at least 4", "got 3")
    raises_one_line(lambda: check_points(np.zeros((0, 3))), "got 0")


def test_check_points_non_finite_names_indices():
    P = np.array(TET + [[2.0, 3.0, 5.0], [7.0, 1.0, 1.0], [3.0, 3.0, 9.0]])
    P[2, 1] = np.nan
    P[5, 2] = -np.inf
    msg = raises_one_line(lambda: check_points(P), "non-finite", "2, 5")
    assert "..." not in msg


def test_check_points_non_finite_truncates_long_lists():
    P = np.random.default_rng(0).standard_normal((40, 3))
    P[5:30, 0] = np.inf
    msg = raises_one_line(lambda: check_points(P), "5, 6, 7", "14, ...", "(25 points)")
    assert "15" not in msg


def test_check_points_duplicates_name_pairs():
    P = np.random.default_rng(1).standard_normal((12, 3))
    P[7] = P[3]
    P[9] = P[5]
    raises_one_line(lambda: check_points(P), "duplicate points: 3 = 7, 5 = 9")


def test_check_points_duplicate_groups_and_signed_zero():
    P = np.array(TET + [[0.0, -0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -0.0]])
    # -0.0 == 0.0 is the same point; a triple is reported as one group.
    raises_one_line(lambda: check_points(P), "duplicate points: 0 = 4 = 6, 1 = 5")


@settings(max_examples=40, deadline=None)
@given(n=st.integers(4, 30), data=st.data())
def test_check_points_duplicates_property(n, data):
    P = np.random.default_rng(n).standard_normal((n, 3))
    i = data.draw(st.integers(0, n - 1))
    j = data.draw(st.integers(0, n - 1).filter(lambda j: j != i))
    P[j] = P[i]
    lo, hi = sorted((i, j))
    raises_one_line(lambda: check_points(P), f"duplicate points: {lo} = {hi}")


def test_check_points_collinear_is_exact():
    line = np.array([[k, 2.0 * k, -3.0 * k] for k in range(6)])
    raises_one_line(lambda: check_points(line), "collinear")
    scaled = line * 2.0**-40 + 0.5  # still exactly representable, still collinear
    raises_one_line(lambda: check_points(scaled), "collinear")
    # One ulp off the line is not collinear (and not coplanar: a second nudge).
    off = line.copy()
    off[4, 0] = np.nextafter(off[4, 0], np.inf)
    off[5, 2] = np.nextafter(off[5, 2], np.inf)
    check_points(off)


def test_check_points_coplanar_is_exact():
    rng = np.random.default_rng(2)
    xy = rng.integers(-1000, 1000, size=(20, 2)).astype(float) * 0.125
    plane = np.column_stack([xy, 3.0 * xy[:, 0] - 0.5 * xy[:, 1] + 0.25])
    raises_one_line(lambda: check_points(plane), "all 20 points are coplanar")
    nudged = plane.copy()
    nudged[13, 2] = np.nextafter(nudged[13, 2], np.inf)
    assert check_points(nudged).shape == (20, 3)


def test_check_points_accepts_tiny_but_nondegenerate():
    P = np.array(TET) * 1e-300
    assert np.array_equal(check_points(P), P)


# ---------------------------------------------------------------------------
# generators
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind", sorted(GENERATORS))
def test_generators_deterministic(kind):
    n = 30
    a = generate(kind, n, 7)
    np.random.seed(123)  # global state must not matter
    np.random.random(5)
    b = generate(kind, n, 7)
    c = generate(kind, n, 8)
    assert a.shape == (n, 3) and a.dtype == np.float64
    assert np.array_equal(bits(a), bits(b))
    assert not np.array_equal(a, c)
    assert np.array_equal(GENERATORS[kind](n, 7), a)


def test_generate_errors():
    raises_one_line(lambda: generate("dodecagon", 10, 0), "unknown generator 'dodecagon'", "sphere", "stacked", "bi-umbrella", "cube")
    raises_one_line(lambda: generate("cube", 10, 0), "a cube has 8 points, not 10")
    raises_one_line(lambda: generate("prism", 7, 0), "even number")
    raises_one_line(lambda: generate("sphere", None, 0), "--n")
    for kind, m in MIN_POINTS.items():
        raises_one_line(lambda: generate(kind, m - 1, 0), str(m))
        assert generate(kind, m, 0).shape == (m, 3)
    raises_one_line(lambda: generate("sphere", 10.5, 0), "integer")
    # 10**10 asked numpy for 224 GiB (a MemoryError traceback); the most a generator makes is said up front.
    for kind in ("sphere", "stacked", "bi-umbrella"):
        raises_one_line(lambda: generate(kind, 10**10, 0), "is more than the 100,000,000 points a generator makes")
    raises_one_line(lambda: bi_umbrella(2, 0), "k >= 3")
    # inf, and 1e308 (finite, but times the size it is not), were an OverflowError in numpy's uniform
    for eps in (0.0, -1e-3, float("nan"), float("inf"), 1e308, 1.5):
        raises_one_line(lambda: generate("cube", None, 0, perturb=eps), "perturbation must be a fraction of the size in (0, 1]")
    assert generate("cube", None, 0, perturb=1.0).shape == (8, 3)


def test_sphere_unit_norm():
    P = sphere(1000, 3)
    assert np.all(np.abs(np.linalg.norm(P, axis=1) - 1.0) <= 4 * np.finfo(float).eps)
    # roughly uniform: the mean is near the origin
    assert np.linalg.norm(P.mean(axis=0)) < 0.15


def _hull_facets_brute(P: np.ndarray, idx: list[int]) -> tuple[list[tuple[int, int, int]], bool]:
    """Hull facets of P[idx] by exact brute force; also whether no 4 of them are coplanar on a facet."""
    facets = []
    general = True
    for a, b, c in itertools.combinations(idx, 3):
        signs = {orient3d(P[a], P[b], P[c], P[x]) for x in idx if x not in (a, b, c)}
        if 0 in signs:
            others = signs - {0}
            if len(others) <= 1:
                general = False  # a point on a supporting plane
            continue
        if len(signs) == 1:
            facets.append((a, b, c))
    return facets, general


@pytest.mark.parametrize("n, seed", [(4, 0), (5, 1), (7, 2), (10, 3), (12, 4), (12, 5)])
def test_stacked_exact_stacking_small(n, seed):
    P = stacked(n, seed)
    facets, general = _hull_facets_brute(P, list(range(4)))
    assert len(facets) == 4 and general
    for i in range(4, n):
        prev = list(range(i))
        facets, general = _hull_facets_brute(P, prev)
        assert general and len(facets) == 2 * i - 4
        inside = [next(x for x in prev if x not in f) for f in facets]
        beyond = 0
        for f, x in zip(facets, inside):
            s_in = orient3d(P[f[0]], P[f[1]], P[f[2]], P[x])
            s_new = orient3d(P[f[0]], P[f[1]], P[f[2]], P[i])
            assert s_new != 0
            beyond += s_new == -s_in
        assert beyond == 1, f"point {i} sees {beyond} facets"
    facets, general = _hull_facets_brute(P, list(range(n)))
    assert general and len(facets) == 2 * n - 4


@pytest.mark.parametrize("n", [4, 5, 20, 300, 2000])
def test_stacked_hull(n):
    P = stacked(n, n)
    hull = ConvexHull(P)
    assert sorted(hull.vertices) == list(range(n))
    assert len(hull.simplices) == 2 * n - 4
    if n <= 300:
        # Exactly: every Qhull facet has all other points strictly on one side.
        S = plane_signs(P, hull.simplices)
        own = np.zeros_like(S, dtype=bool)
        for col in range(3):
            own[np.arange(len(S)), hull.simplices[:, col]] = True
        assert np.all(S[own] == 0)
        rows = [set(S[r][~own[r]].tolist()) for r in range(len(S))]
        assert all(len(r) == 1 and 0 not in r for r in rows)


@pytest.mark.parametrize("n, seed", [(4, 0), (5, 3), (60, 1), (3000, 2)])
def test_stacked_tets_are_a_tetrahedralization_without_internal_edges(n, seed):
    """The stacking tets tile the hull (verify, exactly) with n - 3 tets: t = e + n - 3 gives e = 0."""
    from mintet.problem import prepare
    from mintet.reference.verify import verify

    P, T = points_module._stack(n, seed)
    assert np.array_equal(P, stacked(n, seed))
    assert T.shape == (n - 3, 4)
    assert verify(prepare(P), T)


@pytest.mark.parametrize("n, seed", [(50, 0), (20000, 3)])
def test_the_exact_hull_of_a_stacked_set_is_its_stacking(n, seed):
    """Every point a corner, 2n - 4 triangles, and the stacking tets' outer faces are exactly the hull's."""
    from mintet.hull import convex_hull

    P, T = points_module._stack(n, seed)
    hull = convex_hull(check_points(P))
    faces = np.sort(np.concatenate([T[:, [1, 2, 3]], T[:, [0, 1, 2]], T[:, [0, 2, 3]], T[:, [0, 1, 3]]]), axis=1)
    u, c = np.unique(faces, axis=0, return_counts=True)
    assert np.array_equal(u[c == 1], np.unique(np.sort(hull.facets, axis=1), axis=0)) and len(hull.facets) == 2 * n - 4


@given(weights=st.lists(st.floats(0.0, 10.0), min_size=1, max_size=40), u=st.floats(0.0, 1.0, exclude_max=True))
@settings(max_examples=200, deadline=None)
def test_fenwick_find_is_the_cumsum_search(weights, u):
    tree = points_module._Fenwick(len(weights))
    for i, w in enumerate(weights):
        tree.add(i, w)
    cum = np.cumsum(weights)
    if not cum[-1] > 0:
        return
    x = u * tree.total
    want = int(np.searchsorted(cum, x, side="right"))
    # Rounding of the two sums may differ by one position at a boundary, never more.
    got = tree.find(x)
    assert got == want or (abs(got - want) == 1 and np.isclose(cum[min(got, want)], x))


def test_stacked_minimum_has_no_vertex_degree_below_3_and_a_degree_3_vertex():
    # The last stacked point has degree 3 on the hull.
    n = 40
    P = stacked(n, 11)
    hull = ConvexHull(P)
    deg = np.zeros(n, dtype=int)
    edges = {tuple(sorted(e)) for t in hull.simplices for e in itertools.combinations(t, 2)}
    for a, b in edges:
        deg[a] += 1
        deg[b] += 1
    assert len(edges) == 3 * n - 6
    assert deg[n - 1] == 3 and deg.min() >= 3


def _umbrella_triangles(k: int) -> set[tuple[int, ...]]:
    rim = list(range(2, k + 2))
    tris = set()
    for i in range(k):
        a, b = rim[i], rim[(i + 1) % k]
        tris.add(tuple(sorted((0, a, b))))
        tris.add(tuple(sorted((1, a, b))))
    return tris


@pytest.mark.parametrize("k", [3, 4, 5, 6, 9, 40, 300])
def test_bi_umbrella_hull_and_axis(k):
    P = bi_umbrella(k, k)
    assert P.shape == (k + 2, 3)
    assert P[0, 0] == P[0, 1] == P[1, 0] == P[1, 1] == 0.0 and P[0, 2] > 0 > P[1, 2]
    hull = ConvexHull(P)
    assert {tuple(sorted(s)) for s in hull.simplices.tolist()} == _umbrella_triangles(k)
    rim = np.arange(2, k + 2)
    quads = np.column_stack([np.zeros(k, int), np.ones(k, int), rim, np.roll(rim, -1)])
    s = orient3d_signs(P, quads)
    assert np.all(s != 0) and len(set(s.tolist())) == 1


@settings(max_examples=15, deadline=None)
@given(k=st.integers(3, 60), seed=st.integers(0, 2**32))
def test_bi_umbrella_property(k, seed):
    P = generate("bi-umbrella", k + 2, seed)
    hull = ConvexHull(P)
    assert {tuple(sorted(s)) for s in hull.simplices.tolist()} == _umbrella_triangles(k)


def test_bi_umbrella_rim_is_not_coplanar():
    # The zig-zag plus jitter must break the planar rim: no 4 rim points on a plane.
    k = 8
    P = bi_umbrella(k, 0)
    quads = np.array(list(itertools.combinations(range(2, k + 2), 4)))
    assert np.all(orient3d_signs(P, quads) != 0)
