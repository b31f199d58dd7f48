"""The paper's GA (mintet._core.GA) and its peer, the local search: elitism, roulette, determinism, known optima.

The algorithm objects are exercised on compiled populations: the K best lead
every generation unchanged, the roulette's frequencies follow worst - e + 1,
a crossover gives two children, every member verifies; runs are functions of
their seed; stacked polytopes and bi-umbrellas reach their known optima;
GAConfig reads its defaults from the compiled GAParams.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import fields

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cases
from cases import SLOW_OK, assert_valid_compiled, cpp, problem_of, problems, rng, seeds, tets_of
from mintet import _core
from mintet.chromosome import core_rng
from mintet.errors import InputError
from mintet.ga import GAConfig, core_params, evolve
from mintet.initializers import initial_population
from mintet.localsearch import ga_flip_budget, local_search
from mintet.points import bi_umbrella, sphere, stacked
from mintet.problem import prepare
from mintet.reference.verify import verify
from mintet.rngs import Stream


def population(pr, init: str, size: int, seed: int) -> _core.Population:
    """The initial population a GA run with ``seed`` starts from (and its generator)."""
    stream = Stream(np.random.default_rng(seed))
    members = initial_population(pr, init, size, stream)
    return _core.Population(members, core_rng(stream.rng))


def ga(**values) -> _core.GA:
    return _core.GA(core_params(_core.GAParams, **values))


# ---------------------------------------------------------------------------
# settings
# ---------------------------------------------------------------------------


def test_the_defaults_are_the_compiled_structs():
    p = _core.GAParams()
    c = GAConfig()
    assert (c.crossover_rate, c.elitism, c.mutation_rate, c.flip_rate, c.target) == (
        p.crossover_rate, p.elitism, p.mutation_rate, p.flip_rate, p.target)
    assert c.mutation == ("ranking" if p.ranking else "random") and p.region_limit == _core.REGION_LIMIT
    # The paper's size-dependent defaults, computed in one place.
    assert [(p.for_n(n).population, p.for_n(n).generations) for n in (10, 15, 16, 30)] == [
        (40, 200), (40, 300), (50, 320), (50, 600)]
    assert (GAConfig().resolved(15).population, GAConfig().resolved(15).generations) == (40, 300)
    assert GAConfig().resolved(16).population == 50
    given = GAConfig(generations=7, population=9, elitism=2, crossover_rate=0.25, mutation="ranking", target=None)
    q = given.params()
    assert (q.generations, q.population, q.elitism, q.crossover_rate, q.ranking, q.target) == (7, 9, 2, 0.25, True, -1)
    assert GAConfig().params().generations == -1 and GAConfig().sized(12).generations == 240
    assert [f.name for f in fields(GAConfig)][:2] == ["generations", "population"]


def test_config_rejects_bad_values():
    for bad in (dict(init="nope"), dict(mutation_rate=1.5), dict(population=3, elitism=4), dict(mutation="best"),
                dict(check="some"), dict(generations=-1), dict(population=0), dict(elitism=-1)):
        with pytest.raises(InputError):
            GAConfig(**bad).resolved(10)
    with pytest.raises(InputError, match="elitism must be in 0..population"):
        GAConfig(elitism=41).resolved(10)  # the filled-in population (40) is checked too
    with pytest.raises(ValueError, match="rates"):
        ga(crossover_rate=1.5)


# ---------------------------------------------------------------------------
# one generation
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("elitism", [0, 1, 3])
def test_a_generation_keeps_exactly_the_k_best(elitism):
    """The K best (ties by index) lead the next generation unchanged, as the same objects; with mutation
    rate 1 and no crossover every other child is a flipped copy, so none equals a member it came from."""
    pr = problem_of("sphere", 14, 4)
    pop = population(pr, "rp", 8, 5)
    algorithm = ga(elitism=elitism, mutation_rate=1.0, crossover_rate=0.0, target=-1)
    for _ in range(3):
        old, fit = pop.members, list(pop.fit)
        order = sorted(range(len(fit)), key=lambda i: (fit[i], i))
        elite = [old[i].zkey for i in order[:elitism]]
        algorithm.step(pop)
        now = [T.zkey for T in pop.members]
        assert now[:elitism] == elite and not set(now[elitism:]) & {T.zkey for T in old} and len(now) == 8
        assert pop.ranking() == sorted(range(8), key=lambda i: (pop.fit[i], i))


def test_the_roulette_weights_are_worst_minus_fitness_plus_one():
    """No crossover, no mutation, no elitism: the next generation is a roulette draw of copies, so the
    frequencies of the members' keys show the weights worst - e + 1."""
    pr = problem_of("sphere", 14, 2)
    members = population(pr, "rp", 8, 0).members
    fit = [T.internal_edges for T in members]
    assert len(set(fit)) > 2
    weights = [max(fit) - e + 1 for e in fit]
    key_weight = Counter()
    for T, w in zip(members, weights):
        key_weight[T.zkey] += w
    seen = Counter()
    draws = 0
    algorithm = ga(elitism=0, mutation_rate=0.0, crossover_rate=0.0, target=-1)
    for seed in range(600):
        pop = _core.Population([T.copy() for T in members], rng(seed))
        algorithm.step(pop)
        seen.update(T.zkey for T in pop.members)
        draws += 8
    total = sum(weights)
    for key, w in key_weight.items():
        assert abs(seen[key] / draws - w / total) < 0.02, (w, total, seen[key] / draws)


