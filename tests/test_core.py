"""The compiled engine (mintet._core) against the Python reference engine.

Every property is checked against an independent reference: Fractions for
signs, the Python engine's incidence and candidate sets on the same tets, a
from-scratch recomputation in C++, and the exact certificate (`verify`).
Degenerate solids (2-2 / 4-4 flips) are drawn about one time in five.
"""

from __future__ import annotations

import random
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mintet import crossover as X
from mintet import flips as F
from mintet import initializers as I
from mintet.engine import chromosome, core, core_problem, core_rng, resolve_engine
from mintet.errors import InputError
from mintet.ga import GAConfig, Population, evolve, make_population
from mintet.localsearch import local_search
from mintet.rngs import Stream
from mintet.tetra import Tetrahedralization, verify

from test_engine import (
    SLOW_OK,
    _nearly_coplanar_cases,
    frac_orient,
    problem_of,
    problems,
    seeds,
)

_core = core()


def cpp(pr, tets):
    return chromosome(pr, tets, "cpp")


def py(pr, tets):
    return chromosome(pr, tets, "python")


def rng(seed: int):
    return core_rng(np.random.default_rng(seed))


def tets_of(T) -> list[tuple[int, ...]]:
    return [tuple(t) for t in np.asarray(T.tet_array()).tolist()]


def assert_same_state(C, T: Tetrahedralization) -> None:
    """The compiled chromosome C and the Python one T hold the same tetrahedralization and candidates."""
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
    """The incremental candidate sets equal a from-scratch recomputation (no duplicates)."""
    r23, r32, r22, r44 = C.recompute()
    for inc, ref in ((C.c23(), r23), (C.c32(), r32), (C.c22(), r22), (C.c44(), r44)):
        assert len(set(inc.tolist())) == len(inc)
        assert sorted(inc.tolist()) == ref.tolist()


def assert_valid(pr, C) -> None:
    v = verify(pr, C.tet_array())
    assert v.ok, v.reason
    assert C.tetrahedra == C.internal_edges + pr.n - 3


# ---------------------------------------------------------------------------
# predicates
# ---------------------------------------------------------------------------


def test_core_orient_is_exact_where_the_float_sign_is_wrong():
    exact_needed = 0
    for a, b, c, d in _nearly_coplanar_cases(12345, 300):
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


def test_core_orient_coplanar_and_repeated():
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=float)
    cp = _core.Problem(P, [], [], [], False)
    assert cp.orient(0, 1, 2, 3) == 0
    assert cp.orient(0, 1, 2, 2) == 0
    assert cp.orient(0, 1, 2, 4) == frac_orient(P[0], P[1], P[2], P[4]) != 0


# ---------------------------------------------------------------------------
# flips: the same flips in both engines give the same state
# ---------------------------------------------------------------------------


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
    tets = I.random_peeling(pr, np.random.default_rng(seed)).tets if how == 0 else (
        I.pulling(pr, seed % pr.n).tets if how == 1 else I.ordered_peeling(pr, *I.AXIS_ORDERS[seed % 6]).tets)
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
    assert_valid(pr, C)
    assert C.link_scans == 0


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds, steps=st.integers(1, 200), p32=st.sampled_from([0.0, 0.3, 0.5, 0.8, 1.0]),
       ranking=st.booleans())
def test_random_walks_keep_candidates_exact(pr, seed, steps, p32, ranking):
    C = cpp(pr, I.random_peeling(pr, np.random.default_rng(seed)).tets)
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
            assert_valid(pr, C)
    assert C.link_scans == 0


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_core_copy_is_independent(pr, seed):
    C = cpp(pr, I.random_peeling(pr, np.random.default_rng(seed)).tets)
    before = (tets_of(C), sorted(C.c23().tolist()), sorted(C.c32().tolist()), C.zkey)
    D = C.copy()
    r = rng(seed)
    D.walk(r, 30)
    assert (tets_of(C), sorted(C.c23().tolist()), sorted(C.c32().tolist()), C.zkey) == before
    assert_fresh(D)
    assert_valid(pr, D)


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(solids=False), seed=seeds, warm=st.integers(0, 40))
def test_core_ranked_choice_is_extreme(pr, seed, warm):
    C = cpp(pr, I.random_peeling(pr, np.random.default_rng(seed)).tets)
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
    C = cpp(pr, I.pulling(pr).tets)
    r = rng(3)
    for _ in range(300):
        C.mutate(r, 0.5, False)
        seen_tets.add(frozenset(tets_of(C)))
        seen_keys.add(C.zkey)
    assert len(seen_keys) == len(seen_tets) > 20
    assert cpp(pr, sorted(next(iter(seen_tets)))).zkey in seen_keys


