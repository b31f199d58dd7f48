"""The compiled crossover (mintet._core.crossover / component) against the reference, crossover by crossover.

Regions equal the reference face closure's for any seeds (and honour the same
limit); with the same generator state both kernels pick the same edge and
make the same children; children conserve the parents' tets and verify.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cases
from cases import SLOW_OK, assert_fresh, assert_valid_compiled, cpp, problem_of, problems, rng, seeds, tets_of
from cases import reference as py
from mintet import _core
from mintet.points import generate
from mintet.problem import prepare
from mintet.reference import crossover as X


def test_the_region_limit_is_one_constant():
    assert _core.REGION_LIMIT == X.REGION_LIMIT


def _parents(pr, seed):
    a = cpp(pr, cases.random_peeling(pr, np.random.default_rng(seed)).tets)
    b = cpp(pr, cases.random_peeling(pr, np.random.default_rng(seed + 1)).tets)
    a.walk(rng(seed), 20)
    b.walk(rng(seed + 7), 20)
    return a, b


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_core_crossover_children_valid_and_multiset_preserving(pr, seed):
    A, B = _parents(pr, seed)
    r = rng(seed)
    for _ in range(4):
        c1, c2, effective = _core.crossover(A, B, r, 400)
        assert Counter(tets_of(c1)) + Counter(tets_of(c2)) == Counter(tets_of(A)) + Counter(tets_of(B))
        for c in (c1, c2):
            assert_valid_compiled(pr, c)
            assert_fresh(c)
            assert c.link_scans == 0 or pr.degenerate
        if effective:
            assert {tuple(map(tuple, c1.tet_array().tolist())), tuple(map(tuple, c2.tet_array().tolist()))} != {
                tuple(tets_of(A)), tuple(tets_of(B))}
        else:
            assert {tuple(tets_of(c1)), tuple(tets_of(c2))} == {tuple(tets_of(A)), tuple(tets_of(B))}
        A, B = c1, c2


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds, data=st.data())
def test_core_component_equals_reference(pr, seed, data):
    A, B = _parents(pr, seed)
    TA, TB = py(pr, A.tet_array()), py(pr, B.tet_array())
    diff = sorted(TA.tets - TB.tets)
    if not diff:
        return
    seed_tets = data.draw(st.lists(st.sampled_from(diff), min_size=1, max_size=3, unique=True))
    ref = X.component(TA, TB, seed_tets)
    got = _core.component(A, B, np.array(seed_tets, dtype=np.int64), -1)
    assert got is not None
    assert set(map(tuple, got[0].tolist())) == ref[0]
    assert set(map(tuple, got[1].tolist())) == ref[1]
    # The cap: a limit below the region's size refuses it, one at its size does not.
    size = len(ref[0]) + len(ref[1])
    assert _core.component(A, B, np.array(seed_tets, dtype=np.int64), size) is not None
    if size > len(seed_tets):
        assert _core.component(A, B, np.array(seed_tets, dtype=np.int64), size - 1) is None


def test_core_crossover_region_cap_gives_copies():
    pr = problem_of("sphere", 60, 2)
    A, B = _parents(pr, 5)
    sizes = []
    for k in range(30):
        c1, c2, eff = _core.crossover(A, B, rng(k), -1)
        if eff:
            sizes.append(len(set(tets_of(c1)) - set(tets_of(A))) + len(set(tets_of(A)) - set(tets_of(c1))))
    assert sizes
    small = min(sizes)
    hits = 0
    for k in range(30):
        c1, c2, eff = _core.crossover(A, B, rng(k), 0)  # no region fits
        assert not eff and tets_of(c1) == tets_of(A) and tets_of(c2) == tets_of(B)
        c1, c2, eff = _core.crossover(A, B, rng(k), small)
        hits += eff
    assert hits > 0


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds, limit=st.sampled_from([X.REGION_LIMIT, 30, -1]))
def test_the_same_draws_make_the_same_children(pr, seed, limit):
    """Crossover by crossover: from one generator state the reference and the core pick the same
    edge, grow the same region and swap it the same way (or both give copies)."""
    A, B = _parents(pr, seed)
    TA, TB = py(pr, A.tet_array()), py(pr, B.tet_array())
    r = rng(seed)
    for _ in range(4):
        replay = r.copy()
        c1, c2, effective = _core.crossover(A, B, r, limit)
        x = X.crossover(TA, TB, replay, None if limit < 0 else limit)
        assert effective == x.effective
        assert tets_of(c1) == sorted(x.child1.tets) and tets_of(c2) == sorted(x.child2.tets)
        assert replay.random() == r.random()  # the same number of draws
        A, B, TA, TB = c1, c2, x.child1, x.child2


@pytest.mark.parametrize("flips", [1, 4, 30])
def test_parents_that_share_storage_cross_as_the_reference_does(flips):
    """A parent and its copy a few flips on share most of their tables' chunks (n = 120: tables of
    many chunks); the edges one lacks skip the shared ones, and the same draws still make the
    reference's children."""
    pr = prepare(generate("sphere", 120, 3))
    A = cpp(pr, cases.random_peeling(pr, np.random.default_rng(3)).tets)
    B = A.copy()
    B.walk(rng(5), flips)
    assert tets_of(A) != tets_of(B)
    TA, TB = py(pr, A.tet_array()), py(pr, B.tet_array())
    r = rng(flips)
    for _ in range(3):
        replay = r.copy()
        c1, c2, effective = _core.crossover(A, B, r, -1)
        x = X.crossover(TA, TB, replay, None)
        assert effective == x.effective
        assert tets_of(c1) == sorted(x.child1.tets) and tets_of(c2) == sorted(x.child2.tets)
        assert replay.random() == r.random()


