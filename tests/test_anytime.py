"""One anneal over a time budget (mintet.anytime): a chain cut into pieces, verified, never worse; solve's choice."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from mintet import _core
from mintet.anytime import STEPS_PER_SECOND, timed_anneal
from mintet.chromosome import core_rng
from mintet.cli.main import main
from mintet.errors import InputError
from mintet.initializers import pulling, random_peeling
from mintet.islands.solve import (CHAIN_MIN_N, COUNTED_MIN_N, DEFAULT_ISLANDS, MIN_STEPS_PER_POINT, TOTAL_POPULATION,
                                  one_chain, solve)
from mintet.memetic import MemeticConfig
from mintet.points import sphere, stacked, write_points
from mintet.problem import prepare
from mintet.reference.verify import verify


def _anneal(steps: int, t: float) -> _core.Anneal:
    a = _core.Anneal(_core.AnnealParams())
    a.params.steps, a.params.t_hot, a.params.t_cold, a.params.target = steps, t, t, -1
    return a


def _tets(T) -> list:
    return sorted(map(tuple, np.sort(T.tet_array(), axis=1).tolist()))


def test_a_chain_cut_into_pieces_walks_as_one_and_returns_copies():
    """At a constant temperature the pieces of a chain make exactly the flips of one long walk."""
    problem = prepare(sphere(40, 3))
    start = pulling(problem)
    one, rng1 = start.copy(), core_rng(np.random.default_rng(5))
    best1, _, made1 = _anneal(3000, 0.3).chain(one, rng1)
    two, rng2 = start.copy(), core_rng(np.random.default_rng(5))
    best_a, _, made_a = _anneal(1000, 0.3).chain(two, rng2)
    kept = _tets(best_a)
    best_b, _, made_b = _anneal(2000, 0.3).chain(two, rng2)
    assert made1 == made_a + made_b == 3000
    assert _tets(one) == _tets(two) and _tets(one) != _tets(start)  # walked in place, to the same state
    assert min(best_a.internal_edges, best_b.internal_edges) == best1.internal_edges
    assert _tets(best_a) == kept  # the best is a copy: walking the state on does not change it
    for T in (one, best1, best_a, best_b):
        assert verify(problem, T.tet_array())


def test_the_timed_anneal_is_verified_never_worse_and_reports_each_best():
    problem = prepare(sphere(80, 2))
    seen = []
    r = timed_anneal(problem, 0.5, seed=3, on_improvement=lambda t, e: seen.append((t, e)))
    assert verify(problem, r.best.tet_array())
    assert r.initial_best == pulling(problem).internal_edges == r.history[0][1]
    assert r.internal_edges < r.initial_best and r.steps > 0 and r.pieces > 1
    assert seen == r.history[1:]  # (seconds since the call, internal edges) of each new best
    assert all(a[0] <= b[0] and a[1] > b[1] for a, b in zip(r.history, r.history[1:]))
    assert 0 <= r.history[0][0] and seen[-1][0] <= r.seconds
    assert seen[-1][1] == r.internal_edges == r.best.internal_edges
    assert r.seconds < 0.5 + 5.0  # the deadline is checked after every piece
    early = timed_anneal(problem, 60.0, seed=3, deadline=time.monotonic() + 0.3)  # the deadline wins
    # The schedule is fitted to the deadline, not to the 60 s: fitted to those it would have run ~1 %
    # of its cooling by the deadline.  (On a loaded machine a piece may overrun the plan's slack and
    # the deadline then cuts the last few per cent: so `cooled`, not `completed`.)
    assert early.seconds < 5 and early.cooled > 0.5 and early.completed == (early.cooled == 1.0)
    assert 0 < r.cooled <= 1 and r.completed == (r.cooled == 1.0)


def test_the_timed_anneal_stops_at_the_optimum_of_a_stacked_polytope():
    """Its default target is 0 internal edges, the minimum: reached, the chain stops there, long before the budget."""
    from mintet.points import stacked

    problem = prepare(stacked(30, 4))
    r = timed_anneal(problem, 20.0, seed=0)
    assert r.internal_edges == 0 < r.initial_best and not r.completed and r.seconds < 10


def test_the_timed_anneal_starts_where_it_is_told_and_stops_at_its_target():
    problem = prepare(sphere(60, 4))
    start = random_peeling(problem, np.random.default_rng(0))
    r = timed_anneal(problem, 0.3, seed=1, start=start)
    assert r.initial_best == start.internal_edges and r.internal_edges <= start.internal_edges
    easy = timed_anneal(problem, 30.0, seed=1, start=start, target=start.internal_edges - 1)
    assert easy.internal_edges <= start.internal_edges - 1 and not easy.completed and easy.seconds < 10
    asked = timed_anneal(problem, 30.0, seed=1, start=start, stop=lambda: True)  # e.g. Ctrl-C in the caller
    assert asked.pieces == 1 and not asked.completed and asked.seconds < 10


@pytest.mark.parametrize("kw", [dict(seconds=0.0), dict(seconds=-1.0), dict(seconds=math.nan),
                                dict(seconds=math.inf), dict(seconds=1.0, t_hot=0.0), dict(seconds=1.0, t_cold=-1.0),
                                dict(seconds=1.0, t_cold=0.0)])
def test_a_bad_budget_or_temperature_is_an_input_error(kw):
    with pytest.raises(InputError):
        timed_anneal(sphere(10, 0), **kw)


def test_solve_runs_one_anneal_where_a_population_cannot_pay():
    assert one_chain(10_000, 30) and one_chain(2000, 30) and one_chain(1000, 10) and one_chain(500, 5)
    assert not one_chain(200, 30) and not one_chain(CHAIN_MIN_N - 1, 1) and not one_chain(1000, 3600)
    # Where the population won, measured: n = 500 and 1000 in 30 s.
    assert not one_chain(500, 30) and not one_chain(1000, 30)
    # The edge: a third of the budget's steps equal to the population's minimum is enough for it.
    edge = 3 * TOTAL_POPULATION * MIN_STEPS_PER_POINT * CHAIN_MIN_N / STEPS_PER_SECOND
    assert one_chain(CHAIN_MIN_N, edge * 0.999) and not one_chain(CHAIN_MIN_N, edge)
    problem = prepare(sphere(CHAIN_MIN_N, 1))
    seen = []
    r = solve(problem, seconds=2.0, prove="no", on_improvement=lambda t, e, island: seen.append((e, island)))
    assert r.method == "memetic" and r.details["anneal"]["steps"] > 0 and r.generations == 0
    assert verify(problem, r.best.tet_array()) and r.best.internal_edges <= r.pulling == r.initial_best
    assert r.details["anneal"]["per_chain_best"] == [r.best.internal_edges] and 1.5 < r.seconds < 30
    assert seen and seen[-1] == (r.best.internal_edges, 0) and all(island == 0 for _, island in seen)
    # An explicit memetic configuration, Ray workers and no budget keep the islands.
    kept = solve(problem, seconds=0.5, prove="no", memetic=MemeticConfig(population=2, improve=200))
    assert "anneal" not in kept.details and "per_island_best" in kept.details
    # So does a number of islands given (the default, None, is three islands where no chain runs).
    named = solve(problem, seconds=1.0, prove="no", islands=2)
    assert "anneal" not in named.details and len(named.details["per_island_best"]) == 2
    assert verify(problem, named.best.tet_array()) and named.generations > 0
    # Under a budget the islands run to its end (no generation limit), however small the set.
    assert solve(prepare(sphere(20, 1)), seconds=1.0, prove="no", islands=1).seconds > 0.9
    assert len(solve(prepare(sphere(30, 1)), seconds=0.5, prove="no").details["per_island_best"]) == DEFAULT_ISLANDS == 3


def test_cli_says_when_it_ran_one_anneal(tmp_path, capsys):
    pts = tmp_path / "s.npy"
    write_points(pts, sphere(CHAIN_MIN_N, 2))
    assert main_ok(["solve", str(pts), "--time", "2", "--no-bound", "-o", str(tmp_path / "r.json")])
    out = capsys.readouterr().out
    assert f"one anneal over the budget ({CHAIN_MIN_N} points are too many for a population in 2 s;" in out
    assert main_ok(["verify", str(pts), str(tmp_path / "r.json")])
    assert main_ok(["solve", str(pts), "--time", "1", "--islands", "2", "--no-bound", "-o", str(tmp_path / "i.json")])
    assert "one anneal" not in capsys.readouterr().out
    assert len(json.loads((tmp_path / "i.json").read_text())["per_island_best"]) == 2


def main_ok(argv) -> bool:
    try:
        main(argv)
    except SystemExit as exc:
        return not exc.code
    return True


@pytest.mark.ray
def test_on_ray_workers_each_worker_runs_a_chain_and_the_best_wins():
    """Chain 0 in this process, the others as Ray tasks (here inside a running Ray: no start to wait for)."""
    from mintet.raysession import ray_session

    from mintet.islands.solve import _chain

    problem = prepare(sphere(CHAIN_MIN_N, 3))
    with ray_session(workers=2) as ray:
        # Workers that have imported mintet already, so that the chains' budget is not spent on it;
        # a budget already spent runs no chain.
        assert ray.get([ray.remote(_chain).remote(problem, 0.0, 0.0, [0, i]) for i in range(2)]) == [None, None]
        r = solve(problem, seconds=4.0, prove="no", workers=2)
    a = r.details["anneal"]
    assert a["chains"] == 2 and min(a["per_chain_best"]) == r.best.internal_edges
    assert verify(problem, r.best.tet_array()) and r.best.internal_edges < r.pulling


def _record_pieces(monkeypatch) -> list:
    """(steps, t_hot, t_cold) of every piece mintet.anytime's anneals walk from now on."""
    from mintet import anytime

    real = _core.Anneal
    pieces = []

    class Recording:
        def __init__(self, params):
            self.inner = real(params)

        @property
        def params(self):
            return self.inner.params

        @params.setter
        def params(self, p):
            self.inner.params = p

        def chain(self, state, rng):
            p = self.inner.params
            pieces.append((p.steps, p.t_hot, p.t_cold))
            return self.inner.chain(state, rng)

    monkeypatch.setattr(anytime._core, "Anneal", Recording)
    return pieces


