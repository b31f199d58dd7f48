"""The runner's promises, each pinned on tiny suites in-process (and on a stand-in Ray).

- resume refuses a folder whose manifest holds another suite definition, even
  one with the same job ids (changed parameters); ``--no-resume`` starts clean;
- a rerun counts every stored failure, and ``--retry-failed`` reruns exactly those;
- a crash between a job's two part writes, or Ctrl-C, loses only that job: a
  rerun runs it again and the folder ends as an undisturbed run;
- on Ray, a job lost to a system failure runs again (next, up to ATTEMPTS
  runs), a job's own Ray error does not, and Ctrl-C cancels what is in flight --
  driven here by a stand-in for Ray, so that the order of events is fixed;
- what a job stores for each method kind, and the lines the user reads
  (summary, progress).

tests/test_runner.py runs the same machinery end to end (``mintet run``, a
real Ray, a lost node); this file pins the details those runs cannot see.
"""

from __future__ import annotations

import dataclasses
import io
import json
import shutil
import textwrap
from types import SimpleNamespace

import pytest

from mintet.islands import runner as R
from mintet.islands import store as S
from mintet.islands.runner import ATTEMPTS, Progress, RunInterrupted, Summary, execute_job, failed_row, run_suite
from mintet.islands.store import TIMING_COLUMNS, Store, part_name, read_generations_table, read_manifest, read_runs_table
from mintet.islands.suite import load_suite
from mintet.errors import InputError

# Per set: a baseline (no generation rows), a GA, and a GA with a bad parameter (fails wherever it runs).
TINY = textwrap.dedent("""
    name = "tiny"
    seed = 5
    [ga]
    generations = 3
    population = 4
    [[instances]]
    kind = "sphere"
    n = [8]
    sets = 2
    [methods.pulling]
    kind = "baseline"
    baseline = "pulling"
    report = "one"
    [methods.ga]
    kind = "ga"
    [methods.bad]
    kind = "ga"
    mutation = "sideways"
""")
JOBS = ["sphere-n8-s0/pulling", "sphere-n8-s0/ga", "sphere-n8-s0/bad",
        "sphere-n8-s1/pulling", "sphere-n8-s1/ga", "sphere-n8-s1/bad"]

# Every method kind once, on one small set.
EVERY_KIND = textwrap.dedent("""
    name = "kinds"
    seed = 5
    [ga]
    generations = 3
    population = 4
    [[instances]]
    kind = "sphere"
    n = [8]
    sets = 1
    [methods.pulling]
    kind = "baseline"
    baseline = "pulling"
    report = "one"
    [methods.rp]
    kind = "baseline"
    baseline = "rp"
    [methods.ga]
    kind = "ga"
    [methods.islands]
    kind = "islands"
    islands = [{ init = "rp" }, { init = "pulling" }]
    generations = 2
    population = 4
    [methods.memetic]
    kind = "memetic"
    generations = 2
    memetic = { population = 3, improve = 20 }
    [methods.ls]
    kind = "local_search"
    init = "rp"
    flips = 20
    [methods.exact]
    kind = "exact"
    time_limit = 30
    [methods.exact0]
    kind = "exact"
    time_limit = 0
""")


def _suite(tmp_path, text: str = TINY, name: str = "tiny.toml") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _run(toml, out, **kw):
    return run_suite(toml, out, executor="local", progress=False, **kw)


def _content(folder):
    runs = read_runs_table(folder).drop_columns(list(TIMING_COLUMNS)).to_pylist()
    gens = read_generations_table(folder).drop_columns(list(TIMING_COLUMNS)).to_pylist()
    return runs, gens


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """(suite path, its undisturbed in-process run)."""
    d = tmp_path_factory.mktemp("tiny")
    toml = _suite(d)
    out = d / "out"
    s = _run(toml, out)
    assert (s.total, s.ran, s.failed) == (6, 6, 2)
    return toml, out


# ---------------------------------------------------------------------------
# resume: the suite definition
# ---------------------------------------------------------------------------


