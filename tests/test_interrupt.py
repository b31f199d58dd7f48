"""Ending an island search early: ``solve``'s ``stop``, Ctrl-C in ``mintet solve``, and the bound beside it."""

from __future__ import annotations

import json
import math
import os
import signal
import threading
import time
import types

import numpy as np
import pytest

from mintet.cli.interrupt import FirstInterrupt
from mintet.exact.bound import Bounder
from mintet.islands.solve import one_chain, solve
from mintet.points import sphere, write_points
from mintet.problem import prepare
from mintet.reference.verify import verify
from report_rows import run_main


def _after(seconds: float):
    """A stop() that turns true ``seconds`` after its first call (the search's first check)."""
    start: list[float] = []

    def stop() -> bool:
        if not start:
            start.append(time.monotonic())
        return time.monotonic() - start[0] >= seconds

    return stop


def test_a_stop_ends_each_island_search_at_once_with_its_best_verified_and_no_proof():
    small = prepare(sphere(30, 4))  # n <= 40: "auto" would prove it, a stopped search does not
    # Without a budget the searches may end on their own within a second: those are asked to stop at once.
    for method, seconds, wait in (("memetic", 60.0, 0.3), ("islands", 60.0, 0.3), ("memetic", None, 0.0),
                                  ("islands", None, 0.0)):
        t = time.monotonic()
        r = solve(small, method, seed=1, seconds=seconds, stop=_after(wait))
        assert time.monotonic() - t < 15, method
        assert r.details["interrupted"] is True and r.lower_bound is None and r.proven is None
        assert verify(small, r.best.tet_array()) and r.best.internal_edges <= r.pulling
        assert wait > 0 or r.generations == 0  # asked before the first generation: none ran
    big = prepare(sphere(1000, 2))
    assert one_chain(1000, 10.0)  # one anneal over the budget: cut after a piece
    r = solve(big, seconds=10.0, prove="no", stop=_after(0.5))
    assert r.details["interrupted"] and not r.details["anneal"]["completed"] and r.seconds < 15
    assert verify(big, r.best.tet_array()) and r.best.internal_edges <= r.pulling
    # The methods without islands are not stopped: they run to their own end.
    assert "interrupted" not in solve(small, "local-search", seed=1, prove="no", stop=lambda: True).details


def test_a_stop_that_never_comes_changes_nothing():
    """Asking after every generation instead of every epoch makes the same calls in the same order."""
    problem = prepare(sphere(14, 5))
    for method in ("memetic", "islands"):
        plain = solve(problem, method, seed=3, prove="no")
        asked = solve(problem, method, seed=3, prove="no", stop=lambda: False)
        assert np.array_equal(plain.best.tet_array(), asked.best.tet_array()) and "interrupted" not in asked.details
        assert plain.generations == asked.generations


@pytest.mark.ray
def test_a_stop_ends_the_ray_searches_too():
    """The synchronous and asynchronous archipelagos and the chains as Ray tasks (inside a running Ray)."""
    from mintet.raysession import ray_session

    small, big = prepare(sphere(30, 4)), prepare(sphere(1000, 2))
    with ray_session(workers=2):
        for problem, seconds, kw in ((small, 60.0, {}), (small, 60.0, dict(asynchronous=True)), (big, 10.0, {})):
            t = time.monotonic()
            r = solve(problem, seed=1, seconds=seconds, prove="no", workers=2, stop=_after(1.0), **kw)
            assert time.monotonic() - t < 30, kw
            assert r.details["interrupted"] and verify(problem, r.best.tet_array())
            assert ("anneal" in r.details) == (problem is big)