def test_the_schedule_runs_from_t_hot_to_t_cold_in_contiguous_pieces_over_the_budget(monkeypatch):
    """Each piece starts where the last one ended, temperatures fall, and the budget is used, not exceeded."""
    from mintet import anytime

    pieces = _record_pieces(monkeypatch)
    problem = prepare(sphere(60, 5))
    r = timed_anneal(problem, 1.0, seed=2, t_hot=0.5, t_cold=0.1)
    assert r.completed and r.pieces == len(pieces) > 2 and r.steps == sum(s for s, _, _ in pieces)
    assert max(s for s, _, _ in pieces) > anytime._FIRST_PIECE  # later pieces are sized by the measured rate
    assert pieces[0][:2] == (anytime._FIRST_PIECE, 0.5) and pieces[-1][2] == pytest.approx(0.1)
    assert all(a[2] == b[1] for a, b in zip(pieces, pieces[1:]))  # contiguous
    assert all(hot > cold for _, hot, cold in pieces)  # falling
    assert 0.5 < r.seconds < 1.0 + 5.0  # fitted to the deadline: it neither ends early nor overruns much


def test_a_counted_anneal_is_a_function_of_its_seed_and_one_piece_is_the_plain_chain():
    from mintet.anytime import counted_anneal

    problem = prepare(sphere(200, 0))
    a = counted_anneal(problem, 200_000, [7, 1], pieces=5)
    assert _tets(a.best) == _tets(counted_anneal(problem, 200_000, [7, 1], pieces=5).best)
    assert a.completed and a.steps == 200_000 and a.pieces == 5 and a.cooled == 1.0
    assert verify(problem, a.best.tet_array()) and a.internal_edges < a.initial_best == pulling(problem).internal_edges
    assert a.history[0] == (0.0, a.initial_best) and all(0 < t <= a.seconds < 60 for t, _ in a.history[1:])
    # One piece (the default, seed 0 by default): the compiled chain itself, t_hot to t_cold exactly.
    params, temps = _core.AnnealParams(), _core.MemeticParams()
    params.steps, params.t_hot, params.t_cold = 200_000, temps.t_hot, temps.t_cold
    plain, _, _ = _core.Anneal(params).chain(pulling(problem), core_rng(np.random.default_rng(0)))
    one = counted_anneal(problem, 200_000)
    assert _tets(one.best) == _tets(plain) and one.pieces == 1
    # The start is copied, never walked; the result is never worse than it.
    start = a.best.copy()
    again = counted_anneal(problem, 2_000, 3, start=start, pieces=2)
    assert _tets(start) == _tets(a.best) and again.internal_edges <= a.internal_edges == again.initial_best
    # No steps: the start, a completed schedule; a chain that reaches no internal edge stops there.
    none = counted_anneal(problem, 0, 1, start=start)
    assert _tets(none.best) == _tets(start) and none.completed and none.cooled == 1.0 and none.steps == 0
    ears = prepare(stacked(30, 1))
    zero = counted_anneal(ears, 1_000_000, 0, pieces=4)
    assert zero.internal_edges == 0 < zero.initial_best and zero.completed and zero.steps < 250_000
    for bad in (dict(steps=-1), dict(steps=10, pieces=0)):
        with pytest.raises(InputError):
            counted_anneal(problem, **{"steps": 10, **bad})