def test_resume_refuses_a_changed_definition_even_with_the_same_job_ids(reference, tmp_path):
    toml, ref = reference
    out = tmp_path / "out"
    assert _run(toml, out).ran == 6
    again = _run(toml, out)  # unchanged: resumed, nothing to do
    assert (again.resumed, again.ran, again.failed) == (6, 0, 2)
    changed = _suite(tmp_path, TINY.replace("generations = 3", "generations = 4"), "changed.toml")
    assert [j.job_id for j in load_suite(changed).jobs()] == JOBS == [j.job_id for j in load_suite(toml).jobs()]
    msg = f"^{str(out)!r} holds results of a different suite definition \\('tiny'\\); use another --out or --no-resume$"
    with pytest.raises(InputError, match=msg):
        _run(changed, out)
    more = _suite(tmp_path, TINY.replace("sets = 2", "sets = 3"), "more.toml")
    with pytest.raises(InputError, match="different suite definition"):
        _run(more, out)
    # The refused runs changed nothing.
    assert _content(out) == _content(ref) and len(read_manifest(out)["sessions"]) == 2
    # --no-resume: a clean start under the new definition.
    fresh = _run(changed, out, resume=False)
    assert (fresh.resumed, fresh.ran) == (0, 6)
    m = read_manifest(out)
    assert m["definition"]["ga"]["generations"] == 4 and len(m["sessions"]) == 1
    assert _run(changed, out).ran == 0


def test_a_manifest_of_other_job_ids_is_refused(reference, tmp_path):
    toml, ref = reference
    out = tmp_path / "out"
    _run(toml, out)
    m = read_manifest(out)
    Store(out).write_manifest(dict(m, job_ids=m["job_ids"][:-1]))
    with pytest.raises(InputError, match="different suite definition"):
        _run(toml, out)


# ---------------------------------------------------------------------------
# reruns: failures counted, --retry-failed
# ---------------------------------------------------------------------------


def test_a_rerun_counts_every_stored_failure_and_retry_failed_reruns_exactly_those(reference, tmp_path):
    toml, ref = reference
    out = tmp_path / "out"
    first = _run(toml, out)
    assert (first.ran, first.failed, [j for j, _ in first.failures]) == (6, 2, [JOBS[2], JOBS[5]])
    assert first.failures[0][1] == "InputError: unknown mutation 'sideways'; choose from: random, ranking"
    # A job that succeeds on its own, stored as failed (as a lost worker leaves it).
    job = load_suite(toml).jobs()[1]
    Store(out).write_job(failed_row(job, "WorkerCrashedError: gone (a system failure, 3 attempts)"), [])
    kept = _run(toml, out)
    assert (kept.resumed, kept.ran, kept.failed, kept.retried_failed, kept.failures) == (6, 0, 3, 0, [])
    assert kept.text().endswith("3 failed. Failed jobs are kept as results; add --retry-failed to run them again.")
    again = _run(toml, out, retry_failed=True)
    assert (again.resumed, again.ran, again.retried_failed, again.failed) == (3, 3, 3, 2)
    assert [j for j, _ in again.failures] == [JOBS[2], JOBS[5]]
    assert "3 that had failed run again" in again.text()
    assert _content(out) == _content(ref)
    # Nothing failed left to retry but the deterministic failures.
    last = _run(toml, out, retry_failed=True)
    assert (last.ran, last.retried_failed, last.failed) == (2, 2, 2)


def test_a_suite_without_failures_says_none_failed(tmp_path):
    toml = _suite(tmp_path, TINY.replace('mutation = "sideways"', 'mutation = "ranking"'))
    s = _run(toml, tmp_path / "out")
    assert (s.ran, s.failed, s.failures) == (6, 0, []) and s.text().endswith("; none failed.")
    assert _run(toml, tmp_path / "out", retry_failed=True).ran == 0


# ---------------------------------------------------------------------------
# crashes and Ctrl-C
# ---------------------------------------------------------------------------


class _Crash(BaseException):
    """The process dying between two writes (nothing catches it)."""