def test_a_crossover_gives_two_children():
    pr = problem_of("sphere", 14, 3)
    for elitism, attempts in ((0, 4), (1, 4), (2, 3)):
        pop = population(pr, "rp", 8, 7)
        assert ga(elitism=elitism, mutation_rate=0.0, crossover_rate=1.0).step(pop)["crossover_attempts"] == attempts


@settings(database=None, max_examples=10, **SLOW_OK)
@given(pr=problems(), seed=seeds, ranking=st.booleans())
def test_generations_keep_the_best_and_stay_valid(pr, seed, ranking):
    pop = population(pr, "rp", 12, seed)
    algorithm = ga(crossover_rate=0.3, ranking=ranking, target=-1)
    prev = min(pop.fit)
    for _ in range(30):
        s = algorithm.step(pop)
        assert s["best"] == min(pop.fit) <= prev  # elitism: the best survives every generation
        assert s["worst"] == max(pop.fit) and s["mean"] == pytest.approx(sum(pop.fit) / len(pop.fit))
        assert s["distinct"] == len({frozenset(tets_of(T)) for T in pop.members})
        # At most one flip per non-elite child; crossovers are only counted when attempted.
        assert s["flips_23"] + s["flips_32"] <= len(pop.members) - 1 and s["crossovers"] <= s["crossover_attempts"]
        prev = s["best"]
    for T in pop.members:
        assert_valid_compiled(pr, T)
    assert pop.best_ever.internal_edges <= prev and pop.generation == 30


def test_evolve_runs_to_the_budget_or_the_target_and_stops_on_request():
    pr = problem_of("sphere", 12, 1)
    pop = population(pr, "rp", 6, 0)
    assert ga(generations=0, target=-1).evolve(pop) == [] and pop.generation == 0  # a budget of 0, not the default
    algorithm = ga(generations=25, target=-1)
    assert len(algorithm.evolve(pop, 10)) == 10 and pop.generation == 10
    rows = algorithm.evolve(pop)
    assert [r["generation"] for r in rows] == list(range(11, 26)) and algorithm.evolve(pop) == []
    seen = []
    rows = ga(generations=50, target=-1).evolve(pop, -1, lambda row: seen.append(row) or len(seen) == 3)
    assert rows == seen and len(rows) == 3 and pop.generation == 28
    stacked_pr = prepare(stacked(12, 0))
    pop = population(stacked_pr, "rp", 10, 0)
    rows = ga(target=0).evolve(pop)  # the budget is 20 n, unset sizes being resolved for the population's n
    assert pop.best_ever.internal_edges == 0 and rows[-1]["best"] == 0 and len(rows) < 240
    assert ga(target=0).done(pop) and ga(target=0).evolve(pop) == []


# ---------------------------------------------------------------------------
# runs
# ---------------------------------------------------------------------------


def test_evolve_is_reproducible_and_seed_dependent():
    X = sphere(18, 4)
    cfg = GAConfig(generations=60, crossover_rate=0.3)
    r1, r2 = evolve(X, cfg, seed=11), evolve(X, cfg, seed=11)
    assert r1.history == r2.history and tets_of(r1.best) == tets_of(r2.best)
    assert r1.history[0]["generation"] == 0 and len(r1.history) == r1.generations + 1 == 61
    assert evolve(X, cfg, seed=12).history != r1.history