def test_a_counted_anneal_cools_in_contiguous_pieces_of_equal_steps(monkeypatch):
    from mintet.anytime import counted_anneal

    pieces = _record_pieces(monkeypatch)
    temps = _core.MemeticParams()
    counted_anneal(prepare(sphere(40, 2)), 4_000, 0, pieces=4)
    assert [s for s, _, _ in pieces] == [1000] * 4
    assert pieces[0][1] == temps.t_hot and pieces[-1][2] == temps.t_cold  # exactly
    assert all(a[2] == b[1] for a, b in zip(pieces, pieces[1:]))
    ratio = temps.t_cold / temps.t_hot
    assert [t for _, t, _ in pieces[1:]] == pytest.approx([temps.t_hot * ratio ** (k / 4) for k in (1, 2, 3)])


def test_a_counted_anneal_reports_each_new_best_and_stops_when_asked():
    from mintet.anytime import counted_anneal

    problem = prepare(sphere(200, 0))
    heard = []
    a = counted_anneal(problem, 200_000, 0, pieces=8, on_improvement=lambda t, e: heard.append((t, e)))
    counts = [e for _, e in heard]
    assert counts == sorted(set(counts), reverse=True) and counts[-1] == a.internal_edges
    assert len(counts) > 1 and counts[0] < a.initial_best  # several pieces found a new best; none repeats the start
    assert [(round(t, 9), e) for t, e in a.history[1:]] == [(round(t, 9), e) for t, e in heard]
    cut = counted_anneal(problem, 200_000, 0, pieces=8, stop=lambda: True)
    assert cut.pieces == 1 and cut.steps == 25_000 and not cut.completed and cut.cooled == 0.125