def test_a_crash_between_a_jobs_two_part_writes_reruns_that_job(reference, tmp_path, monkeypatch):
    toml, ref = reference
    out = tmp_path / "out"
    real = S._write_atomic
    seen: list[str] = []

    def crash(table, path):
        if path.name == part_name(JOBS[4]):
            seen.append(path.parent.name)
            if len(seen) == 2:
                raise _Crash
        real(table, path)

    monkeypatch.setattr(S, "_write_atomic", crash)
    with pytest.raises(_Crash):
        _run(toml, out)
    monkeypatch.setattr(S, "_write_atomic", real)
    assert seen == ["generations", "runs"]
    # Committed: the four jobs before it.  Its generations part is there, ignored.
    assert read_runs_table(out).column("job_id").to_pylist() == JOBS[:4]
    assert (out / "generations" / part_name(JOBS[4])).is_file()
    assert {r["job_id"] for r in read_generations_table(out).to_pylist()} == {JOBS[1]}
    s = _run(toml, out)
    assert (s.resumed, s.ran, s.damaged) == (4, 2, [])
    assert _content(out) == _content(ref)


def test_ctrl_c_keeps_the_finished_jobs_and_a_rerun_finishes(reference, tmp_path, monkeypatch):
    toml, ref = reference
    out = tmp_path / "out"
    real = R.execute_job

    def interrupted(job):
        if job.job_id == JOBS[3]:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(R, "execute_job", interrupted)
    with pytest.raises(RunInterrupted) as info:
        _run(toml, out)
    s = info.value.summary
    assert (s.interrupted, s.ran, s.resumed, s.failed, s.total) == (True, 3, 0, 1, 6)
    assert s.text().startswith("suite tiny interrupted: 3 of 6 jobs stored")
    assert s.text().endswith(" Rerun the same command to resume.") and "--retry-failed" not in s.text()
    assert str(info.value) == s.text()
    session = read_manifest(out)["sessions"][-1]
    assert (session["interrupted"], session["ran"], session["failed"]) == (True, 3, 1) and "finished" in session
    monkeypatch.setattr(R, "execute_job", real)
    again = _run(toml, out)
    assert (again.resumed, again.ran, again.interrupted) == (3, 3, False)
    assert _content(out) == _content(ref)


def test_the_manifest_records_the_suite_and_each_session(reference, tmp_path):
    toml, _ = reference
    out = tmp_path / "out"
    _run(toml, out)
    _run(toml, out)
    m = read_manifest(out)
    assert (m["suite"], m["jobs"], m["job_ids"], m["source"], m["skipped"]) == ("tiny", 6, JOBS, toml, [])
    assert m["toml"] == TINY and m["definition"]["methods"]["bad"]["mutation"] == "sideways"
    assert {"mintet", "numpy", "ray", "pyarrow", "pandas", "python"} <= set(m["versions"])
    assert [(x["executor"], x["ran"], x["failed"], x["interrupted"], x["retried"]) for x in m["sessions"]] == [
        ("local", 6, 2, False, 0), ("local", 0, 0, False, 0)]
    assert m["started"] == m["sessions"][0]["started"] and all("finished" in x for x in m["sessions"])


def test_bad_arguments_are_one_line_errors(reference, tmp_path):
    toml, _ = reference
    with pytest.raises(InputError, match="^unknown executor 'dask'; choose from: ray, local$"):
        run_suite(toml, tmp_path / "o", executor="dask")
    with pytest.raises(InputError, match="^--address joins a Ray cluster: it needs --executor ray$"):
        run_suite(toml, tmp_path / "o", executor="local", address="auto")
    with pytest.raises(InputError, match="^workers must be at least 1, got 0$"):
        run_suite(toml, tmp_path / "o", executor="local", workers=0)
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="exists and is not a folder"):
        _run(toml, tmp_path / "file")
    assert not (tmp_path / "o").exists()
    one = _run(toml, tmp_path / "one", workers=1)
    assert one.notes == [] and one.workers == 1
    two = _run(toml, tmp_path / "two", workers=2)
    assert two.notes == ["the local executor runs one job at a time (--workers 2 applies to Ray)"]
    assert two.workers == 1 and two.text().endswith(
        "Note: the local executor runs one job at a time (--workers 2 applies to Ray). "
        "Failed jobs are kept as results; add --retry-failed to run them again.")


# ---------------------------------------------------------------------------
# on Ray: a stand-in that fixes the order of events
# ---------------------------------------------------------------------------