def test_ctrl_c_in_solve_writes_the_best_so_far_and_exits_130(tmp_path, capsys, monkeypatch):
    pts, out = tmp_path / "s.csv", tmp_path / "r.json"
    write_points(pts, sphere(30, 4))
    # SIGINT to this process, as a terminal's Ctrl-C, a second after the search's handler is in place
    # (sooner, it would be Python's KeyboardInterrupt, before the search).
    timers: list[threading.Timer] = []
    enter = FirstInterrupt.__enter__

    def entered(self):
        got = enter(self)
        timers.append(threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)))
        timers[-1].start()
        return got

    monkeypatch.setattr(FirstInterrupt, "__enter__", entered)
    # Python's own handler, as in a terminal: a suite started in the background of a shell without job
    # control inherits SIGINT ignored, and FirstInterrupt then rightly leaves it so (and the kill does nothing).
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    before = signal.getsignal(signal.SIGINT)
    t = time.monotonic()
    try:
        code = run_main(["solve", str(pts), "--time", "120", "--no-bound", "-o", str(out)])
    finally:
        for timer in timers:
            timer.cancel()
        after = signal.signal(signal.SIGINT, outer)
    assert len(timers) == 1
    assert code == 130 and time.monotonic() - t < 30
    assert after is before  # the handler was only there during the search
    said = capsys.readouterr()
    assert "interrupted (Ctrl-C): the best found until then, verified; no proof was started" in said.out
    assert said.err.strip() == "mintet: stopping with the best found so far (Ctrl-C again to abandon it)"
    data = json.loads(out.read_text())
    assert data["interrupted"] is True and data["method"] == "memetic" and data["proven"] is None
    assert run_main(["verify", str(pts), str(out)]) == 0


def test_the_search_stops_once_the_bound_beside_it_proves_its_best(tmp_path, capsys):
    pts, out = tmp_path / "s.csv", tmp_path / "r.json"
    write_points(pts, sphere(60, 2))  # the LP-dual bound reaches the optimum within a second
    t = time.monotonic()
    assert run_main(["solve", str(pts), "--time", "120", "-o", str(out)]) == 0
    assert time.monotonic() - t < 60  # not the budget: the proof ended it
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    L = data["bound"]["lower_bound"]
    assert data["proven"] is True and data["proof"] == "bound" and data["stopped_by_bound"] is True
    assert L == data["lower_bound"] == data["tetrahedra"]
    assert f"proven optimal: the LP-dual bound beside the search reached {L} tetrahedra (the search stopped there)" in text
    assert run_main(["verify", str(pts), str(out)]) == 0
    assert "optimal (certificate checks)" in capsys.readouterr().out


def test_an_interrupt_while_exact_assembles_its_answer_keeps_the_bound(monkeypatch):
    """The bound's stop (a SIGINT from its parent, or Ctrl-C) can land after the loop, while the result is
    built: the bound proven until then and its certificate are still the answer, marked interrupted."""
    from mintet.certificate import check, to_json
    from mintet.exact import pricing, solve_exact

    problem = prepare(sphere(60, 2))
    plain = solve_exact(problem, time_limit=60, bound_only=True)
    assert plain.certificate is not None and plain.exact_lower_bound > problem.n - 3 and not plain.interrupted
    real, calls = pricing.certificate_of, []

    def interrupted_once(*args):  # the interrupt, injected where the answer is assembled
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(pricing, "certificate_of", interrupted_once)
    try:
        r = solve_exact(problem, time_limit=60, bound_only=True)
    except KeyboardInterrupt:
        pytest.fail("the interrupt escaped solve_exact: the bound proven until then is lost")
    assert len(calls) == 2 and r.interrupted and r.exact_lower_bound == plain.exact_lower_bound
    verdict = check(problem.points, to_json(r.certificate))
    assert verdict.ok and verdict.lower_bound == r.exact_lower_bound, verdict.reason


def test_the_bounder_says_proven_only_up_to_the_ceiling_of_its_rises():
    b = Bounder(prepare(sphere(60, 2)), 20.0)
    try:
        # Right after the start nothing has come (the child is still importing), and asking never waits.
        assert not b.proves(10**9) and b._answer is None and b.top is None
        deadline = time.monotonic() + 60
        while b._answer is None and time.monotonic() < deadline:  # every rise read, until the child's answer
            b.proves(10**9)
            time.sleep(0.05)
        L = math.ceil(b.top)
        assert b.proves(L) and b.proves(L - 5) and not b.proves(L + 1)
    finally:
        report = b.finish()
    # The exact bound, from the child's certificate, agrees; the child ended on its own.
    assert report["lower_bound"] == L and report["interrupted"] is False