def test_evolve_is_independent_of_other_work_in_the_process():
    X = sphere(16, 5)
    cfg = GAConfig(generations=40, crossover_rate=0.3)
    r1 = evolve(X, cfg, seed=1)
    evolve(sphere(16, 6), cfg, seed=1)
    evolve(X, GAConfig(generations=10, mutation="ranking"), seed=9)
    r2 = evolve(X, cfg, seed=1)
    assert r1.history == r2.history and tets_of(r1.best) == tets_of(r2.best)


def test_check_all_verifies_every_member_and_the_callback_sees_every_row():
    rows = []
    r = evolve(sphere(14, 2), GAConfig(generations=40, crossover_rate=0.5, check="all", target=None), seed=3,
               callback=rows.append)
    assert rows == r.history and len(rows) == 41
    assert [h["best"] for h in rows] == sorted((h["best"] for h in rows), reverse=True)


@pytest.mark.parametrize("kind,n", [("sphere", 30), ("stacked", 40), ("cube", None), ("cuboctahedron", None)])
def test_searches_are_deterministic_and_verified(kind, n):
    pr = problem_of(kind, n, 3)
    a = evolve(pr, GAConfig(init="rp", generations=60), seed=11)
    b = evolve(pr, GAConfig(init="rp", generations=60), seed=11)
    assert tets_of(a.best) == tets_of(b.best) and a.history == b.history
    assert verify(pr, a.best.tet_array()).ok
    c = local_search(pr, 3000, init="rp", seed=11)
    d = local_search(pr, 3000, init="rp", seed=11)
    assert tets_of(c.best) == tets_of(d.best) and c.history == d.history
    assert verify(pr, c.best.tet_array()).ok
    # The descent reports its best state, better than its start (a random peeling is far from optimal here).
    bests = [h["best"] for h in c.history]
    assert bests[0] == c.initial_best and c.internal_edges == c.best.internal_edges == min(bests) < c.initial_best


@pytest.mark.parametrize("n", [10, 20, 30])
def test_stacked_polytopes_reach_zero_internal_edges(n):
    r = evolve(stacked(n, n), GAConfig(), seed=0)
    assert r.internal_edges == 0 and r.tetrahedra == n - 3
    assert verify(prepare(stacked(n, n)), r.best.tet_array())


@pytest.mark.parametrize("k", [4, 6, 8])
def test_bi_umbrellas_reach_one_internal_edge(k):
    r = evolve(bi_umbrella(k, k), GAConfig(target=1), seed=0)
    assert r.internal_edges == 1 and r.tetrahedra == k


def test_ranking_mutation_is_observably_different_from_random():
    """Same seed and settings, mutation random vs ranking: the same initial population, then the runs part."""
    X = sphere(15, 3)
    a, b = (evolve(X, GAConfig(mutation=m, generations=60, target=None), seed=2) for m in ("random", "ranking"))
    assert a.history[0] == b.history[0]
    assert a.history[1] != b.history[1] and tets_of(a.best) != tets_of(b.best)
    for r in (a, b):
        assert verify(prepare(X), r.best.tet_array())
        assert r.internal_edges < r.initial_best  # 60 generations improve on the best initial peeling


# ---------------------------------------------------------------------------
# the local search
# ---------------------------------------------------------------------------


