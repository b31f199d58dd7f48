"""Tests of the island model: topologies, migration policies, migration, stopping, seeds, executors.

The executor tests compare whole histories and tets, so any dependence on
scheduling, process or object identity makes them fail; the migration test
builds a case where only a migrant can explain the receiver's jump.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mintet.islands.archipelago import (
    ArchipelagoConfig,
    IslandSpec,
    island_configs,
    island_seed,
    run_archipelago,
)
from mintet import _core
from mintet.errors import InputError
from mintet.ga import GAConfig
from mintet.initializers import initial_population
from mintet.islands.island import ROW_COLUMNS, Island
from mintet.islands.migration import FairReplace, SelectBest
from mintet.islands.topology import TOPOLOGIES, Complete, Explicit, Random, Ring, Unconnected, sources, topology
from mintet.points import sphere, stacked
from mintet.problem import prepare
from mintet.reference.verify import verify
from mintet.rngs import Stream

SMALL = ArchipelagoConfig(interval=5, generations=20, target=None)


def _untimed(history: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "seconds"} for row in history]


def _comparable(r) -> dict:
    """Everything of a result except timings (and the rebuilt object, compared by tets)."""
    return dict(
        history=_untimed(r.history),
        tets=r.best.tet_array().tolist(),
        internal_edges=r.internal_edges,
        tetrahedra=r.tetrahedra,
        best_generation=r.best_generation,
        best_island=r.best_island,
        generations=r.generations,
        initial_best=r.initial_best,
        per_island_best=r.per_island_best,
        per_island_tets=r.per_island_tets,
        migrants_in=r.migrants_in,
    )


@pytest.fixture(scope="module")
def sphere12():
    return sphere(12, 3)


# ---------------------------------------------------------------------------
# topology
# ---------------------------------------------------------------------------


def test_ring_complete_none_edges():
    assert Ring(3).edges(0, None) == ((0, 1), (1, 2), (2, 0))
    assert Ring(2).edges(5, None) == ((0, 1), (1, 0))
    assert Ring(1).edges(0, None) == ()
    assert Complete(3).edges(0, None) == ((0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1))
    assert Unconnected(4).edges(0, None) == ()
    assert [topology(name, 3) for name in ("ring", "complete", "random", "none")] == [
        Ring(3), Complete(3), Random(3), Unconnected(3)]
    assert tuple(TOPOLOGIES) == ("ring", "complete", "random", "none")
    assert Ring(3) != Complete(3) and topology(Ring(3), 3) == Ring(3)
    with pytest.raises(InputError, match="for 4 islands"):
        topology(Ring(4), 3)


def test_explicit_edges_are_normalised_and_validated():
    assert topology([(2, 0), [0, 1], (2, 0)], 3).edges(7, None) == ((0, 1), (2, 0))
    assert Explicit(3, ((1, 2),)).edges(0, None) == ((1, 2),)
    for bad in ([(0, 3)], [(1, 1)], [(0,)], [("a", 1)], [(-1, 0)]):
        with pytest.raises(InputError):
            topology(bad, 3)
    with pytest.raises(InputError, match="unknown topology 'star'"):
        topology("star", 3)
    with pytest.raises(InputError, match="a name or a list"):
        topology(5, 3)


def test_sources_per_destination_in_source_order():
    assert sources(topology("ring", 3).edges(0, None), 3) == [(2,), (0,), (1,)]
    assert sources(topology("complete", 3).edges(0, None), 3) == [(1, 2), (0, 2), (0, 1)]
    assert sources(topology([(2, 1), (0, 1)], 3).edges(0, None), 3) == [(), (0, 2), ()]


def test_random_topology_edges():
    rng = np.random.default_rng(0)
    for k in (2, 3, 5, 8):
        seen = set()
        for epoch in range(20):
            edges = Random(k).edges(epoch, rng)
            assert len(edges) == k and all(s != d and 0 <= d < k for s, d in edges)
            assert sorted(s for s, _ in edges) == list(range(k))
            seen.add(edges)
        assert len(seen) > 1 or k == 2  # drawn anew every epoch
    assert Random(1).edges(0, rng) == ()
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    assert [Random(5).edges(e, a) for e in range(3)] == [Random(5).edges(e, b) for e in range(3)]


# ---------------------------------------------------------------------------
# configuration and seeds
# ---------------------------------------------------------------------------


def test_population_split_overrides_and_offsets():
    cfgs, offsets = island_configs(ArchipelagoConfig(), 30)
    assert [c.population for c in cfgs] == [17, 17, 16]
    assert [c.generations for c in cfgs] == [600] * 3
    assert [(c.init, c.mutation) for c in cfgs] == [("rp", "random"), ("op", "random"), ("pulling", "random")]
    cfg = ArchipelagoConfig(
        islands=(IslandSpec("op"), IslandSpec("op", "ranking", population=7), IslandSpec("pulling")),
        population=40,
        generations=9,
        target=None,
    )
    cfgs, offsets = island_configs(cfg, 12)
    assert [c.population for c in cfgs] == [14, 7, 13]
    assert offsets == [0, 14, 0]  # the second op island continues the first one's axis cycle
    assert cfgs[1].mutation == "ranking" and all(c.target is None and c.generations == 9 for c in cfgs)
    with pytest.raises(InputError):
        island_configs(ArchipelagoConfig(population=2), 12)


def test_config_validation():
    with pytest.raises(InputError):
        ArchipelagoConfig(interval=0)
    with pytest.raises(InputError):
        ArchipelagoConfig(migrants=-1)
    with pytest.raises(InputError):
        ArchipelagoConfig(islands=())
    with pytest.raises(InputError):
        island_configs(ArchipelagoConfig(islands=(IslandSpec("nope"),)), 12)
    with pytest.raises(InputError):
        run_archipelago(sphere(8, 0), SMALL, seed=0, executor="dask")


def test_island_seeds_are_stable_children_and_do_not_mutate_the_root():
    root = np.random.SeedSequence(1234)
    kids = [island_seed(root, i) for i in range(3)]
    assert root.n_children_spawned == 0
    fresh = np.random.SeedSequence(1234).spawn(3)
    for a, b in zip(kids, fresh):
        assert (a.generate_state(4) == b.generate_state(4)).all()
    assert (island_seed(1234, 2).generate_state(4) == kids[2].generate_state(4)).all()
    assert not (kids[0].generate_state(4) == kids[1].generate_state(4)).all()


# ---------------------------------------------------------------------------
# one island
# ---------------------------------------------------------------------------


def test_island_rows_budget_and_done(sphere12):
    isl = Island(sphere12, GAConfig(init="rp", population=8, generations=5, target=None), 7, index=2)
    row0 = isl.initial()
    assert tuple(row0) == ROW_COLUMNS and row0["generation"] == 0 and row0["island"] == 2
    rows = isl.evolve(10)
    assert [r["generation"] for r in rows] == [1, 2, 3, 4, 5]  # capped by the budget
    assert all(tuple(r) == ROW_COLUMNS and r["init"] == "rp" and r["mutation"] == "random" for r in rows)
    assert isl.evolve(3) == []
    edges, tets = isl.best()
    assert verify(prepare(sphere12), tets) and edges == min(r["best"] for r in [row0, *rows])
    # An island already at its target does not evolve.
    done = Island(stacked(10, 0), GAConfig(init="pulling", population=4, generations=50, target=10**6), 0)
    assert done.done() and done.evolve(5) == []


def _reference_fair_replacement(fit: list[int], elitism: int, migrants: list[int]) -> tuple[list[int], int]:
    """The policy spelled out independently: best migrant first, each against the current worst non-elite."""
    fit = list(fit)
    elite = set(sorted(range(len(fit)), key=lambda i: (fit[i], i))[:elitism])
    accepted = 0
    for m in sorted(migrants):
        cands = [i for i in range(len(fit)) if i not in elite]
        if not cands:
            break
        worst = max(cands, key=lambda i: (fit[i], i))
        if m < fit[worst]:
            fit[worst] = m
            accepted += 1
    return fit, accepted


@pytest.mark.parametrize("seed", range(6))
def test_fair_replacement_never_replaces_an_elite_nor_accepts_worse_or_equal(sphere12, seed):
    elitism = 1 + seed % 3
    isl = Island(sphere12, GAConfig(init="rp", population=8, elitism=elitism, target=None), seed)
    isl.evolve(2)
    donor = Island(sphere12, GAConfig(init=("rp", "op", "pulling")[seed % 3], population=6, target=None), 100 + seed)
    offered = donor.emigrants(6)
    pop = isl.population
    before_members = list(pop.members)
    before_fit = list(pop.fit)
    elites = pop.ranking()[:elitism]
    offered_fit = [len(t) - (12 - 3) for t in offered]  # t = e + n - 3
    want_fit, want_accepted = _reference_fair_replacement(before_fit, elitism, offered_fit)

    accepted = isl.immigrate(offered)

    after_fit = list(pop.fit)
    assert accepted == want_accepted and after_fit == want_fit
    for i in elites:
        assert pop.members[i] is before_members[i]
    changed = [i for i in range(len(after_fit)) if pop.members[i] is not before_members[i]]
    assert len(changed) == accepted
    assert all(after_fit[i] < before_fit[i] for i in changed)
    # The arrivals are reported in the next generation's row, and only there.
    rows = isl.evolve(2)
    assert [r["migrants_in"] for r in rows] == [accepted, 0]


def test_equal_and_worse_migrants_are_refused(sphere12):
    isl = Island(sphere12, GAConfig(init="rp", population=6, elitism=1, target=None), 5)
    pop = isl.population
    fit = list(pop.fit)
    worst = max(range(len(fit)), key=lambda i: (fit[i], i))
    same = pop.members[worst].tet_array().tolist()
    members = list(pop.members)
    assert isl.immigrate([same, same]) == 0
    assert all(a is b for a, b in zip(pop.members, members))


def test_better_migrants_fill_all_but_the_elite(sphere12):
    isl = Island(sphere12, GAConfig(init="op", population=6, elitism=2, target=None), 5)
    donor = Island(sphere12, GAConfig(init="pulling", population=12, target=None), 5)
    pop = isl.population
    elites = [pop.members[i] for i in pop.ranking()[:2]]
    offered = donor.emigrants(12)
    assert max(len(t) for t in offered) - 9 < min(pop.fit)  # every migrant beats every member
    assert isl.immigrate(offered) == 4
    assert all(any(m is e for m in pop.members) for e in elites)


def test_select_best_is_the_ranking_head_and_fair_replace_protects_the_elite(sphere12):
    isl = Island(sphere12, GAConfig(init="rp", population=8, target=None), 3)
    pop = isl.population
    order = pop.ranking()
    assert [T.zkey for T in SelectBest(3).select(pop)] == [pop.members[i].zkey for i in order[:3]]
    assert SelectBest(0).select(pop) == [] and len(SelectBest(20).select(pop)) == 8
    migrants = initial_population(isl.problem, "pulling", 8, Stream(np.random.default_rng(4)))
    for protect in (0, 3, 8):
        target = _core.Population(initial_population(isl.problem, "rp", 8, Stream(np.random.default_rng(3))),
                                  pop.rng.copy())
        fit = list(target.fit)
        want_fit, want = _reference_fair_replacement(fit, protect, [m.internal_edges for m in migrants])
        assert FairReplace(protect).replace(target, migrants) == want and list(target.fit) == want_fit
        assert target.migrants_in == want and target.best_ever.internal_edges == min(target.fit + [min(fit)])
    with pytest.raises(InputError):
        SelectBest(-1)
    with pytest.raises(InputError):
        FairReplace(-1)


def test_policies_and_topologies_are_objects_of_the_config(sphere12):
    """A Topology object and explicit policies give the run their names and defaults give."""
    base = run_archipelago(sphere12, SMALL, seed=2)
    same = run_archipelago(sphere12, replace(SMALL, topology=Ring(3), selection=SelectBest(1), replacement=FairReplace(1)),
                           seed=2)
    assert _comparable(same) == _comparable(base)
    two = run_archipelago(sphere12, replace(SMALL, migrants=2), seed=2)
    also = run_archipelago(sphere12, replace(SMALL, selection=SelectBest(2)), seed=2)
    assert _comparable(two) == _comparable(also) != _comparable(base)
    closed = run_archipelago(sphere12, replace(SMALL, replacement=FairReplace(10**6)), seed=2)
    assert closed.migrants_in == [0, 0, 0]  # every member protected: nothing enters


# ---------------------------------------------------------------------------
# archipelago
# ---------------------------------------------------------------------------


def test_migration_reaches_the_receiver_at_the_first_boundary():
    points = sphere(20, 0)
    interval = 3
    cfg = ArchipelagoConfig(
        islands=(IslandSpec("pulling"), IslandSpec("op")), interval=interval, generations=2 * interval, target=None
    )
    r = run_archipelago(points, cfg, seed=0)
    rows = {(h["island"], h["generation"]): h for h in r.history}
    sender_best = rows[(0, interval)]["best"]
    receiver_before = rows[(1, interval)]["best"]
    assert sender_best + 5 < receiver_before  # the case is lopsided: op starts far behind pulling
    first = rows[(1, interval + 1)]
    assert first["migrants_in"] >= 1
    assert first["best"] <= sender_best  # the migrant (kept as elite) is the receiver's new best
    assert all(h["migrants_in"] == 0 for h in r.history if h["generation"] <= interval)

    # Without a topology nothing arrives, and the first epoch is the same run.
    alone = run_archipelago(points, replace(cfg, topology="none"), seed=0)
    assert all(h["migrants_in"] == 0 for h in alone.history)
    assert r.migrants_in[1] >= 1 and alone.migrants_in == [0, 0]
    epoch1 = lambda h: [x for x in _untimed(h) if x["generation"] <= interval]
    assert epoch1(alone.history) == epoch1(r.history)
    assert {(h["island"], h["generation"]): h for h in alone.history}[(1, interval + 1)]["best"] > sender_best


@pytest.mark.parametrize("seed", [0, 1])
def test_reaching_the_target_stops_every_island_at_the_epoch_end(seed):
    interval, budget = 5, 300
    r = run_archipelago(stacked(12, seed), ArchipelagoConfig(interval=interval, generations=budget, target=0), seed=seed)
    assert r.internal_edges == 0 and r.tetrahedra == 12 - 3 and verify(prepare(stacked(12, seed)), r.best.tet_array())
    g0 = min(h["generation"] for h in r.history if h["best"] == 0)
    end = math.ceil(g0 / interval) * interval
    assert r.generations == end < budget
    for i in range(3):
        mine = [h for h in r.history if h["island"] == i]
        last = max(h["generation"] for h in mine)
        hit = [h["generation"] for h in mine if h["best"] == 0]
        # An island at the target stops at once; the others finish the epoch, then all stop.
        assert last == (hit[0] if hit else end)


def test_no_target_runs_the_whole_budget():
    r = run_archipelago(stacked(10, 0), ArchipelagoConfig(interval=4, generations=10, target=None), seed=0)
    assert r.generations == 10
    for i in range(3):
        assert [h["generation"] for h in r.history if h["island"] == i] == list(range(11))


def test_same_seed_same_result_and_different_seed_differs(sphere12):
    a = run_archipelago(sphere12, SMALL, seed=11)
    b = run_archipelago(sphere12, SMALL, seed=11)
    c = run_archipelago(sphere12, SMALL, seed=12)
    assert _comparable(a) == _comparable(b)
    assert _untimed(a.history) != _untimed(c.history)
    ss = np.random.SeedSequence(11)
    d = run_archipelago(sphere12, SMALL, seed=ss)
    e = run_archipelago(sphere12, SMALL, seed=ss)  # the SeedSequence is not consumed
    assert _comparable(d) == _comparable(e) == _comparable(a)


def test_history_callback_and_every_island_best_verifies(sphere12):
    seen = []
    r = run_archipelago(sphere12, SMALL, seed=3, on_generation=seen.append)
    assert seen == r.history
    assert [(h["island"], h["generation"]) for h in r.history[:3]] == [(0, 0), (1, 0), (2, 0)]
    assert [(h["island"], h["generation"]) for h in r.history[3:9]] == [(0, g) for g in range(1, 6)] + [(1, 1)]
    assert len(r.history) == 3 * 21
    assert all(tuple(h) == ROW_COLUMNS for h in r.history)
    problem = prepare(sphere12)
    for i, (edges, tets) in enumerate(zip(r.per_island_best, r.per_island_tets)):
        assert verify(problem, tets)
        assert edges == len(tets) - (12 - 3) == min(h["best"] for h in r.history if h["island"] == i)
    assert verify(problem, r.best.tet_array()) and r.internal_edges == min(r.per_island_best)
    assert r.best.tet_array().tolist() == r.per_island_tets[r.best_island]
    assert r.initial_best == min(h["best"] for h in r.history[:3])


# ---------------------------------------------------------------------------
# Ray
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray")
    # address="local": a bare ray.init() would join any other Ray running on this machine.
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.mark.ray
def test_ray_executor_matches_local(ray_cluster, sphere12):
    local = run_archipelago(sphere12, SMALL, seed=21, executor="local")
    remote = run_archipelago(sphere12, SMALL, seed=21, executor="ray")
    assert ray_cluster.is_initialized()  # it used the running Ray and left it running
    assert _comparable(remote) == _comparable(local)
    assert sum(local.migrants_in) > 0  # migration happened, so the comparison covers it


@pytest.mark.ray
def test_ray_executor_matches_local_with_complete_topology_and_stopping(ray_cluster):
    points = stacked(12, 0)
    cfg = ArchipelagoConfig(
        islands=(IslandSpec("rp"), IslandSpec("op", "ranking"), IslandSpec("rp", population=9)),
        topology="complete",
        interval=3,
        migrants=2,
        generations=60,
        target=0,
    )
    seed = np.random.SeedSequence(5, spawn_key=(1, 2))
    rows_local, rows_remote = [], []
    local = run_archipelago(points, cfg, seed=seed, executor="local", on_generation=rows_local.append)
    remote = run_archipelago(points, cfg, seed=seed, executor="ray", on_generation=rows_remote.append)
    assert _comparable(remote) == _comparable(local)
    assert _untimed(rows_remote) == _untimed(rows_local)


@pytest.mark.ray
def test_memetic_islands_on_ray_match_local(ray_cluster):
    from test_memetic import memetic_islands

    points = sphere(18, 8)
    cfg = memetic_islands(topology="random")
    local = run_archipelago(points, cfg, seed=12, executor="local")
    remote = run_archipelago(points, cfg, seed=12, executor="ray")
    assert _comparable(remote) == _comparable(local)


def test_importing_the_island_model_does_not_import_ray():
    import subprocess
    import sys

    code = "import sys, mintet.islands.archipelago, mintet.islands.island; sys.exit('ray' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