def test_bad_tets_are_refused():
    pr = problem_of("sphere", 10, 0)
    cp = core_problem(pr)
    with pytest.raises(ValueError, match="outside"):
        _core.Tetra(cp, np.array([[0, 1, 2, 10]], dtype=np.int64))
    with pytest.raises(ValueError, match="repeats"):
        _core.Tetra(cp, np.array([[0, 1, 2, 2]], dtype=np.int64))
    with pytest.raises(ValueError, match="more than two"):
        _core.Tetra(cp, np.array([[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 5]], dtype=np.int64))
    C = cpp(pr, I.pulling(pr).tets)
    with pytest.raises(ValueError, match="not a legal"):
        C.flip32(0)  # edge 0-0 is no edge at all


# ---------------------------------------------------------------------------
# crossover
# ---------------------------------------------------------------------------


def _parents(pr, seed):
    a = cpp(pr, I.random_peeling(pr, np.random.default_rng(seed)).tets)
    b = cpp(pr, I.random_peeling(pr, np.random.default_rng(seed + 1)).tets)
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
            assert_valid(pr, c)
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


# ---------------------------------------------------------------------------
# the GA population and the searches
# ---------------------------------------------------------------------------


def test_immigrate_is_fair_replacement_in_both_engines():
    pr = problem_of("sphere", 20, 4)
    members = [I.random_peeling(pr, np.random.default_rng(s)).tets for s in range(8)]
    migrants = [I.pulling(pr, v).tets for v in I.pulling_order(pr)[:5]]
    cfg = GAConfig(population=8, elitism=2)
    P = Population(pr, cfg, Stream(np.random.default_rng(0)), [py(pr, m) for m in members])
    C = make_population(pr, cfg, Stream(np.random.default_rng(0)), [cpp(pr, m) for m in members], engine="cpp")
    assert list(C.fit) == list(P.fit)
    got_p = P.immigrate([py(pr, m) for m in migrants])
    got_c = C.immigrate([cpp(pr, m) for m in migrants])
    assert got_c == got_p > 0
    assert list(C.fit) == list(P.fit)
    assert [tets_of(T) for T in C.members] == [sorted(T.tets) for T in P.members]
    assert C.best_ever.internal_edges == P.best_ever.internal_edges == min(P.fit)


@settings(database=None, max_examples=10, **SLOW_OK)
@given(pr=problems(), seed=seeds, ranking=st.booleans())
def test_core_ga_generations_keep_the_elite_and_stay_valid(pr, seed, ranking):
    cfg = GAConfig(population=12, generations=30, crossover_rate=0.3, mutation="ranking" if ranking else "random",
                   check="all", target=None)
    pop = make_population(pr, cfg, Stream(np.random.default_rng(seed)), engine="cpp")
    prev = min(pop.fit)
    for _ in range(30):
        s = pop.step()
        assert s["best"] == min(pop.fit) <= prev  # elitism: the best survives every generation
        assert s["worst"] == max(pop.fit) and s["mean"] == pytest.approx(sum(pop.fit) / len(pop.fit))
        assert s["distinct"] == len({frozenset(tets_of(T)) for T in pop.members})
        prev = s["best"]
    assert pop.best_ever.internal_edges == min(prev, pop.best_ever.internal_edges)