def test_core_component_on_the_cube_needs_the_facet_move():
    """Two cube tetrahedralizations that share no interior face are joined only through the facet move
    (tests/test_crossover.py pins it in the reference): the compiled region is the whole of both."""
    cube = prepare(generate("cube"))
    A = [(0, 1, 2, 4), (1, 2, 3, 7), (1, 2, 4, 7), (1, 4, 5, 7), (2, 4, 6, 7)]
    B = [(0, 1, 3, 6), (0, 1, 5, 6), (0, 2, 3, 6), (0, 4, 5, 6), (1, 3, 5, 6), (3, 5, 6, 7)]
    cA, cB = cpp(cube, A), cpp(cube, B)
    for first, second, X1, X2 in ((cA, cB, A, B), (cB, cA, B, A)):
        for seed in X1:
            got = _core.component(first, second, np.array([seed], dtype=np.int64), -1)
            assert set(map(tuple, got[0].tolist())) == set(X1) and set(map(tuple, got[1].tolist())) == set(X2)


@pytest.mark.parametrize("kind,n", [("prism", 10), ("prism", 12), ("prism", 40), ("truncated-octahedron", None), ("antiprism", 12)])
def test_core_components_on_polygons_of_five_and_more_corners(kind, n):
    """On pentagons and hexagons the facet move's arc test has all three of its arcs to decide (on a
    square one of them only meets triangles the other parent cannot have), and on 20-gons the compiled
    move walks the other parent's triangles of the facet from triangle to triangle: every component of
    pairs of random tetrahedralizations, compiled against the reference."""
    pr = prepare(generate(kind, n) if n else generate(kind))
    assert max(len(p) for p in pr.hull.polygons) >= 5
    compared = 0
    for seed in range(6):
        A, B = _parents(pr, seed)
        TA, TB = py(pr, A.tet_array()), py(pr, B.tet_array())
        left = set(TA.tets - TB.tets)
        while left:
            s = min(left)
            ref = X.component(TA, TB, [s])
            got = _core.component(A, B, np.array([s], dtype=np.int64), -1)
            assert (set(map(tuple, got[0].tolist())), set(map(tuple, got[1].tolist()))) == ref
            left -= ref[0]
            compared += 1
    assert compared >= 6
