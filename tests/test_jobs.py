"""One job, executed: what a job stores for each method kind, and how its own failures become rows.

The ``kinds`` fixture runs every method kind once on one small set
(:data:`suite_runs.EVERY_KIND`); the tests read what each job stored.
"""

from __future__ import annotations

import dataclasses
import json
import time
from types import SimpleNamespace

import pytest

from mintet.ga import initial_population
from mintet.islands import jobs as J
from mintet.islands import methods as M
from mintet.islands.executors import one_line
from mintet.islands.jobs import execute_job
from mintet.islands.store import generations_table, read_generations_table, read_runs_table
from mintet.islands.suite import load_suite
from mintet.rngs import Stream
from suite_runs import EVERY_KIND, run_local, write_suite


@pytest.fixture(scope="module")
def kinds(tmp_path_factory):
    d = tmp_path_factory.mktemp("kinds")
    toml = write_suite(d, EVERY_KIND, "kinds.toml")
    out = d / "out"
    assert run_local(toml, out).failed == 0
    return toml, {r["method"]: r for r in read_runs_table(out).to_pylist()}, read_generations_table(out).to_pylist()


def test_every_method_kinds_row(kinds):
    toml, runs, gens = kinds
    n = 8
    for r in runs.values():
        assert r["status"] == "ok" and r["error"] is None and r["tetrahedra"] == r["best"] + n - 3 == len(r["tets"])
        assert len(r["points"]) == n and r["seconds"] >= 0 and json.loads(r["params"])
        assert r["suite"] == "kinds" and r["instance_id"] == "sphere-n8-s0" and r["kind"] == "sphere"
    p, rp = runs["pulling"], runs["rp"]
    assert (p["best_from"], p["best_generation"], p["generations"]) == ("baseline_one", 0, 0)
    assert p["best"] == p["baseline_one"] and p["baseline_best"] == p["initial_best"] <= p["baseline_one"]
    assert rp["best_from"] == "baseline_best" and rp["best"] == rp["baseline_best"] == rp["initial_best"]
    for m in ("ga", "islands", "memetic", "ls"):
        r = runs[m]
        assert r["best_from"] == "search" and r["best"] <= r["initial_best"] == r["baseline_best"]
        assert r["generations"] >= r["best_generation"] >= 0 and r["baseline_one"] is not None
        assert r["lower_bound"] is None
    assert runs["ga"]["generations"] == 3
    ex, ex0 = runs["exact"], runs["exact0"]
    assert (ex["best_from"], ex["lower_bound"]) == ("optimal", ex["best"])
    assert ex["best_generation"] is ex["generations"] is ex["initial_best"] is ex["baseline_one"] is None
    assert ex0["best_from"] == "time limit" and ex0["lower_bound"] is not None and ex0["lower_bound"] <= ex0["best"]


def test_every_method_kinds_generation_rows(kinds):
    _, runs, gens = kinds
    by: dict[str, list[dict]] = {}
    for g in gens:
        by.setdefault(g["method"], []).append(g)
    assert set(by) == {"ga", "islands", "memetic", "ls"}  # baselines and exact have none
    ga = by["ga"]
    assert [g["generation"] for g in ga] == [0, 1, 2, 3] and {g["island"] for g in ga} == {0}
    assert all(g["init"] == "rp" and g["migrants_in"] == 0 and g["seconds"] >= 0 for g in ga)
    assert all(isinstance(g["mean"], float) and g["best"] <= g["mean"] <= g["worst"] for g in ga)
    assert ga[-1]["best"] == runs["ga"]["best"] and ga[0]["best"] == runs["ga"]["initial_best"]
    isl = by["islands"]
    assert sorted({(g["island"], g["init"]) for g in isl}) == [(0, "rp"), (1, "pulling")]
    assert all(g["seconds"] is not None for g in isl)
    assert {g["island"] for g in by["memetic"]} == {0, 1, 2}
    assert all(g["job_id"] == f"sphere-n8-s0/{g['method']}" and g["n"] == 8 for g in gens)


def test_a_jobs_own_failures_are_rows(kinds, monkeypatch):
    toml, _, _ = kinds
    job = load_suite(toml).jobs()[2]  # the GA
    row, gens = execute_job(dataclasses.replace(job, error="ga: population must be at least 2"))
    assert (row["status"], row["error"], row["points"], gens) == (
        "failed", "InputError: ga: population must be at least 2", [], [])
    row, _ = execute_job(dataclasses.replace(job, method_kind="annealing"))
    assert row["error"] == "InputError: unknown method kind 'annealing'" and len(row["points"]) == 8
    assert row.get("best") is None and row["seconds"] >= 0 and row["job_id"] == job.job_id
    # An interrupt is not a failure.
    stop = dataclasses.replace(M.KINDS["ga"], run=lambda job, problem: (_ for _ in ()).throw(KeyboardInterrupt))
    monkeypatch.setitem(M.KINDS, "ga", stop)
    with pytest.raises(KeyboardInterrupt):
        execute_job(job)


class _No:
    reason = "a face in three tets"

    def __bool__(self):
        return False