@pytest.mark.parametrize("kind,n", [("sphere", 30), ("stacked", 40), ("cube", None), ("cuboctahedron", None)])
def test_core_searches_are_deterministic_and_verified(kind, n):
    pr = problem_of(kind, n, 3)
    a = evolve(pr, GAConfig(init="rp", generations=60), seed=11, engine="cpp")
    b = evolve(pr, GAConfig(init="rp", generations=60), seed=11, engine="cpp")
    assert sorted(a.best.tets) == sorted(b.best.tets) and a.history == b.history
    assert a.best.verify().ok
    c = local_search(pr, 3000, init="rp", seed=11, engine="cpp")
    d = local_search(pr, 3000, init="rp", seed=11, engine="cpp")
    assert sorted(c.best.tets) == sorted(d.best.tets) and c.history == d.history
    assert c.best.verify().ok
    # The descent reports its best state, better than its start (a random peeling is far from optimal here).
    bests = [h["best"] for h in c.history]
    assert bests[0] == c.initial_best and c.internal_edges == c.best.internal_edges == min(bests) < c.initial_best


def test_ranking_and_random_mutation_differ():
    pr = problem_of("sphere", 30, 1)
    a = evolve(pr, GAConfig(init="rp", generations=40, mutation="random"), seed=5, engine="cpp")
    b = evolve(pr, GAConfig(init="rp", generations=40, mutation="ranking"), seed=5, engine="cpp")
    assert [h["best"] for h in a.history] != [h["best"] for h in b.history] or sorted(a.best.tets) != sorted(b.best.tets)


def test_engine_selection(monkeypatch):
    monkeypatch.delenv("MINTET_ENGINE", raising=False)
    assert resolve_engine() == "cpp"
    monkeypatch.setenv("MINTET_ENGINE", "python")
    assert resolve_engine() == "python" and resolve_engine("cpp") == "cpp"
    pr = problem_of("sphere", 12, 0)
    assert type(make_population(pr, GAConfig(), Stream(np.random.default_rng(0)))) is Population
    monkeypatch.setenv("MINTET_ENGINE", "fortran")
    with pytest.raises(InputError, match="unknown engine 'fortran'"):
        resolve_engine()


# ---------------------------------------------------------------------------
# initializers and problem facts computed by the core
# ---------------------------------------------------------------------------


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_core_placing_equals_beneath_beyond(pr, seed):
    from mintet.engine import placing_tets
    from mintet.hull import beneath_beyond

    order = np.random.default_rng(seed).permutation(pr.n)
    ref = sorted(tuple(sorted(t)) for t in beneath_beyond(pr.points, order)[0])
    got = sorted(map(tuple, placing_tets(pr, order, "cpp").tolist()))
    assert got == ref


def test_core_placing_refuses_bad_orders_and_points():
    pr = problem_of("sphere", 10, 0)
    cp = core_problem(pr)
    with pytest.raises(ValueError, match="every point once"):
        _core.placing(cp, np.arange(9))
    with pytest.raises(ValueError, match="every point once"):
        _core.placing(cp, np.array([0, 0, 1, 2, 3, 4, 5, 6, 7, 8]))
    # A point inside the hull of the others is named.
    P = np.vstack([pr.points, [[0.0, 0.0, 0.0]]])
    inner = _core.Problem(P, [], [], [], False)
    with pytest.raises(ValueError, match="point 10 is not a vertex"):
        _core.placing(inner, np.arange(11))


@pytest.mark.parametrize("kind,n", [("sphere", 12), ("stacked", 20), ("cube", None), ("prism", 8), ("icosahedron", None)])
def test_core_coplanar_scan_equals_numpy(kind, n):
    from itertools import combinations

    from mintet.predicates import orient3d_signs
    from mintet.problem import _has_coplanar_quadruple

    pr = problem_of(kind, n, 1)
    quads = np.array(list(combinations(range(pr.n), 4)))
    assert _has_coplanar_quadruple(pr.points) == bool((orient3d_signs(pr.points, quads) == 0).any())


def _compiled_population(pr, seed, **kw):
    cfg = GAConfig(**{"population": 8, "target": None, **kw})
    return make_population(pr, cfg, Stream(np.random.default_rng(seed)), engine="cpp")


