"""The reference flips: 2-3, 3-2, 2-2 and 4-4 flips, their incrementally kept candidate sets, and mutation.

Two kinds of oracle.  Properties: after any flip (random, scripted, undone)
the incidence equals a from-scratch rebuild and the candidate sets a
from-scratch recomputation, the count changes by the flip's step, and the
result verifies.  Pins against verify, knowing nothing of the flips:
tests/test_flips_oracle.py.  The compiled flips are compared with these in
tests/test_flips_core.py.
"""

from __future__ import annotations

import random

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import cases
from cases import (
    SLOW_OK,
    assert_candidates_fresh,
    assert_incidence_consistent,
    assert_valid,
    edge_set,
    expected_delta,
    problem_of,
    problems,
    seeds,
    snapshot,
    stream,
)
from mintet.hull import edge_code, face_code
from mintet.reference import flips as F
from mintet.reference.tetra import IndexedSet, Tetrahedralization

# ---------------------------------------------------------------------------
# properties
# ---------------------------------------------------------------------------


@settings(database=None, max_examples=35, **SLOW_OK)
@given(
    pr=problems(), seed=seeds, how=st.integers(0, 2),
    p32=st.sampled_from([0.0, 0.3, 0.5, 0.8, 1.0]), ranking=st.booleans(), steps=st.integers(1, 60),
)
def test_random_flips_keep_everything_consistent(pr, seed, how, p32, ranking, steps):
    T = cases.start(pr, how, seed)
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
        T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(seed))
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
    T = cases.random_peeling(pr, np.random.default_rng(0))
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