def test_local_search_verifies_and_respects_budget():
    X = sphere(20, 2)
    budget = 500
    rows = []
    r = local_search(X, budget, seed=3, callback=rows.append)
    assert rows == r.history and verify(prepare(X), r.best.tet_array())
    # The budget is spent (no early stop on a sphere) and overrun by at most one kick flip (kick = 2).
    assert budget <= sum(h["flips_23"] + h["flips_32"] for h in r.history) <= budget + 1
    # One row per block of 35 flips, the last one for the rest.
    assert [h["generation"] for h in r.history] == list(range(len(r.history))) and len(r.history) - 1 == -(-budget // 35)
    # The start is the seed's random peeling, and descent improves on it.
    start = initial_population(prepare(X), "rp", 1, Stream(np.random.default_rng(3)))[0]
    assert r.initial_best == start.internal_edges == r.history[0]["best"]
    assert r.internal_edges < r.initial_best
    assert r.internal_edges == r.best.internal_edges == min(h["best"] for h in r.history)
    first = next(h["generation"] for h in r.history if h["best"] == r.internal_edges)
    assert r.best_generation == first
    assert ga_flip_budget(GAConfig(), 30) == round(0.7 * 49 * 600)
    assert local_search(stacked(20, 1), 5000, seed=0).internal_edges == 0


def test_local_search_settings_default_to_the_compiled_struct():
    X = sphere(16, 1)
    p = _core.LocalSearchParams()
    a = local_search(X, 400, seed=2)
    b = local_search(X, 400, seed=2, kick=p.kick, restart=p.restart, block=p.block, target=p.target)
    assert a.history == b.history and len(a.history) - 1 == -(-400 // p.block)
    c = local_search(X, 400, seed=2, block=100, kick=4)
    assert len(c.history) - 1 <= 5 and c.history != a.history
    with pytest.raises(ValueError, match="block"):
        local_search(X, 400, seed=2, block=0)


def test_one_chromosome_in_several_places_keeps_the_elite():
    """ordered peeling cycles six orders over the population, so one object fills several places; a
    retired copy of it must not be recycled while another place still holds it (the elite would change)."""
    pr = problem_of("sphere", 20, 1)
    A = cases.pulling(pr)
    members = [cpp(pr, A.tets)] * 3 + [cpp(pr, cases.random_peeling(pr, np.random.default_rng(1)).tets)] * 3
    held = [T.tet_array().tolist() for T in members]
    pop = _core.Population(members, rng(0))
    algorithm = ga(elitism=1, mutation_rate=1.0, crossover_rate=0.3, target=-1)
    for _ in range(60):
        elite = pop.members[pop.ranking()[0]].tet_array().tolist()
        best = min(pop.fit)
        algorithm.step(pop)
        assert pop.members[0].tet_array().tolist() == elite and pop.fit[0] == best
    assert [T.tet_array().tolist() for T in members] == held  # what Python holds is never changed


@pytest.mark.parametrize("init", ["op", "pulling"])
def test_a_chromosome_in_several_places_evolves_as_separate_copies(init):
    """op / pulling populations repeat one object in several places.  Each Python-to-C++ conversion
    has its own control block, so a use count cannot see the other places: were the storage of a
    retired member recycled while another place held it, one mutation would change several members.
    The run must be the one from distinct copies of the same members."""
    pr = prepare(sphere(15, 0))
    shared = initial_population(pr, init, 40, Stream(np.random.default_rng(7)))
    assert len({id(T) for T in shared}) < len(shared)
    runs = []
    for members in (shared, [T.copy() for T in shared]):
        pop = _core.Population(members, core_rng(np.random.default_rng(3)))
        rows = ga(generations=6).evolve(pop)
        runs.append(([r["distinct"] for r in rows], [r["mean"] for r in rows], tets_of(pop.best_ever)))
    assert runs[0] == runs[1]


@pytest.mark.parametrize("init", ["rp", "op"])
def test_children_made_when_needed_equal_children_made_at_once(init):
    """evolve makes a mutated child only when it is chosen as a parent, kept as the best or asked for,
    in its parent's storage when nobody else holds the parent (ARCHITECTURE.md, "Children made when needed");
    taking every member after each generation makes them all at once.  Both runs must be the same, the
    fitness and distinct counts those of the chromosomes made, and what Python held left unchanged."""
    pr = prepare(sphere(20, 2))
    runs = []
    for at_once in (False, True):
        pop = population(pr, init, 16, 5)
        held = pop.members
        before = [tets_of(T) for T in held]
        algorithm = ga(generations=80, crossover_rate=0.3, target=-1)
        if at_once:
            rows = []
            for _ in range(80):
                rows.append(algorithm.step(pop))
                assert rows[-1]["distinct"] == len({frozenset(tets_of(T)) for T in pop.members})
        else:
            rows = algorithm.evolve(pop)
        assert [tets_of(T) for T in held] == before
        members = pop.members
        assert list(pop.fit) == [T.internal_edges for T in members]
        for T in members:
            assert_valid_compiled(pr, T)
        runs.append((rows, [tets_of(T) for T in members], tets_of(pop.best_ever)))
    assert runs[0] == runs[1] and len(runs[0][0]) == 80