def test_the_bounder_waits_for_its_answer_and_survives_a_lost_child():
    problem = prepare(sphere(60, 2))
    best = solve(problem, seed=0, prove="no")
    b = Bounder(problem, 20.0)
    report = b.finish(best.best)  # at once: it waits for the child's own answer (a second or two)
    assert report["lower_bound"] == best.best.tetrahedra > problem.n - 3 and b.certificate is not None
    lost = Bounder(problem, 20.0)
    lost._proc.kill()  # no answer will come: Euler's bound, no error
    report = lost.finish(best.best)
    assert report["lower_bound"] == problem.n - 3 and report["bound"] is None and lost.certificate is None


def test_the_bounds_own_incumbent_is_kept_where_it_beats_the_search():
    """Early in a hot anneal the exact bound's incumbent can be the better tetrahedralization: solve keeps it."""
    from mintet.exact import solve_exact
    from mintet.ga import GAConfig

    problem = prepare(sphere(24, 3))
    optimum = solve_exact(problem, time_limit=60).tetrahedralization

    class Beside:  # a Bounder whose child's incumbent is the optimum and whose bound is Euler's
        tets = optimum.tet_array()

        def proves(self, tetrahedra: int) -> bool:
            return False

        def stop(self) -> None:
            pass

        def finish(self, best=None) -> dict:
            t = min(best.tetrahedra, len(self.tets))
            return dict(lower_bound=problem.n - 3, gap=t - problem.n + 3, gap_percent=0.0, bound=None, seconds=0.0,
                        history=[], threads=1, interrupted=False)

    weak = GAConfig(generations=1, population=2)
    plain = solve(problem, "ga", seed=1, ga=weak, prove="no")
    assert plain.best.tetrahedra > optimum.tetrahedra  # the search alone does not find it
    r = solve(problem, "ga", seed=1, ga=weak, prove="no", bound=Beside())
    assert r.best.tetrahedra == optimum.tetrahedra and verify(problem, r.best.tet_array())
    assert r.details["best_from"] == "bound" and r.details["search_tetrahedra"] == plain.best.tetrahedra
    # Its bound (Euler's) is below the result: not proven, and not stopped by it.
    assert r.proven is None and r.lower_bound is None and "proof" not in r.details
    assert "stopped_by_bound" not in r.details and "interrupted" not in r.details


def test_a_stopped_search_stops_the_bound_beside_it_too():
    problem = prepare(sphere(200, 1))  # a bound that would run for the whole budget
    t = time.monotonic()
    r = solve(problem, seed=0, seconds=120.0, prove="no", bound=Bounder(problem, 120.0), stop=_after(0.5))
    assert time.monotonic() - t < 60 and r.details["interrupted"] and r.details["bound"]["interrupted"]
    assert problem.n - 3 <= r.details["bound"]["lower_bound"] <= r.best.tetrahedra


def test_the_bound_starts_by_default_only_where_it_can_run():
    """On by default with a budget above BOUND_MIN_N points, if the exact model takes the input; an explicit
    --bound on an input it does not take is an InputError (exact's own reason), and none without a budget."""
    from mintet.cli.exact import start_bound
    from mintet.errors import InputError
    from mintet.exact import MAX_POINTS
    from mintet.exact.bound import BOUND_MIN_N
    from mintet.exact.model import MAX_FACET_CORNERS, check_supported
    from mintet.solids import prism

    assert start_bound(prepare(sphere(BOUND_MIN_N, 1)), None, 5.0, 1) is None
    assert start_bound(prepare(sphere(BOUND_MIN_N + 1, 1)), None, None, 1) is None
    b = start_bound(prepare(sphere(BOUND_MIN_N + 1, 1)), None, 5.0, 1)
    assert isinstance(b, Bounder)
    b.stop()
    assert b.finish(types.SimpleNamespace(tetrahedra=10**6), grace=0)["interrupted"] is True
    for pts in (sphere(MAX_POINTS + 1, 1), prism(MAX_FACET_CORNERS + 1)):
        assert start_bound(prepare(pts), None, 5.0, 1) is None
        with pytest.raises(InputError, match="^--bound: exact: "):
            start_bound(prepare(pts), True, 5.0, 1)
    check_supported(prepare(sphere(MAX_POINTS, 1)))  # the largest inputs taken
    check_supported(prepare(prism(MAX_FACET_CORNERS)))
