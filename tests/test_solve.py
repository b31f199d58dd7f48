"""``mintet solve``: the default search is never worse than the max-degree pulling; methods, proof, time budget."""

from __future__ import annotations

import json
import math

import pytest

from mintet.cli.main import main
from mintet.errors import InputError
from mintet.initializers import pulling
from mintet.islands.solve import solve
from mintet.islands.suite import builtin_suites, load_suite
from mintet.memetic import MemeticConfig
from mintet.points import generate, sphere, write_points
from mintet.problem import prepare
from mintet.reference.verify import verify

TINY = MemeticConfig(population=2, improve=50, generations=1, patience=1)


def _suite_instances(max_n: int):
    for name in builtin_suites():
        for job in load_suite(name).jobs():
            if job.n <= max_n:
                yield job.instance_id, job.kind, job.n, job.points_seed()


def test_default_solve_is_never_worse_than_the_max_degree_pulling_on_every_suite_instance():
    """With the smallest budget there is (the guarantee is structural: island 0 starts from that pulling)."""
    seen = set()
    for iid, kind, n, pseed in _suite_instances(60):
        if iid in seen:
            continue
        seen.add(iid)
        pr = prepare(generate(kind, n, pseed))
        r = solve(pr, prove="no", memetic=TINY)
        assert verify(pr, r.best.tet_array()).ok
        assert r.best.internal_edges <= pulling(pr).internal_edges == r.pulling, iid
    assert len(seen) > 50


def test_paper_ga_is_reachable_and_can_end_worse_than_pulling():
    pr = prepare(sphere(30, 101))
    ga = solve(pr, method="ga", prove="no")
    mem = solve(pr, prove="no")
    assert mem.best.internal_edges <= mem.pulling
    assert ga.method == "ga" and ga.details["config"]["generations"] == 600  # the paper's 20 n
    assert mem.best.internal_edges <= ga.best.internal_edges


def test_solve_proves_small_results(monkeypatch):
    r = solve(prepare(sphere(20, 3)))
    assert r.proven is True and r.lower_bound == r.best.tetrahedra
    assert solve(prepare(sphere(20, 3)), prove="no").proven is None
    import mintet.islands.solve as S

    monkeypatch.setattr(S, "PROVE_MAX_N", 20)  # "auto" proves up to and including PROVE_MAX_N points
    assert solve(prepare(sphere(20, 3))).proven is True
    assert solve(prepare(sphere(21, 3))).proven is None


def test_time_budget_reports_improvements_and_stops(monkeypatch):
    seen = []
    r = solve(prepare(sphere(60, 2)), seconds=1.0, prove="no", on_improvement=lambda t, e, i: seen.append((t, e)))
    assert seen and [e for _, e in seen] == sorted((e for _, e in seen), reverse=True)
    assert seen[-1][1] == r.best.internal_edges
    assert r.seconds < 1.0 + 5.0  # the deadline is checked after every generation


def test_bad_options_are_one_line_errors():
    pr = prepare(sphere(10, 0))
    for kw in (dict(method="sa"), dict(prove="maybe"), dict(workers=0), dict(seconds=-1.0), dict(seconds=0.0),
               dict(islands=0)):
        with pytest.raises(InputError):
            solve(pr, **kw)
    for seconds in (math.inf, math.nan):  # inf reached int() when sizing the anneal: an OverflowError
        with pytest.raises(InputError, match="^the time budget must be a positive, finite number of seconds, got "):
            solve(pr, seconds=seconds)
    for method in ("memetic", "islands", "ga", "local-search"):
        with pytest.raises(InputError, match="^seed must be a non-negative integer, got -1$"):
            solve(pr, method, seed=-1)