class _Exceptions:
    class RayError(Exception):
        pass

    class WorkerCrashedError(RayError):
        pass

    class NodeDiedError(RayError):
        pass

    class RayTaskError(RayError):  # a job's own exception, raised in the worker: not a system failure
        pass


class _FakeRay:
    """What _run_ray uses of Ray: remote(job) -> ref, wait (first submitted first ready), get, cancel.

    ``plan[job_id]`` lists what each attempt does: "ok" (runs execute_job), or
    the name of an exception in _Exceptions to raise from get.
    """

    exceptions = _Exceptions

    def __init__(self, plan: dict[str, list[str]], interrupt_after: int | None = None, cancel_fails: bool = False):
        self.plan = {k: list(v) for k, v in plan.items()}
        self.submitted: list[str] = []
        self.live: dict[int, object] = {}
        self.most = 0
        self.cancelled: list[str] = []
        self.gets = 0
        self.interrupt_after = interrupt_after
        self.cancel_fails = cancel_fails

    def submit(self, job):
        ref = len(self.submitted)
        self.submitted.append(job.job_id)
        self.live[ref] = job
        self.most = max(self.most, len(self.live))
        return ref

    def wait(self, refs, num_returns=1):
        assert num_returns == 1 and refs
        if self.interrupt_after is not None and self.gets >= self.interrupt_after:
            raise KeyboardInterrupt
        return [refs[0]], refs[1:]

    def get(self, ref):
        job = self.live.pop(ref)
        self.gets += 1
        what = self.plan.get(job.job_id, ["ok"]).pop(0) if self.plan.get(job.job_id) else "ok"
        if what == "ok":
            return execute_job(job)
        raise getattr(_Exceptions, what)(f"{what.lower()} says why\nmore lines")

    def cancel(self, ref, force=False):
        assert force
        self.cancelled.append(self.live[ref].job_id)
        if self.cancel_fails:
            raise RuntimeError("cannot cancel")


def _pool(fake, slots=2):
    return SimpleNamespace(ray=fake, slots=slots, remote=SimpleNamespace(remote=fake.submit))


def test_system_failures_are_retried_next_and_a_jobs_own_ray_error_is_not(reference):
    toml, _ = reference
    jobs = load_suite(toml).jobs()[:4]  # pulling, ga, bad, pulling
    fake = _FakeRay({jobs[0].job_id: ["WorkerCrashedError"],  # lost once, then fine
                     jobs[1].job_id: ["NodeDiedError"] * ATTEMPTS,  # lost every time
                     jobs[3].job_id: ["RayTaskError"]})  # a Ray error that is no system failure
    rows: list[tuple[str, dict]] = []
    retries: list[tuple[str, int, str]] = []
    R._run_ray(jobs, lambda job, row, gens: rows.append((job.job_id, row)), _pool(fake),
               lambda job, attempt, error: retries.append((job.job_id, attempt, error)))
    a, b, c, d = (j.job_id for j in jobs)
    # Two in flight at most; a retried job is the next one submitted.
    assert fake.most == 2
    assert fake.submitted == [a, b, a, b, c, b, d]
    assert retries == [(a, 2, "WorkerCrashedError: workercrashederror says why"),
                       (b, 2, "NodeDiedError: nodediederror says why"),
                       (b, 3, "NodeDiedError: nodediederror says why")]
    got = dict(rows)
    assert [j for j, _ in rows] == [a, c, b, d] and len(rows) == 4  # each job sunk once
    assert got[a]["status"] == "ok" and got[a]["best"] == execute_job(jobs[0])[0]["best"]
    assert got[b]["status"] == "failed" and got[b]["error"] == (
        f"NodeDiedError: nodediederror says why (a system failure, {ATTEMPTS} attempts)")
    assert got[c]["status"] == "failed" and got[c]["error"].startswith("InputError: unknown mutation")
    assert got[d]["error"] == "RayTaskError: raytaskerror says why"  # at once, not retried, no suffix
    assert fake.cancelled == []


def test_ctrl_c_on_ray_cancels_what_is_in_flight(reference):
    toml, _ = reference
    jobs = load_suite(toml).jobs()
    for fails in (False, True):  # a cancel that fails does not hide the interrupt
        fake = _FakeRay({}, interrupt_after=1, cancel_fails=fails)
        rows = []
        with pytest.raises(KeyboardInterrupt):
            R._run_ray(jobs, lambda job, row, gens: rows.append(job.job_id), _pool(fake, slots=3))
        assert rows == [JOBS[0]] and fake.submitted == JOBS[:4]
        assert fake.cancelled == JOBS[1:4]


