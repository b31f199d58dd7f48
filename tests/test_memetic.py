"""The memetic algorithm (mintet._core.Memetic, Anneal) and memetic islands: validity, determinism, the pulling guarantee."""

from __future__ import annotations

import time

import numpy as np
import pytest

from cases import assert_valid_compiled, cpp, rng, tets_of
from mintet import _core
from mintet.errors import InputError
from mintet.ga import core_params
from mintet.initializers import pulling, random_peeling
from mintet.islands.archipelago import ArchipelagoConfig, IslandSpec, run_archipelago
from mintet.islands.migration import FairReplace
from mintet.memetic import MemeticConfig, memetic, memetic_population
from mintet.points import generate, sphere, stacked
from mintet.problem import prepare
from mintet.rngs import Stream

SMALL = MemeticConfig(population=3, improve=400, generations=6, patience=4, restart=2)


def anneal(steps: int, t_hot: float, t_cold: float, target: int) -> _core.Anneal:
    return _core.Anneal(core_params(_core.AnnealParams, steps=steps, t_hot=t_hot, t_cold=t_cold, target=target))


@pytest.mark.parametrize("kind,n", [("sphere", 25), ("stacked", 30), ("cube", None), ("cuboctahedron", None)])
def test_anneal_never_ends_worse_and_stays_valid(kind, n):
    pr = prepare(generate(kind, n, 2))
    T = random_peeling(pr, np.random.default_rng(1))
    e0 = T.internal_edges
    best, at, steps = anneal(3000, 0.8, 0.1, -1).walk(T, rng(3))
    assert steps == 3000 and 0 <= at <= steps
    assert T.internal_edges == e0  # the walk runs on a copy
    assert best.internal_edges <= e0
    assert_valid_compiled(pr, best)


def test_anneal_stops_at_the_target_and_improves_a_population():
    pr = prepare(stacked(40, 1))
    best, at, steps = anneal(10**6, 1.0, 0.1, 0).walk(pulling(pr), rng(0))
    assert best.internal_edges == 0 and steps == at < 10**6
    pop = _core.Population([random_peeling(pr, np.random.default_rng(s)) for s in range(3)], rng(1))
    before = list(pop.fit)
    row = anneal(2000, 0.6, 0.08, -1).evolve(pop)
    assert all(a <= b for a, b in zip(pop.fit, before)) and row["best"] == min(pop.fit) == pop.best_ever.internal_edges
    # Each chain ends no better than the best state it kept (a simplicial hull: no neutral flips).
    assert row["flips_32"] - row["flips_23"] <= sum(before) - sum(pop.fit) and row["flips_32"] + row["flips_23"] <= 6000
    with pytest.raises(ValueError, match="temperatures"):
        anneal(10, 0.0, 0.1, 0)


def test_the_defaults_are_the_compiled_struct_and_improve_is_sized_in_one_place():
    p = _core.MemeticParams()
    c = MemeticConfig()
    for name in ("population", "t_hot", "t_cold", "crossover_rate", "restart", "restart_hot", "patience", "target"):
        assert getattr(c, name) == getattr(p, name), name
    assert c.improve is None and p.improve < 0 and p.region_limit == _core.REGION_LIMIT
    assert c.generations is None and p.generations < 0
    sizes = (5, 30, 80, 1000, 1001, 2000, 5000, 10000, 10001, 100000)
    sized = [(p.for_n(n).improve, p.for_n(n).generations) for n in sizes]
    assert sized == [(r.improve, r.generations) for r in (MemeticConfig().resolved(n) for n in sizes)]
    # Up to n = 1000 as before (300 n steps, 200 generations); above, one anneal is capped
    # above n = 10,000 and a population's generations anneal about 9 M steps, so the run stops growing with n.
    assert sized == [(1000, 200), (3600, 200), (24000, 200), (300000, 200), (300300, 29), (600000, 15),
                     (1500000, 6), (3 * 10**6, 3), (3 * 10**6, 3), (3 * 10**6, 3)]
    assert MemeticConfig(improve=7).resolved(1000).improve == 7
    assert MemeticConfig(improve=7, generations=3).resolved(10**5).generations == 3
    assert MemeticConfig(improve=10**7).resolved(10**5).generations == 2  # never fewer than 2


def test_memetic_config_is_validated():
    for bad in (dict(population=0), dict(t_hot=0.0), dict(crossover_rate=2.0), dict(init="x"), dict(improve=-1),
                dict(patience=-1), dict(restart_hot=-1.0)):
        with pytest.raises(InputError):
            MemeticConfig(**bad).resolved(10)