def test_a_ray_address_is_checked_before_anything_runs(tmp_path, capsys):
    """--address, --time, --islands or --workers with a method that has no islands, or an address naming
    nothing listening: one error line, exit 2."""
    pts = tmp_path / "s.csv"
    write_points(pts, sphere(12, 1))
    for argv, said in ((["--method", "ga", "--address", "127.0.0.1:1"], "island methods"),
                       (["--method", "ga", "--time", "2"], "a time budget is for the anytime methods (memetic, "
                                                            "islands); ga runs to its own end"),
                       (["--method", "local-search", "--islands", "2"], "a number of islands is for the island "
                                                                       "methods (memetic, islands), not local-search"),
                       (["--method", "ga", "--workers", "2"], "several workers run the island methods"),
                       (["--time", "inf"], "the time budget must be a positive, finite number of seconds, got inf"),
                       (["--address", "127.0.0.1:1", "--prove", "no"], "cannot reach the Ray cluster at 127.0.0.1:1")):
        assert _run(["solve", str(pts), *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("mintet: error:") and said in err[0], err
    # numpy's seeding refuses a negative seed with a traceback, deep inside the search
    for argv in (["solve", str(pts), "--seed", "-1"], ["baseline", str(pts), "--method", "rp", "--seed", "-1"],
                 ["gen", "sphere", "--n", "9", "--seed", "-1", "-o", str(tmp_path / "g.csv")]):
        assert _run(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == ["mintet: error: Invalid value for '--seed': -1 is not in the range x>=0."], err


def _run(argv) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def test_cli_solve_default_and_methods(tmp_path, capsys):
    pts = tmp_path / "s.csv"
    write_points(pts, sphere(24, 5))
    out = tmp_path / "r.json"
    assert _run(["solve", str(pts), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "memetic: n=24" in text and "proven optimal" in text
    data = json.loads(out.read_text())
    assert data["method"] == "memetic" and data["proven"] is True and data["tetrahedra"] == data["lower_bound"]
    assert _run(["verify", str(pts), str(out)]) == 0
    assert "valid:" in capsys.readouterr().out
    assert _run(["solve", str(pts), "--method", "local-search", "--prove", "no"]) == 0
    assert "local-search: n=24" in capsys.readouterr().out
    assert _run(["solve", str(pts), "--method", "annealing"]) == 2
    assert "annealing" in capsys.readouterr().err


def test_the_help_shows_the_ga_defaults_the_compiled_params_hold(capsys):
    """The GA options' defaults are the compiled GAParams' (through GAConfig), shown as values, and an
    option left out of a command still means that default (None reaches GAConfig)."""
    from mintet import _core

    assert _run(["solve", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    core = _core.GAParams()
    for option, value in (("--crossover-rate FLOAT RANGE", core.crossover_rate), ("--elitism INTEGER RANGE", core.elitism),
                          ("--mutation-rate FLOAT RANGE", core.mutation_rate),
                          ("--flip-rate FLOAT RANGE P(3-2 flip) per mutation", core.flip_rate),
                          ("--mutation [random|ranking]", "ranking" if core.ranking else "random")):
        assert f"{option} [default: {value};" in text or f"{option} [default: {value}]" in text, option
    assert "GAConfig" not in text


@pytest.mark.ray
def test_solve_on_ray_workers_matches_in_process():
    pr = prepare(sphere(24, 9))
    local = solve(pr, prove="no", memetic=MemeticConfig(population=2, improve=300, generations=4, patience=4))
    remote = solve(pr, prove="no", workers=2, memetic=MemeticConfig(population=2, improve=300, generations=4,
                                                                    patience=4))
    assert local.best.tet_array().tolist() == remote.best.tet_array().tolist()
    assert local.details["per_island_best"] == remote.details["per_island_best"]


@pytest.mark.parametrize("n, seed", [(5, 0), (40, 3), (2000, 1)])
def test_a_stacked_polytope_is_cut_to_its_minimum_without_a_search(n, seed):
    """Cutting degree-3 vertices leaves no internal edge on a stacked polytope: n - 3 tets, verified."""
    from mintet.points import stacked

    pr = prepare(stacked(n, seed))
    r = solve(pr)
    assert r.best.internal_edges == 0 and r.best.tetrahedra == n - 3 and r.generations == 0 and r.details["ears"]
    assert verify(pr, r.best.tet_array()).ok
    assert r.proven is True and r.lower_bound == n - 3 and r.details["proof"] == "euler"


def test_a_result_without_internal_edges_is_proven_by_euler_not_by_the_exact_solver(tmp_path, capsys):
    """t = e + n - 3 >= n - 3 for every tetrahedralization: e = 0 is the minimum, whatever ``prove`` says
    (a cube has no degree-3 cut, so its 5 tets come from the search)."""
    pr = prepare(generate("cube"))
    for prove in ("yes", "no"):
        r = solve(pr, prove=prove)
        assert r.best.tetrahedra == 5 and r.proven is True and r.lower_bound == 5
        assert r.details["proof"] == "euler" and "prove_seconds" not in r.details
    r = solve(prepare(sphere(12, 0)), prove="yes")  # internal edges: the exact solver proves it
    assert r.best.internal_edges > 0 and r.proven is True and "proof" not in r.details
    pts, out = tmp_path / "five.csv", tmp_path / "r.json"
    write_points(pts, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
    assert _run(["solve", str(pts), "-o", str(out)]) == 0
    assert "proven optimal: no internal edge, so t = n - 3 = 2, the least possible" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["proven"] is True and data["lower_bound"] == 2 and data["proof"] == "euler"


def test_ears_cut_what_they_can_and_pull_the_rest():
    """On a set with few degree-3 vertices the cuts end in a pulling: valid, and not a shortcut for solve."""
    from mintet.initializers import ear_tets

    pr = prepare(sphere(300, 0))
    tets = ear_tets(pr)
    assert verify(pr, tets).ok and len(tets) > pr.n - 3
    assert "ears" not in solve(pr, prove="no", memetic=TINY).details
    assert ear_tets(prepare(generate("cube"))) is None  # polygonal facets: not cut


def test_a_deadline_far_away_changes_nothing_and_a_past_one_stops_after_one_generation(monkeypatch):
    """The deadline is checked after every generation, with the same calls as an undivided epoch."""
    import time

    from mintet.islands.archipelago import ArchipelagoConfig, IslandSpec, run_archipelago

    pr = prepare(sphere(40, 2))
    mem = MemeticConfig(population=2, improve=300, generations=5, patience=5, target=None)
    cfg = ArchipelagoConfig(islands=(IslandSpec("pulling"),) * 2, interval=3, generations=5, target=None,
                            algorithm="memetic", memetic=mem)
    plain = run_archipelago(pr, cfg, seed=4)
    far = run_archipelago(pr, cfg, seed=4, deadline=time.monotonic() + 3600)
    strip = [{k: v for k, v in row.items() if k != "seconds"} for row in plain.history]
    assert strip == [{k: v for k, v in row.items() if k != "seconds"} for row in far.history]
    assert far.per_island_tets == plain.per_island_tets and plain.generations == 5
    # A deadline that passes during the first generation (a clock that jumps past it after the
    # epoch's first check): every island runs that one, not the epoch's three.
    from mintet.islands import archipelago

    clock = iter([0.0] + [10.0] * 100)
    monkeypatch.setattr(archipelago.time, "monotonic", lambda: next(clock))
    ended = run_archipelago(pr, cfg, seed=4, deadline=5.0)
    assert ended.generations == 1 and len(ended.history) == 2 * 2
    first = [{k: v for k, v in row.items() if k != "seconds"} for row in plain.history if row["generation"] == 1]
    assert [{k: v for k, v in row.items() if k != "seconds"} for row in ended.history[2:]] == first


def test_the_anytime_anneal_is_sized_to_the_budget(monkeypatch):
    """Under --time an anneal takes at most ANYTIME_STEPS_PER_SECOND steps per budget second (at least 1000)."""
    from mintet.islands import solve as solve_module

    seen = []
    real = solve_module._archipelago
    monkeypatch.setattr(solve_module, "_archipelago", lambda problem, cfg, *a: seen.append(cfg.memetic) or real(
        problem, cfg, *a))
    solve(prepare(sphere(60, 1)), prove="no", seconds=0.05)
    solve(prepare(sphere(60, 1)), prove="no", seconds=1.0)
    assert [m.improve for m in seen] == [1000, min(5000, MemeticConfig().resolved(60).improve)]