def test_system_failure_names_are_rays():
    ray = pytest.importorskip("ray")
    missing = [n for n in R._SYSTEM_FAILURES if not isinstance(getattr(ray.exceptions, n, None), type)]
    assert missing == []
    assert R._system_failure(ray, ray.exceptions.WorkerCrashedError())
    assert not R._system_failure(ray, ray.exceptions.RayError())
    # Names a Ray version lacks are skipped, not an error.
    assert R._system_failure(SimpleNamespace(exceptions=_Exceptions), _Exceptions.NodeDiedError())
    assert not R._system_failure(SimpleNamespace(exceptions=_Exceptions), _Exceptions.RayTaskError())


def test_run_suite_on_ray_counts_retries_and_closes_its_pool(reference, tmp_path, monkeypatch):
    toml, ref = reference
    closed = []
    fake = _FakeRay({JOBS[1]: ["WorkerCrashedError"], JOBS[4]: ["NodeDiedError", "NodeDiedError"]})

    class Pool:
        def __init__(self, address, workers):
            assert (address, workers) == (None, 3)
            self.ray, self.slots, self.remote = fake, 2, SimpleNamespace(remote=fake.submit)

        def close(self):
            closed.append(True)

    monkeypatch.setattr(R, "_RayPool", Pool)
    out = tmp_path / "out"
    s = run_suite(toml, out, executor="ray", workers=3, progress=False)
    assert (s.ran, s.failed, s.workers, s.executor) == (6, 2, 2, "ray") and closed == [True]
    assert [j for j, _ in s.retried] == [JOBS[1], JOBS[4], JOBS[4]]
    assert "2 jobs lost to a system failure and run again (3 retries; first: sphere-n8-s0/ga: WorkerCrashedError: " in s.text()
    assert read_manifest(out)["sessions"][-1]["retried"] == 3
    assert _content(out) == _content(ref)
    # Nothing pending: no Ray at all.
    assert run_suite(toml, out, executor="ray", workers=3, progress=False).ran == 0 and closed == [True]