def test_without_a_budget_solve_runs_counted_chains_on_large_sets():
    """Three chains of CHAIN_STEPS_PER_POINT steps a point, the first best kept: the same for a seed."""
    from mintet.anytime import CHAIN_STEPS_PER_POINT

    problem = prepare(sphere(COUNTED_MIN_N, 5))
    heard = []
    r = solve(problem, prove="no", seed=3, on_improvement=lambda t, e, island: heard.append((e, island)))
    a = r.details["anneal"]
    assert not a["timed"] and a["completed"] and a["chains"] == DEFAULT_ISLANDS and r.generations == 0
    assert a["steps"] == DEFAULT_ISLANDS * CHAIN_STEPS_PER_POINT * COUNTED_MIN_N
    assert r.best.internal_edges == min(a["per_chain_best"]) < r.pulling and verify(problem, r.best.tet_array())
    assert heard[-1][0] == r.best.internal_edges and {i for _, i in heard} <= set(range(DEFAULT_ISLANDS))
    assert _tets(solve(problem, prove="no", seed=3).best) == _tets(r.best)
    # Fewer points, a number of islands or a budget keep what ran before.
    assert "anneal" not in solve(prepare(sphere(COUNTED_MIN_N - 1, 5)), prove="no", stop=lambda: True).details
    named = solve(problem, prove="no", islands=1, stop=lambda: True)
    assert "anneal" not in named.details and named.details["per_island_best"]
    # The first Ctrl-C (stop) ends chain 0 after a piece and runs no other chain.
    cut = solve(problem, prove="no", seed=3, stop=lambda: True)
    assert cut.details["interrupted"] and cut.details["anneal"]["chains"] == 1
    assert not cut.details["anneal"]["completed"] and verify(problem, cut.best.tet_array())


