"""The GA: crossover validity and conservation, elitism, determinism, known optima."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mintet import flips
from mintet.crossover import component, crossover
from mintet.errors import InputError
from mintet.ga import GAConfig, Population, evolve, initial_population
from mintet.initializers import ordered_peeling, pulling, random_peeling
from mintet.localsearch import ga_flip_budget, local_search
from mintet.points import bi_umbrella, sphere, stacked
from mintet.problem import prepare
from mintet.rngs import Stream
from mintet.tetra import verify
from overlap_oracle import overlap, overlap_component


def _walk(T, stream, k):
    T = T.copy()
    for _ in range(k):
        flips.mutate(T, stream)
    return T


def _parents(n, seed):
    pb = prepare(sphere(n, seed))
    rng = np.random.default_rng(seed)
    s = Stream(rng)
    pool = [random_peeling(pb, rng), ordered_peeling(pb, "y"), pulling(pb)]
    a = _walk(pool[int(rng.integers(3))], s, int(rng.integers(0, 30)))
    b = _walk(pool[int(rng.integers(3))], s, int(rng.integers(0, 30)))
    return pb, a, b, s


@settings(max_examples=40, deadline=None)
@given(n=st.integers(6, 24), seed=st.integers(0, 10_000))
def test_crossover_children_verify_and_conserve_tets(n, seed):
    pb, a, b, s = _parents(n, seed)
    before_a, before_b = set(a.tets), set(b.tets)
    x = crossover(a, b, s)
    assert a.tets == before_a and b.tets == before_b  # parents untouched
    for child in (x.child1, x.child2):
        v = child.verify()
        assert v, v.reason
        assert child.tetrahedra == child.internal_edges + n - 3
        c23, c32 = flips.recompute_candidates(child)
        flips.ensure_candidates(child)  # kept if the parent kept them, else built now
        assert set(child.c23.items) == c23 and set(child.c32.items) == c32
    # The multiset union of the children equals that of the parents.
    assert Counter(x.child1.tets) + Counter(x.child2.tets) == Counter(a.tets) + Counter(b.tets)
    if x.effective:
        assert x.child1.tets not in (a.tets, b.tets) and x.child2.tets not in (a.tets, b.tets)


def test_component_is_closed_under_overlap():
    pb, a, b, s = _parents(16, 7)
    D1, D2 = a.tets - b.tets, b.tets - a.tets
    seeds = sorted(D1)[:1]
    C1, C2 = component(a, b, seeds)
    # No tet outside the component overlaps a tet inside it (brute force over all pairs).
    for t in D2 - C2:
        assert not any(overlap(pb.signs, u, t) for u in C1)
    for t in D1 - C1:
        assert not any(overlap(pb.signs, u, t) for u in C2)
    # Both sides of a component cover the same volume (exactly).
    from mintet.predicates import det6_exact

    ints = pb.hull.exact_ints
    assert sum(map(abs, det6_exact(ints, sorted(C1)))) == sum(map(abs, det6_exact(ints, sorted(C2))))


@settings(max_examples=40, deadline=None)
@given(n=st.integers(6, 26), seed=st.integers(0, 10_000))
def test_the_face_closure_is_the_overlap_component_in_general_position(n, seed):
    pb, a, b, s = _parents(n, seed)
    D1 = sorted(a.tets - b.tets)
    if not D1:
        return
    rng = np.random.default_rng(seed)
    for k in rng.choice(len(D1), min(3, len(D1)), replace=False):
        assert component(a, b, [D1[k]]) == overlap_component(a, b, [D1[k]])


def test_overlap_matches_a_geometric_witness():
    pb = prepare(sphere(12, 3))
    rng = np.random.default_rng(0)
    T1 = random_peeling(pb, rng)
    T2 = pulling(pb, 5)
    P = pb.points
    for s in sorted(T1.tets - T2.tets)[:6]:
        for t in sorted(T2.tets - T1.tets):
            # A random interior point of s inside t proves overlap; never seen when overlap() is False.
            w = rng.dirichlet(np.ones(4), size=300)
            q = w @ P[list(s)]
            A = np.c_[P[list(t)], np.ones(4)].T
            bary = np.linalg.solve(A, np.c_[q, np.ones(len(q))].T).T
            inside = (bary > 1e-9).all(axis=1).any()
            if inside:
                assert overlap(pb.signs, s, t)


def test_every_chromosome_verifies_in_check_mode_and_elitism_holds():
    pb = prepare(sphere(14, 2))
    cfg = GAConfig(generations=40, crossover_rate=0.5, check="all", target=None)
    pop = Population(pb, cfg, Stream(np.random.default_rng(3)))
    best = min(pop.fitness())
    for _ in range(40):
        s = pop.step()
        assert s["best"] <= best  # elitism: the best never gets worse
        best = s["best"]
        # At most one flip per non-elite child; crossovers are only counted when attempted.
        assert s["flips_23"] + s["flips_32"] <= len(pop.members) - cfg.elitism
        assert s["crossovers"] <= s["crossover_attempts"]
        assert s["distinct"] == len({frozenset(T.tets) for T in pop.members})


def test_evolve_is_reproducible_and_seed_dependent():
    X = sphere(18, 4)
    cfg = GAConfig(generations=60, crossover_rate=0.3)
    r1, r2 = evolve(X, cfg, seed=11), evolve(X, cfg, seed=11)
    assert r1.history == r2.history
    assert r1.best.tets == r2.best.tets
    r3 = evolve(X, cfg, seed=12)
    assert r3.history != r1.history


def test_evolve_is_independent_of_other_work_in_the_process():
    X = sphere(16, 5)
    cfg = GAConfig(generations=40, crossover_rate=0.3)
    r1 = evolve(X, cfg, seed=1)
    evolve(sphere(16, 6), cfg, seed=1)
    evolve(X, GAConfig(generations=10, mutation="ranking"), seed=9)
    r2 = evolve(X, cfg, seed=1)
    assert r1.history == r2.history and r1.best.tets == r2.best.tets


@pytest.mark.parametrize("n", [10, 20, 30])
def test_stacked_polytopes_reach_zero_internal_edges(n):
    r = evolve(stacked(n, n), GAConfig(), seed=0)
    assert r.internal_edges == 0 and r.tetrahedra == n - 3
    assert verify(r.best.problem, r.best.tet_array())


@pytest.mark.parametrize("k", [4, 6, 8])
def test_bi_umbrellas_reach_one_internal_edge(k):
    r = evolve(bi_umbrella(k, k), GAConfig(target=1), seed=0)
    assert r.internal_edges == 1 and r.tetrahedra == k


def test_initial_population_cycles_and_counts_distinct():
    pb = prepare(sphere(20, 1))
    s = Stream(np.random.default_rng(0))
    op = initial_population(pb, "op", 12, s)
    # Six orderings (x, y, z, each both ways), repeated: six distinct members, member i + 6 = member i.
    assert len({T.zkey for T in op}) == 6 and all(op[i].tets == op[i + 6].tets for i in range(6))
    pu = initial_population(pb, "pulling", 5, s)
    deg = pb.hull.degree
    assert [T.tetrahedra for T in pu] == sorted(T.tetrahedra for T in pu)  # highest degree first
    assert pu[0].tetrahedra == 2 * 20 - 4 - deg.max()
    pop = Population(pb, GAConfig(init="op", population=12), s)
    assert pop.stats()["distinct"] == len({frozenset(T.tets) for T in pop.members})


def test_ranking_mutation_is_observably_different_from_random(monkeypatch):
    """Same seed and settings, mutation random vs ranking: the ranked choice is made, and the runs part.

    Both runs draw the same initial population (generation-0 statistics equal);
    in the Python engine only the ranking run consults choose_ranked; in both
    engines the two runs differ from the first generation on.
    """
    calls = Counter()
    real = flips.choose_ranked

    def counting(T, kind, stream):
        calls[kind] += 1
        return real(T, kind, stream)

    monkeypatch.setattr(flips, "choose_ranked", counting)
    X = sphere(15, 3)
    for engine in ("python", "cpp"):
        runs, used = {}, {}
        for m in ("random", "ranking"):
            calls.clear()
            runs[m] = evolve(X, GAConfig(mutation=m, generations=60, target=None), seed=2, engine=engine)
            used[m] = dict(calls)
        if engine == "python":
            assert used["random"] == {}
            assert used["ranking"].get("23", 0) > 0 and used["ranking"].get("32", 0) > 0
        else:
            assert used == {"random": {}, "ranking": {}}  # the compiled loop ranks in C++
        a, b = runs["random"], runs["ranking"]
        assert a.history[0] == b.history[0]
        assert a.history[1] != b.history[1] and a.best.tets != b.best.tets
        for r in (a, b):
            assert r.best.verify()
            assert r.internal_edges < r.initial_best  # 60 generations improve on the best initial peeling


def test_config_rejects_bad_values():
    with pytest.raises(InputError):
        GAConfig(init="nope").resolved(10)
    with pytest.raises(InputError):
        GAConfig(mutation_rate=1.5).resolved(10)
    with pytest.raises(InputError):
        GAConfig(population=3, elitism=4).resolved(10)
    c = GAConfig().resolved(15)
    assert (c.population, c.generations) == (40, 300)
    assert GAConfig().resolved(16).population == 50


def test_local_search_verifies_and_respects_budget():
    X = sphere(20, 2)
    budget = 500
    r = local_search(X, budget, seed=3)
    assert r.best.verify()
    # The budget is spent (no early stop on a sphere) and overrun by at most one kick flip (kick = 2).
    assert budget <= sum(h["flips_23"] + h["flips_32"] for h in r.history) <= budget + 1
    # The start is the seed's random peeling, and descent improves on it.
    start = initial_population(prepare(X), "rp", 1, Stream(np.random.default_rng(3)))[0]
    assert r.initial_best == start.internal_edges == r.history[0]["best"]
    assert r.internal_edges < r.initial_best
    assert r.internal_edges == r.best.internal_edges == min(h["best"] for h in r.history)
    assert ga_flip_budget(GAConfig(), 30) == round(0.7 * 49 * 600)
    assert local_search(stacked(20, 1), 5000, seed=0).internal_edges == 0


def test_overlap_shortcuts_agree_with_the_radon_test_on_all_pairs():
    """Shared-face and shared-edge shortcuts give the same answer as the (2,3) crossing test."""
    import itertools

    from overlap_oracle import _EDGES, _TRIS, _overlap

    pb = prepare(sphere(9, 3))
    sg = pb.signs

    def radon(s, t):
        for u, v in ((s, t), (t, s)):
            for i, j in _EDGES:
                d, e = u[i], u[j]
                for a, b, c in _TRIS:
                    tri = (v[a], v[b], v[c])
                    if d not in tri and e not in tri and sg.crosses(*tri, d, e):
                        return True
        return False

    tets = list(itertools.combinations(range(9), 4))
    kinds = Counter()
    for s, t in itertools.combinations(tets, 2):
        r = radon(s, t)
        assert _overlap(sg, s, t) == r, (s, t)
        kinds[(len(set(s) & set(t)), r)] += 1
    # every shortcut pattern occurs both overlapping and not, so each branch is exercised
    for k in (1, 2, 3):
        assert kinds[(k, True)] > 0 and kinds[(k, False)] > 0


class _Stub:
    def __init__(self, *values):
        self.values = list(values)

    def random(self) -> float:
        return self.values.pop(0)


def test_roulette_weights_are_worst_minus_fitness_plus_one():
    pb = prepare(sphere(10, 0))
    pop = Population(pb, GAConfig(population=3), Stream(np.random.default_rng(0)))
    # Fitness 3, 5, 4 -> weights 3, 1, 2 -> cumulative 3, 4, 6 of 6.
    pop.stream = _Stub(0.0, 0.49, 0.5, 0.6, 0.66, 0.67, 0.999)
    pick = pop._roulette([3, 5, 4])
    assert [pick() for _ in range(7)] == [0, 0, 1, 1, 1, 2, 2]
    pop.stream = _Stub(0.0, 0.33, 0.34, 0.66, 0.67, 0.999)
    pick = pop._roulette([2, 2, 2])  # all equal: weight 1 each
    assert [pick() for _ in range(6)] == [0, 0, 1, 1, 2, 2]
    # With real draws the frequencies follow the weights (40 000 draws, fixed seed).
    pop.stream = Stream(np.random.default_rng(1))
    pick = pop._roulette([0, 3, 1, 3])  # weights 4, 1, 3, 1
    freq = Counter(pick() for _ in range(40_000))
    for i, w in enumerate((4, 1, 3, 1)):
        assert abs(freq[i] / 40_000 - w / 9) < 0.01


@pytest.mark.parametrize("elitism", [0, 1, 3])
def test_elitism_keeps_exactly_the_k_best_objects(elitism):
    """The K best (ties by index) pass unchanged, as the same objects; every other member is new."""
    pb = prepare(sphere(14, 4))
    cfg = GAConfig(population=8, elitism=elitism, mutation_rate=1.0, crossover_rate=0.0, target=None)
    pop = Population(pb, cfg, Stream(np.random.default_rng(5)))
    for _ in range(3):
        old = list(pop.members)
        elite = [old[i] for i in sorted(range(len(old)), key=lambda i: (old[i].internal_edges, i))[:elitism]]
        pop.step()
        assert pop.members[:elitism] == elite and all(a is b for a, b in zip(pop.members, elite))
        assert not any(any(T is o for o in old) for T in pop.members[elitism:])
        assert len(pop.members) == 8