def test_memetic_is_deterministic_valid_and_never_worse_than_its_start():
    P = sphere(16, 4)
    a = memetic(P, SMALL, seed=9)
    b = memetic(P, SMALL, seed=9)
    assert tets_of(a.best) == tets_of(b.best) and a.history == b.history
    assert_valid_compiled(prepare(P), a.best)
    bests = [h["best"] for h in a.history]
    assert bests[0] == a.initial_best  # so the next two lines say: never worse than its start
    assert bests == sorted(bests, reverse=True)  # the best member is never replaced
    assert bests[-1] == a.internal_edges


def test_patience_and_the_deadline_end_a_run():
    P = sphere(20, 3)
    r = memetic(P, MemeticConfig(population=3, improve=300, generations=500, patience=5, restart=0, target=None),
                seed=1)
    tail = [h["best"] for h in r.history][-6:]
    assert r.generations < 500 and len(set(tail)) == 1  # five generations without a new best, then it stopped
    late = memetic(P, SMALL, seed=1, deadline=time.monotonic() - 1)
    assert late.generations == 0 and len(late.history) == 1
    rows = []
    memetic(P, MemeticConfig(population=2, improve=200, generations=10**6, patience=10**6, target=None), seed=2,
            deadline=time.monotonic() + 0.3, callback=rows.append)
    assert 1 < len(rows) < 10**6


def test_memetic_members_stay_valid_and_distinct():
    pr = prepare(sphere(20, 5))
    cfg = MemeticConfig(population=4, improve=500, generations=8, patience=8, restart=3, target=None).resolved(20)
    algorithm, pop = memetic_population(pr, cfg, Stream(np.random.default_rng(2)))
    best = pop.best_ever.internal_edges
    for _ in range(8):
        s = algorithm.step(pop)
        assert s["best"] == min(pop.fit) and s["distinct"] == len({m.zkey for m in pop.members})
        assert pop.best_ever.internal_edges <= best  # the best member is never replaced
        best = pop.best_ever.internal_edges
        for T in pop.members:
            assert_valid_compiled(pr, T)
    assert pop.restarts >= 1 and pop.generation == 8


def test_memetic_immigration_replaces_only_the_worst_and_only_if_better():
    pr = prepare(sphere(20, 6))
    members = [random_peeling(pr, np.random.default_rng(s)) for s in range(4)]
    pop = _core.Population(members, rng(0))
    fit = list(pop.fit)
    worst = max(fit)
    bad = random_peeling(pr, np.random.default_rng(99))
    good = pulling(pr)
    assert good.internal_edges < worst
    policy = FairReplace(protect=1)
    got = policy.replace(pop, [bad] if bad.internal_edges >= worst else []) + policy.replace(pop, [good])
    assert got == 1 and pop.fit[fit.index(worst) if fit.count(worst) == 1 else 3] == good.internal_edges
    assert min(pop.fit) <= min(fit) and pop.migrants_in == 1


def memetic_islands(**over) -> ArchipelagoConfig:
    return ArchipelagoConfig(
        algorithm="memetic", islands=(IslandSpec("pulling"), IslandSpec("rp"), IslandSpec("op")), interval=2,
        memetic=SMALL, target=None, **over)


@pytest.mark.parametrize("topology", ["ring", "random", "complete", "none"])
def test_memetic_islands_same_seed_same_result(topology):
    P = sphere(18, 7)
    a = run_archipelago(P, memetic_islands(topology=topology), seed=4)
    b = run_archipelago(P, memetic_islands(topology=topology), seed=4)
    strip = lambda r: [{k: v for k, v in row.items() if k != "seconds"} for row in r.history]
    assert strip(a) == strip(b) and a.per_island_tets == b.per_island_tets
    assert_valid_compiled(prepare(P), a.best)
    pull = pulling(prepare(P)).internal_edges
    assert a.internal_edges <= pull  # the max-degree pulling is in island 0's initial population


def test_memetic_islands_reach_known_optima():
    r = run_archipelago(stacked(60, 3), memetic_islands(), seed=1)
    assert r.internal_edges == 0  # stacked polytopes: no internal edge
    r = run_archipelago(generate("cube", None), memetic_islands(), seed=1)
    assert r.tetrahedra == 5


def test_a_migrant_built_from_tets_is_a_fresh_chromosome():
    """Migrants travel as tet lists and are rebuilt: the rebuilt chromosome has canonical candidate sets."""
    pr = prepare(sphere(14, 1))
    T = pulling(pr)
    T.walk(rng(0), 20)
    U = cpp(pr, T.tet_array())
    assert tets_of(U) == tets_of(T) and sorted(U.c23().tolist()) == U.c23().tolist()