@pytest.mark.parametrize("elitism", [0, 1, 3])
def test_core_ga_step_keeps_exactly_the_k_best(elitism):
    """The K best (ties by index) lead the next generation unchanged; with mutation rate 1 and no
    crossover every other child is a flipped copy, so none equals a member it came from."""
    pr = problem_of("sphere", 14, 4)
    pop = _compiled_population(pr, 5, elitism=elitism, mutation_rate=1.0, crossover_rate=0.0, init="rp")
    for _ in range(3):
        keys, fit = [T.zkey for T in pop.members], list(pop.fit)
        elite = [keys[i] for i in sorted(range(len(fit)), key=lambda i: (fit[i], i))[:elitism]]
        pop.step()
        now = [T.zkey for T in pop.members]
        assert now[:elitism] == elite and not set(now[elitism:]) & set(keys) and len(now) == 8


def test_core_ga_roulette_weights_are_worst_minus_fitness_plus_one():
    """No crossover, no mutation, no elitism: the next generation is a roulette draw of copies, so the
    frequencies of the members' keys show the weights worst - e + 1."""
    pr = problem_of("sphere", 14, 2)
    members = _compiled_population(pr, 0, init="rp").members
    fit = [T.internal_edges for T in members]
    assert len(set(fit)) > 2
    weights = [max(fit) - e + 1 for e in fit]
    key_weight = Counter()
    for T, w in zip(members, weights):
        key_weight[T.zkey] += w
    seen = Counter()
    draws = 0
    for seed in range(600):
        cfg = GAConfig(population=8, elitism=0, mutation_rate=0.0, crossover_rate=0.0, target=None)
        pop = make_population(pr, cfg, Stream(np.random.default_rng(seed)), members=[T.copy() for T in members],
                              engine="cpp")
        pop.step()
        seen.update(T.zkey for T in pop.members)
        draws += 8
    total = sum(weights)
    for key, w in key_weight.items():
        assert abs(seen[key] / draws - w / total) < 0.02, (w, total, seen[key] / draws)


def test_core_ga_crossover_gives_two_children():
    pr = problem_of("sphere", 14, 3)
    for elitism, attempts in ((0, 4), (1, 4), (2, 3)):
        pop = _compiled_population(pr, 7, elitism=elitism, mutation_rate=0.0, crossover_rate=1.0, init="rp")
        assert pop.step()["crossover_attempts"] == attempts


def test_core_component_on_the_cube_needs_the_facet_move():
    """Two cube tetrahedralizations that share no interior face are joined only through the facet move
    (tests/test_crossover_pins.py pins it in the reference): the compiled region is the whole of both."""
    from mintet.points import generate
    from mintet.problem import prepare

    cube = prepare(generate("cube"))
    A = [(0, 1, 2, 4), (1, 2, 3, 7), (1, 2, 4, 7), (1, 4, 5, 7), (2, 4, 6, 7)]
    B = [(0, 1, 3, 6), (0, 1, 5, 6), (0, 2, 3, 6), (0, 4, 5, 6), (1, 3, 5, 6), (3, 5, 6, 7)]
    cA, cB = chromosome(cube, A, "cpp"), chromosome(cube, B, "cpp")
    for first, second, X1, X2 in ((cA, cB, A, B), (cB, cA, B, A)):
        for seed in X1:
            got = _core.component(first, second, np.array([seed], dtype=np.int64), -1)
            assert set(map(tuple, got[0].tolist())) == set(X1) and set(map(tuple, got[1].tolist())) == set(X2)


@pytest.mark.parametrize("kind,n", [("prism", 10), ("prism", 12), ("truncated-octahedron", None), ("antiprism", 12)])
def test_core_components_on_polygons_of_five_and_more_corners(kind, n):
    """On pentagons and hexagons the facet move's arc test has all three of its arcs to decide (on a
    square one of them only meets triangles the other parent cannot have): every component of pairs of
    random tetrahedralizations, compiled against the reference."""
    from mintet.points import generate
    from mintet.problem import prepare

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
