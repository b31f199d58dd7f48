"""The asynchronous archipelago: the migrant board's promises, and runs on Ray that stay valid.

Its results are not reproducible by design, so the tests assert what holds for
every schedule: every island's best is a valid tetrahedralization, the result
is the best island's, the target and the deadline stop every island, and the
board hands each island each posting of its sources at most once.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from mintet.islands.archipelago import ArchipelagoConfig, IslandSpec
import mintet.islands.asynchronous as A
from mintet.islands.asynchronous import MigrantBoard, run_async
from mintet.points import sphere, stacked, write_points
from mintet.problem import prepare
from mintet.reference.verify import verify
from report_rows import run_main


def test_the_board_delivers_each_posting_once_latest_only_in_source_order():
    b = MigrantBoard(3)
    b.post(0, [["a0"]], [{"island": 0}], False)
    b.post(2, [["c0"]], [], False)
    b.post(0, [["a1"], ["a1'"]], [{"island": 0, "g": 1}], False)  # replaces a0: a slow reader gets no backlog
    assert b.take(1, [2, 0]) == ([["c0"], ["a1"], ["a1'"]], False)
    assert b.take(1, [2, 0]) == ([], False)
    assert b.take(2, [0]) == ([["a1"], ["a1'"]], False)  # every destination has its own view
    b.post(2, [["c1"]], [], True)  # island 2 reached the target: everyone is told to stop
    assert b.take(1, [0, 2]) == ([["c1"]], True)
    assert b.rows() == [{"island": 0}, {"island": 0, "g": 1}] and b.rows() == []


def test_the_driver_island_records_its_rows_at_once_and_keeps_its_emigrants_until_the_board_exists():
    posted, recorded = [], []
    board = type("Board", (), {"post": type("M", (), {"remote": staticmethod(lambda *a: posted.append(a))})()})()
    lead = A._DriverIsland(None, (), recorded.extend)
    lead._post(0, [["e0"]], [{"g": 0}], False)
    lead._post(0, [["e1"]], [{"g": 1}], True)
    assert recorded == [{"g": 0}, {"g": 1}]  # its rows are the run's history as they happen
    assert lead._take(0, [1]) == ([], False) and posted == []  # no board yet: it migrates with nobody
    lead.connect(board)
    assert posted == [(0, [["e1"]], [], True)]  # the latest emigrants, and that it reached the target
    lead._post(0, [["e2"]], [{"g": 2}], False)
    assert posted[-1] == (0, [["e2"]], [], False) and recorded[-1] == {"g": 2}


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def _valid(points, result) -> None:
    pr = prepare(points)
    for tets in result.per_island_tets:
        assert verify(pr, np.asarray(tets, dtype=np.int64))
    assert result.internal_edges == min(result.per_island_best) == result.best.internal_edges
    assert result.tetrahedra == result.internal_edges + pr.n - 3


@pytest.mark.ray
def test_async_islands_are_valid_and_the_target_stops_them_all(ray_local):
    points = stacked(14, 3)  # a stacked polytope: the optimum is 0 internal edges
    cfg = ArchipelagoConfig(islands=(IslandSpec("rp"), IslandSpec("op"), IslandSpec("pulling")),
                            topology="complete", interval=2, generations=10**6, target=0)
    rows: list[dict] = []
    r = run_async(points, cfg, seed=4, on_generation=rows.append)
    _valid(points, r)
    assert r.internal_edges == 0  # a stacked polytope is found, and the board stopped the rest
    assert r.generations < 10**6
    assert sorted({row["island"] for row in rows}) == [0, 1, 2]
    assert sum(row["generation"] == 0 for row in rows) == 3 and len(rows) == len(r.history)


@pytest.mark.ray
def test_the_driver_island_runs_island_0_here_and_the_others_as_actors(ray_local, monkeypatch):
    here = []
    real = A._loop
    monkeypatch.setattr(A, "_loop", lambda isl, i, *a: here.append(i) or real(isl, i, *a))  # this process only
    points = stacked(14, 3)
    cfg = ArchipelagoConfig(islands=(IslandSpec("rp"), IslandSpec("op"), IslandSpec("pulling")),
                            topology="complete", interval=2, generations=10**6, target=0)
    rows: list[dict] = []
    r = run_async(points, cfg, seed=4, on_generation=rows.append, driver_island=True)
    _valid(points, r)
    assert here == [0] and r.internal_edges == 0 and len(r.per_island_best) == 3
    assert sorted({row["island"] for row in rows}) == [0, 1, 2] and sum(row["generation"] == 0 for row in rows) == 3
    here.clear()
    run_async(points, cfg, seed=4, driver_island=None)  # Ray runs already: no private start, no driver island
    assert here == []


@pytest.mark.ray
def test_async_memetic_islands_end_at_the_deadline(ray_local):
    points = sphere(24, 2)
    from dataclasses import replace

    from mintet.memetic import MemeticConfig

    mem = replace(MemeticConfig(population=4), generations=10**9, patience=10**9)
    cfg = ArchipelagoConfig(islands=(IslandSpec("pulling"), IslandSpec("pulling")), topology="ring", interval=1,
                            generations=10**9, target=0, algorithm="memetic", memetic=mem)
    r = run_async(points, cfg, seed=9, deadline=time.monotonic() + 3)
    _valid(points, r)  # without the deadline this run would not end
    assert r.generations < 10**9


def test_async_is_only_for_the_island_methods(tmp_path, capsys):
    f = tmp_path / "p.csv"
    write_points(f, sphere(12, 0))
    assert run_main(["solve", str(f), "--method", "ga", "--async"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the asynchronous archipelago runs the island methods (memetic, islands), not ga" in err