def test_cli_says_when_it_ran_counted_anneals(tmp_path, capsys):
    pts = tmp_path / "s.npy"
    write_points(pts, sphere(COUNTED_MIN_N, 2))
    assert main_ok(["solve", str(pts), "--no-bound", "-o", str(tmp_path / "r.json")])
    out = capsys.readouterr().out
    assert f"3 anneals of 2000 steps a point, the best kept (on {COUNTED_MIN_N} points they beat a population;" in out
    assert main_ok(["verify", str(pts), str(tmp_path / "r.json")])


@pytest.mark.ray
def test_counted_chains_on_ray_workers_give_the_in_process_result():
    from mintet.raysession import ray_session

    problem = prepare(sphere(COUNTED_MIN_N, 6))
    here = solve(problem, prove="no", seed=1)
    with ray_session(workers=2):
        there = solve(problem, prove="no", seed=1, workers=2)
    assert _tets(there.best) == _tets(here.best)
    assert there.details["anneal"]["per_chain_best"] == here.details["anneal"]["per_chain_best"]


def test_under_a_budget_large_sets_get_island_anneals_sized_by_the_measured_rate():
    """From COUNTED_MIN_N points an island's anneal may be up to CHAIN_STEPS_PER_POINT steps a point, as long as
    the members one core anneals (TOTAL_POPULATION in-process) fit in a third of the budget; below, the short
    rule alone."""
    from mintet.anytime import CHAIN_STEPS_PER_POINT
    from mintet.islands.solve import ANYTIME_STEPS_PER_SECOND, _anytime_improve

    mem = MemeticConfig(population=4)
    small = prepare(sphere(COUNTED_MIN_N - 1, 0))
    assert _anytime_improve(small, mem, 60) == min(300 * small.n, ANYTIME_STEPS_PER_SECOND * 60)
    large = prepare(sphere(COUNTED_MIN_N, 0))
    short = min(300 * large.n, ANYTIME_STEPS_PER_SECOND * 60)
    # Any machine that anneals 200,000 steps a second (a fifth of this one's) gets longer anneals at 60 s,
    # and none gets more than the counted chain's length.
    assert short < _anytime_improve(large, mem, 60) <= CHAIN_STEPS_PER_POINT * large.n
    assert _anytime_improve(large, mem, 1e6) == CHAIN_STEPS_PER_POINT * large.n
    assert _anytime_improve(large, mem, 0.01) == 1000  # the short rule's floor
    # A core that anneals one initial member instead of twelve may make them longer (12x, under the cap).
    assert _anytime_improve(large, mem, 2, per_core=1) > _anytime_improve(large, mem, 2, per_core=12)


def test_members_per_core_spreads_the_islands_over_the_workers_only_on_ray():
    from mintet.islands.solve import _members_per_core

    assert _members_per_core(4, 3, 2, "local") == 12  # in-process: one core anneals every member
    assert _members_per_core(6, 2, 2, "ray") == 6
    assert _members_per_core(4, 3, 2, "ray") == 8  # two islands share one of the two cores
    assert _members_per_core(12, 1, 2, "ray") == 12


def test_under_a_budget_a_given_anneal_length_is_kept_and_the_default_is_sized(monkeypatch):
    import mintet.islands.solve as S

    asked = []
    monkeypatch.setattr(S, "_anytime_improve",
                        lambda problem, mem, seconds, per_core: asked.append((seconds, per_core)) or 300)
    problem = prepare(sphere(COUNTED_MIN_N, 1))
    kept = solve(problem, seconds=0.5, prove="no", islands=1, memetic=MemeticConfig(population=2, improve=200))
    assert asked == [] and verify(problem, kept.best.tet_array())
    sized = solve(problem, seconds=0.5, prove="no", islands=1)
    assert asked == [(0.5, S.TOTAL_POPULATION)] and verify(problem, sized.best.tet_array())
