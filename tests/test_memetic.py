"""The memetic algorithm and memetic islands: validity, determinism, the pulling guarantee, both engines."""

from __future__ import annotations

import numpy as np
import pytest

from mintet.islands.archipelago import ArchipelagoConfig, IslandSpec, run_archipelago
from mintet.islands.topology import random_edges, topology_edges
from mintet.engine import chromosome, core, core_rng
from mintet.errors import InputError
from mintet.initializers import pulling, random_peeling
from mintet.memetic import MemeticConfig, MemeticPopulation, anneal, memetic
from mintet.points import generate, sphere, stacked
from mintet.problem import prepare
from mintet.rngs import Stream
from mintet.tetra import verify

SMALL = MemeticConfig(population=3, improve=400, generations=6, patience=4, restart=2)


def _stream(seed: int) -> Stream:
    return Stream(np.random.default_rng(seed))


@pytest.mark.parametrize("engine", ["cpp", "python"])
@pytest.mark.parametrize("kind,n", [("sphere", 25), ("stacked", 30), ("cube", None), ("cuboctahedron", None)])
def test_anneal_never_ends_worse_and_stays_valid(engine, kind, n):
    pr = prepare(generate(kind, n, 2))
    start = random_peeling(pr, np.random.default_rng(1)).tets
    T = chromosome(pr, start, engine)
    e0 = T.internal_edges
    if engine == "cpp":
        best, at, steps = core().anneal(T, core_rng(np.random.default_rng(3)), 3000, 0.8, 0.1, -1)
        assert steps == 3000 and 0 <= at <= steps
        assert T.internal_edges == e0  # the compiled anneal walks a copy
    else:
        best, n23, n32 = anneal(T, _stream(3), 3000, 0.8, 0.1, None)
        # (2-2 and 4-4 flips, on the polygonal solids, change no internal-edge count.)
        assert n23 + n32 <= 3000 and n32 - n23 == e0 - T.internal_edges
    assert best.internal_edges <= e0
    v = verify(pr, best.tet_array())
    assert v.ok, v.reason


@pytest.mark.parametrize("engine", ["cpp", "python"])
def test_anneal_stops_at_the_target(engine):
    pr = prepare(stacked(40 if engine == "cpp" else 16, 1))
    T = chromosome(pr, pulling(pr).tets, engine)
    if engine == "cpp":
        best, at, steps = core().anneal(T, core_rng(np.random.default_rng(0)), 10**6, 1.0, 0.1, 0)
        assert best.internal_edges == 0 and steps == at < 10**6
    else:
        best, _, _ = anneal(T, _stream(0), 10**6, 1.0, 0.1, 0)
        assert best.internal_edges == 0


@pytest.mark.parametrize("engine", ["cpp", "python"])
def test_memetic_is_deterministic_valid_and_never_worse_than_its_start(engine):
    P = sphere(16, 4)
    cfg = SMALL if engine == "cpp" else MemeticConfig(population=2, improve=200, generations=3, patience=3, restart=2)
    a = memetic(P, cfg, seed=9, engine=engine)
    b = memetic(P, cfg, seed=9, engine=engine)
    assert sorted(a.best.tets) == sorted(b.best.tets) and a.history == b.history
    assert a.best.verify().ok
    bests = [h["best"] for h in a.history]
    assert bests[0] == a.initial_best  # so the next two lines say: never worse than its start
    assert bests == sorted(bests, reverse=True)  # the best member is never replaced
    assert bests[-1] == a.internal_edges


def test_memetic_members_stay_valid_and_distinct_with_check_all():
    pr = prepare(sphere(20, 5))
    cfg = MemeticConfig(population=4, improve=500, generations=8, patience=8, restart=3, check="all",
                        target=None)
    pop = MemeticPopulation(pr, cfg, _stream(2), engine="cpp")
    best = pop.best_ever.internal_edges
    for _ in range(8):
        s = pop.step()
        assert s["best"] == min(pop.fit) and s["distinct"] == len({m.zkey for m in pop.members})
        assert pop.best_ever.internal_edges <= best  # the best member is never replaced
        best = pop.best_ever.internal_edges


def test_memetic_immigration_replaces_only_the_worst_and_only_if_better():
    pr = prepare(sphere(20, 6))
    members = [chromosome(pr, random_peeling(pr, np.random.default_rng(s)).tets, "cpp") for s in range(4)]
    cfg = MemeticConfig(population=4, improve=1, generations=0, target=None)
    pop = MemeticPopulation(pr, cfg, _stream(0), members, engine="cpp")
    fit = list(pop.fit)
    worst = max(fit)
    bad = chromosome(pr, random_peeling(pr, np.random.default_rng(99)).tets, "cpp")
    good = chromosome(pr, pulling(pr).tets, "cpp")
    assert good.internal_edges < worst
    got = pop.immigrate([bad] if bad.internal_edges >= worst else []) + pop.immigrate([good])
    assert got >= 1 and min(pop.fit) <= min(fit) and good.internal_edges in pop.fit


def test_memetic_config_is_validated():
    for bad in (dict(population=0), dict(t_hot=0.0), dict(crossover_rate=2.0), dict(init="x"), dict(improve=-1)):
        with pytest.raises(InputError):
            MemeticConfig(**bad).resolved(10)
    assert [MemeticConfig().resolved(n).improve for n in (5, 30, 80, 1000)] == [1000, 3600, 24000, 300000]


def test_random_topology_edges():
    rng = np.random.default_rng(0)
    for k in (2, 3, 5, 8):
        for _ in range(20):
            edges = random_edges(rng, k)
            assert len(edges) == k and all(s != d and 0 <= d < k for s, d in edges)
            assert sorted(s for s, _ in edges) == list(range(k))
    assert random_edges(rng, 1) == ()
    assert topology_edges("random", 3) == topology_edges("complete", 3)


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
    assert a.best.verify().ok
    pull = pulling(prepare(P)).internal_edges
    assert a.internal_edges <= pull  # the max-degree pulling is in island 0's initial population


def test_memetic_islands_reach_known_optima():
    r = run_archipelago(stacked(60, 3), memetic_islands(), seed=1)
    assert r.internal_edges == 0  # stacked polytopes: no internal edge
    r = run_archipelago(generate("cube", None), memetic_islands(), seed=1)
    assert r.tetrahedra == 5