# ---------------------------------------------------------------------------
# what a job stores
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def kinds(tmp_path_factory):
    d = tmp_path_factory.mktemp("kinds")
    toml = _suite(d, EVERY_KIND, "kinds.toml")
    out = d / "out"
    assert _run(toml, out).failed == 0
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
    # Nothing is stored that verify does not accept.
    class No:
        reason = "a face in three tets"

        def __bool__(self):
            return False

    monkeypatch.setattr(R, "verify", lambda problem, tets: No())
    row, gens = execute_job(job)
    assert row["error"] == "AssertionError: invalid tetrahedralization: a face in three tets" and gens == []
    # An interrupt is not a failure.
    monkeypatch.setattr(R, "_run_ga", lambda job, problem: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        execute_job(job)


def test_one_line_errors():
    assert R._one_line(ValueError("bad\nworse")) == "ValueError: bad"
    assert R._one_line(ValueError("  \n")) == "ValueError" and R._one_line(KeyError()) == "KeyError"


def test_the_clock_records_each_rows_duration(monkeypatch):
    ticks = iter([10.0, 10.5, 12.0])
    monkeypatch.setattr(R, "time", SimpleNamespace(perf_counter=lambda: next(ticks)))
    c = R._Clock()
    c({"generation": 0})
    c()
    assert c.durations == [0.5, 1.5] and (c.at(0), c.at(1), c.at(2)) == (0.5, 1.5, None)


# ---------------------------------------------------------------------------
# what the user reads
# ---------------------------------------------------------------------------


def test_summary_texts():
    s = Summary("smoke", "out", "local", 1, 6, 0, 6, 0, 1.5)
    assert s.stored == 6
    assert s.text() == "suite smoke done: 6 of 6 jobs stored in out; 6 run now in 1.5 s (local, 1 worker); none failed."
    s = Summary("smoke", "out", "ray", 2, 10, 4, 5, 3, 2.25, notes=["x", "y"], failures=[("a/b", "E: e"), ("c/d", "F")],
                damaged=["runs/a.parquet: cut", "runs/b.parquet: cut"], damaged_dir="out/damaged/S",
                retried=[("a/b", "NodeDiedError: n"), ("a/b", "NodeDiedError: m"), ("e/f", "W")], retried_failed=2)
    assert s.stored == 9
    assert s.text() == (
        "suite smoke done: 9 of 10 jobs stored in out; 5 run now in 2.2 s (ray, 2 workers); 4 kept from an earlier "
        "run; 2 that had failed run again; 3 failed. 2 damaged part files moved to out/damaged/S and their jobs rerun "
        "(first: runs/a.parquet: cut). 2 jobs lost to a system failure and run again (3 retries; first: a/b: "
        "NodeDiedError: n). First failure: a/b: E: e (and 1 more). Note: x. Note: y. Failed jobs are kept as results; "
        "add --retry-failed to run them again.")
    s = Summary("smoke", "out", "ray", 1, 3, 0, 1, 1, 0.0, failures=[("a/b", "E")], damaged=["runs/a.parquet: cut"],
                damaged_dir="D", retried=[("a/b", "W")], interrupted=True)
    assert s.text() == (
        "suite smoke interrupted: 1 of 3 jobs stored in out; 1 run now in 0.0 s (ray, 1 worker); 1 failed. "
        "1 damaged part file moved to D and their jobs rerun (first: runs/a.parquet: cut). 1 job lost to a system "
        "failure and run again (1 retry; first: a/b: W). First failure: a/b: E. Rerun the same command to resume.")


def test_clock_text():
    assert [R._clock_text(s) for s in (0, 59.9, 61, 3599, 3600, 3725)] == [
        "0:00", "0:59", "1:01", "59:59", "1:00:00", "1:02:05"]


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _ticking(monkeypatch, start=100.0):
    now = [start]
    monkeypatch.setattr(R, "time", SimpleNamespace(perf_counter=lambda: now[0]))
    return now


def test_progress_lines_off_a_terminal(monkeypatch):
    now = _ticking(monkeypatch)
    out = io.StringIO()
    bar = Progress("tiny", 5, 1, stream=out)
    for t, job, status in ((101, "a", "ok"), (102, "b", "ok"), (103, "c", "failed"), (104, "d", "ok")):
        now[0] = t
        bar.update(job, status, None if status == "ok" else "E: x")
    bar.note("a note")
    bar.close()
    assert out.getvalue().splitlines() == [
        "tiny [####--------------------] 1/5  0:00  1 of 5 already stored",
        "tiny [#########---------------] 2/5  0:01  a",  # the first finished job: printed ...
        # ... "b", a second later, is not (one line per 5 s) ...
        "tiny [###################-----] 4/5  failed 1  0:03  FAILED c: E: x",  # ... failures always ...
        "tiny [########################] 5/5  failed 1  0:04  d",  # ... and the last one
        "a note",
    ]
    now[0] = 200.0
    bar.update("e", "ok")  # five seconds after the last line: printed
    assert out.getvalue().splitlines()[-1].endswith("  e") and bar.done == 6 and bar.failed == 1


def test_progress_on_a_terminal_redraws_one_line(monkeypatch):
    _ticking(monkeypatch)
    out = _Tty()
    bar = Progress("tiny", 3, 1, stream=out)
    assert out.getvalue() == ""  # nothing before the first job on a terminal
    bar.update("a", "failed", "E: x")
    bar.note("RETRY b")
    bar.update("b", "ok")
    bar.close()
    assert out.getvalue() == (
        "\rtiny [################--------] 2/3  failed 1  0:00  a"
        "\nFAILED a: E: x\n"
        "RETRY b\n"
        "\rtiny [########################] 3/3  failed 1  0:00  b"
        "\n")


def test_progress_off_is_silent():
    for bar in (Progress("tiny", 3, 1, enabled=False, stream=_Tty()), Progress("tiny", 0, 0, stream=io.StringIO())):
        bar.update("a", "failed", "E")
        bar.note("x")
        bar.close()
        assert bar.stream.getvalue() == "" and bar.failed == 1


# ---------------------------------------------------------------------------
# second mutation run: what each job stores, what the user reads
# ---------------------------------------------------------------------------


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
    members = R.initial_population(problem, "rp", p["population"], R.Stream(np.random.default_rng(rp["method_seed"])))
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
    one = {init: R.one_baseline(problem, init, r["method_seed"]).internal_edges for init in ("rp", "pulling")}
    assert one["rp"] != one["pulling"] and r["baseline_one"] == min(one.values())
    m = runs["memetic"]
    inits = sorted({s["init"] for s in json.loads(m["params"])["islands"]})
    assert m["baseline_one"] == min(R.one_baseline(problem, i, m["method_seed"]).internal_edges for i in inits)


def test_a_local_search_logs_one_island(kinds):
    _, _, gens = kinds
    ls = [g for g in gens if g["method"] == "ls"]
    assert ls and {g["island"] for g in ls} == {0} and {g["init"] for g in ls} == {"rp"}


def test_a_rows_seconds_are_the_jobs_own(kinds):
    toml, _, _ = kinds
    job = load_suite(toml).jobs()[2]
    for j in (job, dataclasses.replace(job, method_kind="annealing")):
        t0 = R.time.perf_counter()
        row, _ = execute_job(j)
        assert 0 <= row["seconds"] <= R.time.perf_counter() - t0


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


def test_run_suite_takes_a_suite_object(reference, tmp_path):
    toml, ref = reference
    out = tmp_path / "out"
    s = run_suite(load_suite(toml), out, executor="local", progress=False)
    assert (s.ran, s.failed) == (6, 2) and _content(out) == _content(ref)


def test_the_manifest_is_on_disk_before_the_first_job_runs(reference, tmp_path, monkeypatch):
    toml, _ = reference
    out = tmp_path / "out"
    seen = []
    real = R.execute_job

    def spy(job):
        seen.append(read_manifest(out)["sessions"])
        return real(job)

    monkeypatch.setattr(R, "execute_job", spy)
    _run(toml, out)
    first = seen[0]
    assert len(seen) == 6 and len(first) == 1
    assert set(first[0]) == {"started", "executor", "address", "workers"}  # no "damaged": nothing was
    assert set(read_manifest(out)["sessions"][0]) == {"started", "executor", "address", "workers", "interrupted",
                                                       "ran", "failed", "retried", "finished"}


def test_summary_times_and_workers(reference, tmp_path):
    toml, ref = reference
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    t0 = R.time.perf_counter()
    s = _run(toml, out)
    assert 0 <= s.seconds <= R.time.perf_counter() - t0
    # Nothing pending: no Ray is started, and the summary names the workers asked for (one by default).
    assert run_suite(toml, out, executor="ray", workers=3, progress=False).workers == 3
    assert run_suite(toml, out, executor="ray", progress=False).workers == 1
    assert run_suite(toml, out, executor="local", workers=3, progress=False).workers == 1


def test_the_progress_a_suite_prints(reference, tmp_path, monkeypatch):
    """Off a terminal: a line per failure, the first and the last job; on a terminal one redrawn line,
    closed by a newline; a damaged part is named, with what happens to its job."""
    toml, ref = reference
    out = tmp_path / "out"
    err = io.StringIO()
    monkeypatch.setattr(R.sys, "stderr", err)
    run_suite(toml, out, executor="local")
    lines = err.getvalue().splitlines()
    assert lines[0].split()[2] == "1/6" and lines[0].split("  ")[-1] == JOBS[0]  # the first job, whenever it ends
    assert sum("FAILED sphere-n8-s" in x for x in lines) == 2 and lines[-1].split()[2] == "6/6"
    # a cut-off part and a stray: both named, only the first reruns a job
    store = Store(out)
    p = store.runs / part_name(JOBS[1])
    p.write_bytes(p.read_bytes()[:40])
    (store.runs / "zzz.parquet").write_bytes(b"x")
    tty = _Tty()
    monkeypatch.setattr(R.sys, "stderr", tty)
    run_suite(toml, out, executor="local")
    text = tty.getvalue()
    notes = [x for x in text.splitlines() if x.startswith("damaged part moved to ")]
    assert len(notes) == 2 and text.endswith("\n") and "\r" in text
    assert notes[0].endswith("; rerunning its job") and f"runs/{part_name(JOBS[1])}: " in notes[0]
    assert "runs/zzz.parquet: not a part of any job of this suite" in notes[1] and not notes[1].endswith("job")


def test_retries_are_announced(reference, tmp_path, monkeypatch):
    toml, _ = reference
    fake = _FakeRay({JOBS[1]: ["WorkerCrashedError"]})

    class Pool:
        def __init__(self, address, workers):
            self.ray, self.slots, self.remote = fake, 2, SimpleNamespace(remote=fake.submit)

        def close(self):
            pass

    monkeypatch.setattr(R, "_RayPool", Pool)
    err = io.StringIO()
    monkeypatch.setattr(R.sys, "stderr", err)
    run_suite(toml, tmp_path / "out", executor="ray")
    retry = [x for x in err.getvalue().splitlines() if x.startswith("RETRY")]
    assert len(retry) == 1 and retry[0].startswith(
        f"RETRY {JOBS[1]} (attempt 2 of {ATTEMPTS}) after a system failure: WorkerCrashedError")


def test_clock_text_minutes_and_hours():
    assert [R._clock_text(s) for s in (120, 3540, 7199, 7200, 90061)] == ["2:00", "59:00", "1:59:59", "2:00:00", "25:01:01"]


class _Recorder:
    """A stream that remembers what was written but not yet flushed; no isatty at all."""

    def __init__(self):
        self.text, self.pending = "", ""

    def write(self, s):
        self.text += s
        self.pending += s

    def flush(self):
        self.pending = ""


class _TtyRecorder(_Recorder):
    def isatty(self):
        return True


def test_progress_flushes_everything_it_writes(monkeypatch):
    _ticking(monkeypatch)
    for stream in (_Recorder(), _TtyRecorder()):
        bar = Progress("tiny", 3, 1, stream=stream)
        for call in (lambda: bar.update("a", "ok"), lambda: bar.update("b", "failed", "E"), lambda: bar.note("x"),
                     bar.close):
            call()
            assert stream.pending == ""
        assert stream.text


def test_progress_on_a_stream_without_isatty_and_of_one_job(monkeypatch):
    _ticking(monkeypatch)
    s = _Recorder()
    bar = Progress("one", 1, 0, stream=s)
    bar.update("a", "ok")
    assert s.text == "one [########################] 1/1  0:00  a\n"


def test_progress_notes_on_a_terminal_start_their_own_line(monkeypatch):
    _ticking(monkeypatch)
    out = _Tty()
    bar = Progress("tiny", 3, 0, stream=out)
    bar.note("first")  # before any bar: no blank line
    bar.update("a", "ok")
    bar.note("second")  # after the bar: a newline first
    bar.note("third")
    assert out.getvalue() == "first\n\rtiny [########----------------] 1/3  0:00  a\nsecond\nthird\n"


def test_progress_off_a_terminal_prints_every_five_seconds(monkeypatch):
    now = _ticking(monkeypatch, start=3.0)
    out = io.StringIO()
    bar = Progress("tiny", 9, 0, stream=out)
    for t, job in ((3.0, "a"), (7.9, "b"), (8.0, "c"), (12.9, "d"), (13.0, "e")):
        now[0] = t
        bar.update(job, "ok")
    # the first job even 3 s after the clock's zero; then one line per 5 s, 5.0 s included
    assert [x.split()[-1] for x in out.getvalue().splitlines()] == ["a", "c", "e"]


def test_a_generation_row_of_a_history_without_population_statistics(kinds):
    """A row with only a generation and a best (a search without a population) stores nulls, not zeros."""
    toml, _, _ = kinds
    job = load_suite(toml).jobs()[2]
    row = R._gen_row(job, {"generation": 4, "best": 7}, 0, "rp", 0.5)
    assert (row["generation"], row["best"], row["island"], row["init"], row["seconds"]) == (4, 7, 0, "rp", 0.5)
    assert row["mean"] is row["worst"] is row["distinct"] is row["flips_23"] is None and row["migrants_in"] == 0
    assert R._gen_row(job, {"generation": 0, "best": 7, "mean": 8}, 1, None, None)["mean"] == 8.0
