"""prepare: the one validation of every entry point -- bad input is one line naming what is wrong."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import cases
from cases import KINDS, SLOW_OK, assert_valid, frac_orient, problem_of, seeds, sizes
from mintet.errors import InputError, NotConvexError
from mintet.points import sphere
from mintet.predicates import orient3d
from mintet.problem import prepare
from mintet.reference.tetra import Tetrahedralization
from mintet.reference.verify import verify


def _raises_input_error(points, kind: type = InputError) -> str:
    """The one-line InputError of exactly ``kind`` (NotConvexError: a point that is not a corner)."""
    with pytest.raises(InputError) as info:
        prepare(points)
    assert type(info.value) is kind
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
    msg = _raises_input_error(Q, NotConvexError)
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
    msg = _raises_input_error(P, NotConvexError)
    assert re.search(rf"\b{pos}\b", msg), msg


def test_prepare_point_on_facet_of_a_larger_set():
    """A facet centroid of a sphere polytope, exactly on the facet plane: rejected by index."""
    pr = problem_of("sphere", 30, 2)
    P = np.round(pr.points * 2**20) * 3  # exactly representable, centroids too
    pr2 = prepare(P)
    f = pr2.hull.facets[0]
    p = P[f].sum(axis=0) / 3
    assert frac_orient(*P[f], p) == 0
    msg = _raises_input_error(np.vstack([P, p]), NotConvexError)
    assert re.search(r"\b30\b", msg), msg
    e = (P[f[0]] + P[f[1]]) / 2  # the midpoint of a hull edge
    msg = _raises_input_error(np.vstack([P[:7], e[None, :], P[7:]]), NotConvexError)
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
    for T in [cases.pulling(pr, v) for v in range(8)] + [cases.random_peeling(pr, np.random.default_rng(k)) for k in range(4)]:
        assert_valid(T)
    face_centre = cube[[0, 1, 2, 3]].mean(axis=0)  # x = 0 face
    assert re.search(r"\b8\b", _raises_input_error(np.vstack([cube, face_centre]), NotConvexError))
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