@pytest.mark.parametrize("points,improve,crossover_rate", [(sphere(20, 8), 60, 0.0), (stacked(20, 1), 0, 0.6)])
def test_a_generation_replaces_its_worst_by_distinct_kids_as_good_and_keeps_its_best(points, improve, crossover_rate):
    """The steady-state replacement, watched from outside: the best member stays, a
    changed member was one of the two worst and is no worse, and its chromosome is new."""
    # (A kid exactly as good as the worst also replaces it; distinct ties are too rare to watch.)
    pr = prepare(points)
    cfg = MemeticConfig(population=5, improve=improve, generations=40, patience=40, restart=0, target=None,
                        crossover_rate=crossover_rate).resolved(20)
    algorithm, pop = memetic_population(pr, cfg, Stream(np.random.default_rng(4)))
    replaced = attempts = 0
    for _ in range(40):
        fit, keys = list(pop.fit), [m.zkey for m in pop.members]
        keep = fit.index(min(fit))
        row = algorithm.step(pop)
        attempts += row["crossover_attempts"]
        changed = [i for i in range(5) if pop.members[i].zkey != keys[i]]
        # (keep may go only to a second kid once a first one has beaten it)
        assert (keep not in changed or min(pop.fit) < fit[keep]) and len(changed) <= 2
        two_worst = sorted(f for i, f in enumerate(fit) if i != keep)[-2]
        for i in changed:
            assert pop.fit[i] <= fit[i] and fit[i] >= two_worst and pop.members[i].zkey not in keys
        replaced += len(changed)
    assert pop.restarts == 0 and replaced > 0 and (attempts > 0) == (crossover_rate > 0)


def test_restarts_come_after_restart_stale_generations_and_need_two_members():
    pr = prepare(sphere(16, 2))
    for size, restart in ((2, 2), (4, 3)):
        cfg = MemeticConfig(population=size, improve=30, generations=30, patience=30, restart=restart,
                            target=None).resolved(16)
        algorithm, pop = memetic_population(pr, cfg, Stream(np.random.default_rng(1)))
        for _ in range(30):
            algorithm.step(pop)
        assert 1 <= pop.restarts <= pop.generation // restart


@pytest.mark.parametrize("k,seed", [(20, 3), (30, 0)])
def test_default_search_reaches_the_optimum_of_a_prism_over_a_polygon(k, seed):
    """A prism over a regular k-gon (two polygonal facets, k square ones) needs 5k/2 - 5 tets (k even; mintet exact
    certifies 45 at k = 20 and 70 at k = 30).  When neutral 2-2 flips weighed as much as a 3-2 in the anneal, these
    seeds ended one tetrahedron above it: the cold chains only re-triangulated the two k-gons."""
    from mintet.islands.solve import solve
    from mintet.solids import prism

    out = solve(prism(k), seed=seed, prove="no")
    assert out.best.tetrahedra == 5 * k // 2 - 5
    assert_valid_compiled(prepare(prism(k)), out.best)


def test_an_anneal_stops_at_its_wall_clock_deadline_and_is_unchanged_before_it():
    from mintet.chromosome import core_rng

    problem = prepare(sphere(60, 1))
    start = pulling(problem)

    def walk(steps: int, deadline: float):
        a = anneal(steps, 0.6, 0.08, -1)
        a.params.deadline = deadline
        t = time.perf_counter()
        best, _, made = a.walk(start, core_rng(np.random.default_rng(7)))
        return best, made, time.perf_counter() - t

    _, made, _ = walk(10**7, time.time() - 1)
    assert made == 0  # past its deadline a chain makes no step
    best, made, took = walk(10**9, time.time() + 0.3)  # ~10 minutes of steps, cut at 0.3 s
    assert 0 < made < 10**9 and took < 3 and best.internal_edges <= start.internal_edges
    a, made_a, _ = walk(20_000, 0)
    b, made_b, _ = walk(20_000, time.time() + 3600)
    assert made_a == made_b == 20_000 and tets_of(a) == tets_of(b)


def test_a_memetic_run_under_a_budget_stops_inside_its_anneals():
    """A child's anneal far longer than the budget ends at the deadline, not after it (the result verifies)."""
    from mintet.islands.solve import solve
    from mintet.reference.verify import verify

    problem = prepare(sphere(60, 2))
    t = time.perf_counter()
    r = solve(problem, seconds=0.5, prove="no", islands=1, memetic=MemeticConfig(population=1, improve=2 * 10**7))
    # Without the deadline inside the anneal: 14 s a member (measured); a deadline already passed: at once.
    assert 0.4 < time.perf_counter() - t < 5
    assert verify(problem, r.best.tet_array())
    with pytest.raises(InputError, match="deadline"):
        MemeticConfig(deadline=-1.0).validate()