def test_nothing_is_stored_that_verify_did_not_accept(kinds, monkeypatch):
    """Every kind's result passes verify once on its way to the store: a baseline's here, a search's
    inside the search (the job does not check it again).  With a verify that rejects everything,
    every job of every kind fails; with one that counts, each stored result was checked."""
    import sys

    from mintet.reference import verify as tetra

    toml, _, _ = kinds
    jobs = load_suite(toml).jobs()
    real = tetra.verify
    calls: list[str] = []

    def patch(fn):
        for mod in list(sys.modules.values()):
            if getattr(mod, "__name__", "").startswith("mintet") and getattr(mod, "verify", None) in (real, counting, rejecting):
                monkeypatch.setattr(mod, "verify", fn)

    def counting(problem, tets):
        calls.append(current)
        return real(problem, tets)

    def rejecting(problem, tets):
        return _No()

    patch(rejecting)
    for job in jobs:
        row, gens = execute_job(job)
        assert row["status"] == "failed" and gens == [], job.job_id
    J_row, _ = execute_job(jobs[0])  # a baseline: the job's own check
    assert J_row["error"] == "AssertionError: invalid tetrahedralization: a face in three tets"
    patch(counting)
    for job in jobs:
        current = job.method_kind
        assert execute_job(job)[0]["status"] == "ok", job.job_id
    assert calls.count("baseline") == 2  # one each: the job checks what the baseline built
    assert set(calls) == set(M.KIND_NAMES)  # every kind, exact too, checks its result


def test_one_line_errors():
    assert one_line(ValueError("bad\nworse")) == "ValueError: bad"
    assert one_line(ValueError("  \n")) == "ValueError" and one_line(KeyError()) == "KeyError"


def test_the_clock_records_each_rows_duration(monkeypatch):
    ticks = iter([10.0, 10.5, 12.0])
    monkeypatch.setattr(M, "time", SimpleNamespace(perf_counter=lambda: next(ticks)))
    c = M._Clock()
    c({"generation": 0})
    c()
    assert c.durations == [0.5, 1.5] and (c.at(0), c.at(1), c.at(2)) == (0.5, 1.5, None)


def test_params_are_stored_as_canonical_json(kinds):
    """Sorted keys: the same parameters give the same bytes, whatever order the suite listed them in."""
    toml, runs, _ = kinds
    for r in runs.values():
        assert r["params"] == json.dumps(json.loads(r["params"]), sort_keys=True)
    ga = next(j for j in load_suite(toml).jobs() if j.method == "ga")
    assert list(ga.params) != sorted(ga.params)  # so the order is the store's doing


def test_a_baselines_best_is_the_best_of_the_gas_first_population(kinds):
    import numpy as np

    from mintet.problem import prepare

    toml, runs, _ = kinds
    rp = runs["rp"]
    problem = prepare(np.array(rp["points"]))
    p = json.loads(rp["params"])
    members = initial_population(problem, "rp", p["population"], Stream(np.random.default_rng(rp["method_seed"])))
    sizes = [T.internal_edges for T in members]
    assert min(sizes) < max(sizes)  # so the best is a choice
    assert (rp["baseline_one"], rp["baseline_best"], rp["best"]) == (sizes[0], min(sizes), min(sizes))
    pulling = runs["pulling"]
    assert pulling["baseline_best"] <= pulling["baseline_one"] == pulling["best"]


def test_an_island_jobs_baseline_is_the_best_one_draw_of_its_initializers(kinds):
    import numpy as np

    from mintet.problem import prepare

    _, runs, _ = kinds
    r = runs["islands"]
    problem = prepare(np.array(r["points"]))
    one = {init: M.one_baseline(problem, init, r["method_seed"]).internal_edges for init in ("rp", "pulling")}
    assert one["rp"] != one["pulling"] and r["baseline_one"] == min(one.values())
    m = runs["memetic"]
    inits = sorted({s["init"] for s in json.loads(m["params"])["islands"]})
    assert m["baseline_one"] == min(M.one_baseline(problem, i, m["method_seed"]).internal_edges for i in inits)


def test_a_local_search_logs_one_island(kinds):
    _, _, gens = kinds
    ls = [g for g in gens if g["method"] == "ls"]
    assert ls and {g["island"] for g in ls} == {0} and {g["init"] for g in ls} == {"rp"}


def test_a_rows_seconds_are_the_jobs_own(kinds):
    toml, _, _ = kinds
    job = load_suite(toml).jobs()[2]
    for j in (job, dataclasses.replace(job, method_kind="annealing")):
        t0 = time.perf_counter()
        row, _ = execute_job(j)
        assert 0 <= row["seconds"] <= time.perf_counter() - t0


def test_exact_jobs_default_to_a_minute(kinds, monkeypatch):
    import mintet.exact

    toml, _, _ = kinds
    job = next(j for j in load_suite(toml).jobs() if j.method == "exact")
    seen = []

    def fake(problem, time_limit):
        seen.append(time_limit)
        raise ValueError("stop here")

    monkeypatch.setattr(mintet.exact, "solve_exact", fake)
    params = {k: v for k, v in job.params.items() if k != "time_limit"}
    row, _ = execute_job(dataclasses.replace(job, params=params))
    assert seen == [60] and row["error"] == "ValueError: stop here"


def test_a_generation_row_of_a_history_without_population_statistics(kinds):
    """A row with only a generation and a best (a search without a population) stores nulls, not zeros."""
    toml, _, _ = kinds
    job = load_suite(toml).jobs()[2]
    row, other = generations_table([J._gen_row(job, {"generation": 4, "best": 7, "island": 0, "init": "rp",
                                                      "seconds": 0.5}),
                                     J._gen_row(job, {"generation": 0, "best": 7, "mean": 8, "island": 1})]).to_pylist()
    assert (row["generation"], row["best"], row["island"], row["init"], row["seconds"]) == (4, 7, 0, "rp", 0.5)
    assert row["mean"] is row["worst"] is row["distinct"] is row["flips_23"] is None and row["migrants_in"] == 0
    assert (row["job_id"], row["n"], row["method"]) == (job.job_id, job.n, job.method)
    assert other["mean"] == 8.0 and isinstance(other["mean"], float) and other["init"] is None

