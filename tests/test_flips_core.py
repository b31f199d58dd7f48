"""The compiled flips (mintet._core.Tetra) against the reference flips, flip by flip.

The same flips on the same tets give the same incidence and candidate sets
as the reference (:mod:`mintet.reference.flips`); the compiled incremental
sets equal the core's own from-scratch recomputation and the reference's;
the compiled mutation makes the reference mutation's flip from the same
draws (replayed from a copy of the generator).
"""

from __future__ import annotations

import random

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import cases
from cases import (
    SLOW_OK,
    assert_fresh,
    assert_same_state,
    assert_valid_compiled,
    cpp,
    reference as py,
    problem_of,
    problems,
    rng,
    seeds,
    tets_of,
)
from mintet import _core
from mintet.reference import flips as F


def test_the_neutral_share_is_one_constant():
    assert _core.P_NEUTRAL == F.P_NEUTRAL


def _legal_moves(C):
    return (
        [("23", x) for x in sorted(C.c23().tolist())]
        + [("32", x) for x in sorted(C.c32().tolist())]
        + [("22", x) for x in sorted(C.c22().tolist())]
        + [("44", x) for x in sorted(C.c44().tolist())]
    )


_PY_FLIP = {"23": F.flip23, "32": F.flip32, "22": F.flip22, "44": F.flip44}


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds, steps=st.integers(1, 50), how=st.integers(0, 2))
def test_same_flips_same_state(pr, seed, steps, how):
    tets = cases.start(pr, (0, 2, 1)[how], seed).tets
    C, T = cpp(pr, sorted(tets)), py(pr, sorted(tets))
    assert_same_state(C, T)
    rnd = random.Random(seed)
    if pr.n > 80:
        steps = min(steps, 12)
    for _ in range(steps):
        moves = _legal_moves(C)
        if not moves:
            break
        # Neutral flips are rare among the candidates: give them a fair share.
        neutral = [m for m in moves if m[0] in ("22", "44")]
        kind, code = rnd.choice(neutral) if neutral and rnd.random() < 0.4 else rnd.choice(moves)
        getattr(C, "flip" + kind)(code)
        _PY_FLIP[kind](T, code)
        assert_same_state(C, T)
    assert_fresh(C)
    assert_valid_compiled(pr, C)
    assert C.link_scans == 0


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds, steps=st.integers(1, 200), p32=st.sampled_from([0.0, 0.3, 0.5, 0.8, 1.0]),
       ranking=st.booleans())
def test_random_walks_keep_candidates_exact(pr, seed, steps, p32, ranking):
    C = cpp(pr, cases.random_peeling(pr, np.random.default_rng(seed)).tets)
    r = rng(seed)
    for i in range(steps):
        e0 = C.internal_edges
        kind = C.mutate(r, p32, ranking)
        assert kind in (0, 23, 32, 22, 44)
        if kind == 0:
            assert len(C.c23()) == len(C.c32()) == 0
            break
        assert C.internal_edges == e0 + {23: 1, 32: -1, 22: 0, 44: 0}[kind]
        if i % 7 == 0 or i == steps - 1:
            assert_fresh(C)
            # The Python engine's from-scratch sets on the same tets are the same.
            T = py(pr, C.tet_array())
            c23, c32 = F.recompute_candidates(T)
            assert sorted(C.c23().tolist()) == sorted(c23) and sorted(C.c32().tolist()) == sorted(c32)
            if pr.degenerate:
                c22, c44 = F.recompute_neutral(T)
                assert sorted(C.c22().tolist()) == sorted(c22) and sorted(C.c44().tolist()) == sorted(c44)
            assert_valid_compiled(pr, C)
    assert C.link_scans == 0


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_core_copy_is_independent(pr, seed):
    C = cpp(pr, cases.random_peeling(pr, np.random.default_rng(seed)).tets)
    before = (tets_of(C), sorted(C.c23().tolist()), sorted(C.c32().tolist()), C.zkey)
    D = C.copy()
    r = rng(seed)
    D.walk(r, 30)
    assert (tets_of(C), sorted(C.c23().tolist()), sorted(C.c32().tolist()), C.zkey) == before
    assert_fresh(D)
    assert_valid_compiled(pr, D)


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(solids=False), seed=seeds, warm=st.integers(0, 40))
def test_core_ranked_choice_is_extreme(pr, seed, warm):
    C = cpp(pr, cases.random_peeling(pr, np.random.default_rng(seed)).tets)
    C.walk(rng(seed), warm)
    deg = C.degree().tolist()
    n = pr.n
    T = py(pr, C.tet_array())
    if len(C.c23()):
        score = {fc: sum(deg[v] for v in T.faces[fc]) for fc in C.c23().tolist()}
        for k in range(5):
            assert score[C.choose_ranked(23, rng(k))] == max(score.values())
    if len(C.c32()):
        score = {ec: deg[ec // n] + deg[ec % n] for ec in C.c32().tolist()}
        for k in range(5):
            assert score[C.choose_ranked(32, rng(k))] == min(score.values())


def test_zkey_counts_distinct_tet_sets():
    pr = problem_of("sphere", 20, 1)
    seen_tets, seen_keys = set(), set()
    C = cpp(pr, cases.pulling(pr).tets)
    r = rng(3)
    for _ in range(300):
        C.mutate(r, 0.5, False)
        seen_tets.add(frozenset(tets_of(C)))
        seen_keys.add(C.zkey)
    assert len(seen_keys) == len(seen_tets) > 20
    assert cpp(pr, sorted(next(iter(seen_tets)))).zkey in seen_keys


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(solids=False), seed=seeds, steps=st.integers(1, 60), p32=st.sampled_from([0.0, 0.3, 0.5, 1.0]))
def test_ranked_mutation_makes_the_reference_flip_from_the_same_draws(pr, seed, steps, p32):
    """Degree-ranked mutation breaks ties by code, so its choice does not depend on the sets' order:
    from the same generator state both kernels make the same flip, every time."""
    tets = cases.random_peeling(pr, np.random.default_rng(seed)).tets
    C, T = cpp(pr, tets), py(pr, sorted(tets))
    r = rng(seed)
    for _ in range(steps):
        replay = r.copy()
        kind = C.mutate(r, p32, True)
        want = F.mutate(T, replay, p32=p32, ranking=True)
        assert kind == (0 if want is None else int(want))
        assert replay.random() == r.random()  # the same number of draws
        assert_same_state(C, T)
        if kind == 0:
            break


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds, p32=st.sampled_from([0.0, 0.5, 1.0]))
def test_random_mutation_makes_the_reference_flip_on_canonical_sets(pr, seed, p32):
    """On freshly built chromosomes (candidate sets in canonical, sorted order in both kernels) a random
    mutation, neutral flips included, picks the same candidate from the same draws."""
    for k in range(6):
        tets = cases.start(pr, k % 3, seed + k).tets
        C, T = cpp(pr, tets), py(pr, sorted(tets))
        assert C.c23().tolist() == T.c23.items and C.c32().tolist() == T.c32.items
        r = rng(seed + k)
        replay = r.copy()
        kind = C.mutate(r, p32, False)
        want = F.mutate(T, replay, p32=p32)
        assert kind == (0 if want is None else int(want))
        assert_same_state(C, T)
