"""The runner's promises, pinned on tiny suites in-process (and on a stand-in Ray).

- resume refuses a folder whose manifest holds another suite definition, even
  one with the same job ids (changed parameters); ``--no-resume`` starts clean;
- a rerun counts every stored failure, and ``--retry-failed`` reruns exactly those;
- a crash inside a commit, Ctrl-C, or a SIGKILL at any durable step (of the run,
  or of the resume that repairs it) loses only what was not committed: a rerun
  runs it again and the folder ends as an undisturbed run;
- one run at a time writes into a folder;
- on Ray (a stand-in that fixes the order of events) retries are counted and announced
  and the session is closed; the summary and the progress a suite prints.

tests/test_runner.py runs the same machinery end to end (``mintet run``, a real Ray,
a lost node); this file pins the details those runs cannot see.
"""

from __future__ import annotations

import io
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mintet.errors import InputError
from mintet.islands import parts as P
from mintet.islands import runner as R
from mintet.islands import store as S
from mintet.islands.jobs import failed_row
from mintet.islands.runner import ATTEMPTS, RunInterrupted, Summary, run_suite
from mintet.islands.store import Store, read_generations_table, read_manifest, read_runs_table
from mintet.islands.suite import load_suite
from suite_runs import JOBS, TINY, FakeRay, content, fake_session, run_local, split_parts, write_suite

BIN = Path(sys.executable).parent


def _mintet(*args: str) -> list[str]:
    exe = BIN / "mintet"
    return [str(exe), *args] if exe.exists() else [sys.executable, "-m", "mintet.cli.main", *args]


# ---------------------------------------------------------------------------
# the tiny suite: resume, failures, interruptions, what the user reads
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """(suite path, its undisturbed in-process run)."""
    d = tmp_path_factory.mktemp("tiny")
    toml = write_suite(d)
    out = d / "out"
    s = run_local(toml, out)
    assert (s.total, s.ran, s.failed) == (6, 6, 2)
    return toml, out


def test_resume_refuses_a_changed_definition_even_with_the_same_job_ids(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    assert run_local(toml, out).ran == 6
    again = run_local(toml, out)  # unchanged: resumed, nothing to do
    assert (again.resumed, again.ran, again.failed) == (6, 0, 2)
    changed = write_suite(tmp_path, TINY.replace("generations = 3", "generations = 4"), "changed.toml")
    assert [j.job_id for j in load_suite(changed).jobs()] == JOBS == [j.job_id for j in load_suite(toml).jobs()]
    msg = f"^{str(out)!r} holds results of a different suite definition \\('tiny'\\); use another --out or --no-resume$"
    with pytest.raises(InputError, match=msg):
        run_local(changed, out)
    more = write_suite(tmp_path, TINY.replace("sets = 2", "sets = 3"), "more.toml")
    with pytest.raises(InputError, match="different suite definition"):
        run_local(more, out)
    # The refused runs changed nothing.
    assert content(out) == content(ref) and len(read_manifest(out)["sessions"]) == 2
    # --no-resume: a clean start under the new definition.
    fresh = run_local(changed, out, resume=False)
    assert (fresh.resumed, fresh.ran) == (0, 6)
    m = read_manifest(out)
    assert m["definition"]["ga"]["generations"] == 4 and len(m["sessions"]) == 1
    assert run_local(changed, out).ran == 0


def test_a_manifest_of_other_job_ids_is_refused(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    run_local(toml, out)
    m = read_manifest(out)
    Store(out).write_manifest(dict(m, job_ids=m["job_ids"][:-1]))
    with pytest.raises(InputError, match="different suite definition"):
        run_local(toml, out)


def test_a_manifest_that_does_not_read_stops_a_resume_and_says_how_to_start_afresh(tiny, tmp_path):
    """Without the manifest a resume cannot tell this suite's results from another definition's: it stops,
    leaving the folder as it was, and --no-resume starts afresh."""
    toml, ref = tiny
    out = tmp_path / "out"
    run_local(toml, out)
    (out / "manifest.json").write_bytes(b"\x93NUMPY")
    before = content(out)
    with pytest.raises(InputError, match="not a UTF-8 text file; it tells which suite the folder holds: "
                                         "--no-resume starts the folder afresh$"):
        run_local(toml, out)
    assert content(out) == before
    assert run_local(toml, out, resume=False).ran == 6 and content(out) == content(ref)


def test_a_rerun_counts_every_stored_failure_and_retry_failed_reruns_exactly_those(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    first = run_local(toml, out)
    assert (first.ran, first.failed, [j for j, _ in first.failures]) == (6, 2, [JOBS[2], JOBS[5]])
    assert first.failures[0][1] == "InputError: unknown mutation 'sideways'; choose from: random, ranking"
    # A job that succeeds on its own, stored as failed (as a lost worker leaves it).
    job = load_suite(toml).jobs()[1]
    store = Store(out)
    store.scan()
    assert store.drop([job.job_id]) == 1
    store.write_job(failed_row(job, "WorkerCrashedError: gone (a system failure, 3 attempts)"), [])
    kept = run_local(toml, out)
    assert (kept.resumed, kept.ran, kept.failed, kept.retried_failed, kept.failures) == (6, 0, 3, 0, [])
    assert kept.text().endswith("3 failed. Failed jobs are kept as results; add --retry-failed to run them again.")
    again = run_local(toml, out, retry_failed=True)
    assert (again.resumed, again.ran, again.retried_failed, again.failed) == (3, 3, 3, 2)
    assert [j for j, _ in again.failures] == [JOBS[2], JOBS[5]]
    assert "3 that had failed run again" in again.text()
    assert content(out) == content(ref)
    # Nothing failed left to retry but the deterministic failures.
    last = run_local(toml, out, retry_failed=True)
    assert (last.ran, last.retried_failed, last.failed) == (2, 2, 2)


def test_a_suite_without_failures_says_none_failed(tmp_path):
    toml = write_suite(tmp_path, TINY.replace('mutation = "sideways"', 'mutation = "ranking"'))
    s = run_local(toml, tmp_path / "out")
    assert (s.ran, s.failed, s.failures) == (6, 0, []) and s.text().endswith("; none failed.")
    assert run_local(toml, tmp_path / "out", retry_failed=True).ran == 0


class _Crash(BaseException):
    """The process dying between two writes (nothing catches it)."""


def test_a_crash_inside_a_commit_loses_only_that_batch(tiny, tmp_path, monkeypatch):
    toml, ref = tiny
    out = tmp_path / "out"
    renamed: list[str] = []

    def crash(label):  # the fifth job's commit, between its two parts
        if label.startswith("renamed"):
            renamed.append(label.split()[1].split("/")[0])
            if len(renamed) == 9:
                raise _Crash

    monkeypatch.setattr(P, "checkpoint", crash)
    with pytest.raises(_Crash):
        run_local(toml, out, batch_seconds=0)
    monkeypatch.setattr(P, "checkpoint", None)
    assert renamed == ["generations", "runs"] * 4 + ["generations"]
    # Committed: the four jobs before it.  Its generations part is there, read by no reader.
    assert read_runs_table(out).column("job_id").to_pylist() == JOBS[:4]
    assert len(list((out / "generations").glob("*.parquet"))) == 5
    assert {r["job_id"] for r in read_generations_table(out).to_pylist()} == {JOBS[1]}
    s = run_local(toml, out)
    assert (s.resumed, s.ran) == (4, 2) and [d.split(": ", 1)[1] for d in s.damaged] == [
        "no runs part (a commit that did not finish)"]
    assert content(out) == content(ref)


def test_ctrl_c_keeps_the_finished_jobs_and_a_rerun_finishes(tiny, tmp_path, monkeypatch):
    toml, ref = tiny
    out = tmp_path / "out"
    real = R.execute_job

    def interrupted(job):
        if job.job_id == JOBS[3]:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(R, "execute_job", interrupted)
    with pytest.raises(RunInterrupted) as info:
        run_local(toml, out)
    s = info.value.summary
    assert (s.interrupted, s.ran, s.resumed, s.failed, s.total) == (True, 3, 0, 1, 6)
    assert s.text().startswith("suite tiny interrupted: 3 of 6 jobs stored")
    assert s.text().endswith(" Rerun the same command to resume.") and "--retry-failed" not in s.text()
    assert str(info.value) == s.text()
    session = read_manifest(out)["sessions"][-1]
    assert (session["interrupted"], session["ran"], session["failed"]) == (True, 3, 1) and "finished" in session
    monkeypatch.setattr(R, "execute_job", real)
    again = run_local(toml, out)
    assert (again.resumed, again.ran, again.interrupted) == (3, 3, False)
    assert content(out) == content(ref)


def test_resume_after_compaction_skips_exactly_the_stored_jobs(tiny, tmp_path, monkeypatch):
    """A run interrupted after four jobs, committed a job at a time (four parts), then `mintet compact`:
    the rerun finds exactly those four, in one part the index names, and runs the other two."""
    toml, ref = tiny
    out = tmp_path / "out"
    real = R.execute_job
    monkeypatch.setattr(R, "execute_job", lambda job: (_ for _ in ()).throw(KeyboardInterrupt) if job.job_id == JOBS[4]
                        else real(job))
    with pytest.raises(RunInterrupted):
        run_local(toml, out, batch_seconds=0)
    monkeypatch.setattr(R, "execute_job", real)
    assert len(list((out / "runs").glob("*.parquet"))) == 4
    assert S.compact_folder(out) == f"{out}: 4 parts merged into 1; 1 part now holds 4 jobs"
    (part,) = Store(out).read_index().values()
    assert part.jobs == tuple(JOBS[:4]) and part.failed == {JOBS[2]} and len(part.supersedes) == 4
    ran = []
    monkeypatch.setattr(R, "execute_job", lambda job: ran.append(job.job_id) or real(job))
    again = run_local(toml, out)
    assert (again.resumed, again.ran, ran) == (4, 2, JOBS[4:])
    assert content(out) == content(ref)


def test_the_manifest_records_the_suite_and_each_session(tiny, tmp_path):
    toml, _ = tiny
    out = tmp_path / "out"
    run_local(toml, out)
    run_local(toml, out)
    m = read_manifest(out)
    assert (m["suite"], m["jobs"], m["job_ids"], m["source"], m["skipped"]) == ("tiny", 6, JOBS, toml, [])
    assert m["toml"] == TINY and m["definition"]["methods"]["bad"]["mutation"] == "sideways"
    assert {"mintet", "numpy", "ray", "pyarrow", "pandas", "python"} <= set(m["versions"])
    assert [(x["executor"], x["ran"], x["failed"], x["interrupted"], x["retried"]) for x in m["sessions"]] == [
        ("local", 6, 2, False, 0), ("local", 0, 0, False, 0)]
    assert m["started"] == m["sessions"][0]["started"] and all("finished" in x for x in m["sessions"])


def test_bad_arguments_are_one_line_errors(tiny, tmp_path):
    toml, _ = tiny
    with pytest.raises(InputError, match="^unknown executor 'dask'; choose from: ray, local$"):
        run_suite(toml, tmp_path / "o", executor="dask")
    with pytest.raises(InputError, match="^--address joins a Ray cluster: it needs --executor ray$"):
        run_suite(toml, tmp_path / "o", executor="local", address="auto")
    with pytest.raises(InputError, match="^workers must be at least 1, got 0$"):
        run_suite(toml, tmp_path / "o", executor="local", workers=0)
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="exists and is not a folder"):
        run_local(toml, tmp_path / "file")
    assert not (tmp_path / "o").exists()
    one = run_local(toml, tmp_path / "one", workers=1)
    assert one.notes == [] and one.workers == 1
    two = run_local(toml, tmp_path / "two", workers=2)
    assert two.notes == ["the local executor runs one job at a time (--workers 2 applies to Ray)"]
    assert two.workers == 1 and two.text().endswith(
        "Note: the local executor runs one job at a time (--workers 2 applies to Ray). "
        "Failed jobs are kept as results; add --retry-failed to run them again.")


def test_run_suite_on_ray_counts_retries_and_closes_its_pool(tiny, tmp_path, monkeypatch):
    toml, ref = tiny
    seen = []
    fake = FakeRay({JOBS[1]: ["WorkerCrashedError"], JOBS[4]: ["NodeDiedError", "NodeDiedError"]})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, seen))
    out = tmp_path / "out"
    s = run_suite(toml, out, executor="ray", workers=3, progress=False)
    assert (s.ran, s.failed, s.workers, s.executor) == (6, 2, 2, "ray") and seen == [(None, 3), "closed"]
    assert [j for j, _ in s.retried] == [JOBS[1], JOBS[4], JOBS[4]]
    assert "2 jobs lost to a system failure and run again (3 retries; first: sphere-n8-s0/ga: WorkerCrashedError: " in s.text()
    assert read_manifest(out)["sessions"][-1]["retried"] == 3
    assert content(out) == content(ref)
    # Nothing pending: no Ray at all.
    assert run_suite(toml, out, executor="ray", workers=3, progress=False).ran == 0 and seen == [(None, 3), "closed"]


def test_the_local_lane_runs_the_first_jobs_while_ray_starts(tiny, tmp_path, monkeypatch):
    """While a (slow) private Ray starts, the first jobs run in this process; Ray gets exactly the
    others, and the folder holds what the in-process run stores, each job once."""
    toml, ref = tiny
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, seen := [], lane_jobs=2))
    out = tmp_path / "out"
    s = run_suite(toml, out, executor="ray", workers=2, progress=False)
    lane = [j for j in JOBS if j not in fake.submitted]
    assert (s.ran, s.failed) == (6, 2) and seen == [(None, 2), "closed"]
    assert len(lane) >= 2 and lane == JOBS[:len(lane)] and fake.submitted == JOBS[len(lane):]
    assert s.while_starting == len(lane) and f"(ray, 2 workers; {len(lane)} of them here while Ray started)" in s.text()
    assert content(out) == content(ref)


@pytest.mark.parametrize("fail", [KeyboardInterrupt(), InputError("cannot start or join a local Ray: no")])
def test_ctrl_c_or_a_failed_start_keeps_the_jobs_the_lane_finished(tiny, tmp_path, monkeypatch, fail):
    toml, ref = tiny
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, seen := [], lane_jobs=2, fail=fail))
    out = tmp_path / "out"
    with pytest.raises(RunInterrupted if isinstance(fail, KeyboardInterrupt) else InputError) as info:
        run_suite(toml, out, executor="ray", workers=2, progress=False)
    assert fake.submitted == [] and seen == [(None, 2)]
    stored = read_runs_table(out).column("job_id").to_pylist()
    assert len(stored) >= 2 and sorted(stored) == sorted(JOBS[:len(stored)])
    if isinstance(fail, KeyboardInterrupt):
        assert info.value.summary.interrupted and info.value.summary.ran == len(stored)
    again = run_local(toml, out)
    assert (again.resumed, again.ran) == (len(stored), 6 - len(stored)) and content(out) == content(ref)


def _slow_job(monkeypatch, job_id: str, seconds: float):
    """execute_job with ``job_id`` taking ``seconds`` more; events: it started, it ended."""
    import threading

    started, ended = threading.Event(), threading.Event()
    real = R.execute_job

    def execute(job):
        if job.job_id != job_id:
            return real(job)
        started.set()
        time.sleep(seconds)
        out = real(job)
        ended.set()
        return out

    monkeypatch.setattr(R, "execute_job", execute)
    return started, ended


def test_the_job_the_lane_runs_when_ray_is_up_is_waited_for_and_stored(tiny, tmp_path, monkeypatch):
    toml, ref = tiny
    started, _ = _slow_job(monkeypatch, JOBS[1], 0.5)
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, [], until=started.is_set))  # Ray is up mid-job
    s = run_suite(toml, tmp_path / "out", executor="ray", workers=2, progress=False)
    assert fake.submitted == JOBS[2:] and (s.ran, s.while_starting) == (6, 2)
    assert content(tmp_path / "out") == content(ref)


def test_ctrl_c_drops_the_job_the_lane_is_running(tiny, tmp_path, monkeypatch):
    """Interrupted while the lane runs a job, the run stores what was finished; that job's result,
    coming after the run has ended, is not written (it would be a part behind the index's back)."""
    toml, ref = tiny
    started, ended = _slow_job(monkeypatch, JOBS[1], 0.5)
    monkeypatch.setattr(R, "ray_session", fake_session(FakeRay({}), [], until=started.is_set, fail=KeyboardInterrupt()))
    out = tmp_path / "out"
    with pytest.raises(RunInterrupted) as info:
        run_suite(toml, out, executor="ray", workers=2, progress=False, batch_seconds=0)
    assert ended.wait(10)
    time.sleep(0.2)  # what the lane would do with the result, it has done by now
    assert info.value.summary.ran == 1 and read_runs_table(out).column("job_id").to_pylist() == JOBS[:1]
    again = run_local(toml, out)
    assert (again.resumed, again.ran) == (1, 5) and content(out) == content(ref)


def test_a_failure_in_the_lane_is_the_runs_failure(tiny, tmp_path, monkeypatch):
    """The store failing under a job the lane ran is raised by the run, not lost in the thread."""
    import threading

    failed = threading.Event()
    real = S.BatchWriter.add

    def add(self, row, gens):
        if threading.current_thread().name == "mintet-local-lane":
            failed.set()
            raise OSError("disk full")
        return real(self, row, gens)

    monkeypatch.setattr(S.BatchWriter, "add", add)
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, [], until=failed.is_set))
    with pytest.raises(OSError, match="disk full"):
        run_suite(tiny[0], tmp_path / "out", executor="ray", workers=2, progress=False)


def test_a_suite_with_less_work_than_a_private_rays_start_never_starts_one(tiny, tmp_path, monkeypatch):
    """With ``ray_after`` the jobs run here first; a suite done before its work left looked like more than
    that never enters a Ray session (its start and stop would cost more than they save): the folder holds
    the in-process tables and the summary says so.  A Ray already running, an address or $RAY_ADDRESS
    (nothing private to start) is used at once."""
    toml, ref = tiny
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, seen := []))
    monkeypatch.setattr(R, "starts_private", lambda address: True)
    out = tmp_path / "out"
    s = run_suite(toml, out, executor="ray", workers=2, progress=False, ray_after=60)
    assert seen == [] and fake.submitted == [] and (s.ran, s.failed, s.ray_started) == (6, 2, False)
    assert s.workers == 1 and "(ray not started: " in s.text() and "s of work, run here)" in s.text()
    assert content(out) == content(ref) and read_manifest(out)["sessions"][-1]["ray_started"] is False
    monkeypatch.setattr(R, "starts_private", lambda address: address is None)
    s = run_suite(toml, tmp_path / "joined", executor="ray", address="10.0.0.1:6379", workers=2, progress=False,
                  ray_after=60)
    assert seen == [("10.0.0.1:6379", 2), "closed"] and fake.submitted == JOBS and s.ray_started
    assert content(tmp_path / "joined") == content(ref)
    for bad in (dict(ray_after=-1), dict(batch_seconds=-0.5), dict(task_seconds=-0.5)):
        with pytest.raises(InputError, match="batch, task and ray-after seconds must be >= 0"):
            run_suite(toml, tmp_path / "bad", executor="ray", **bad)
    s = run_local(toml, tmp_path / "zero", batch_seconds=0, task_seconds=0)  # 0 s: every job its own commit
    assert (s.ran, s.while_starting) == (6, 0) and "while Ray started" not in s.text()


def test_a_private_ray_starts_once_the_work_left_looks_like_more_than_ray_after(tiny, tmp_path, monkeypatch):
    """Jobs of 0.1 s, 6 of them: after the second (the first may be a warm-up), the four left look like
    0.4 s, more than 0.25: Ray is started (the lane goes on while it starts) and gets the rest; every
    job is stored once."""
    toml, ref = tiny
    real = R.execute_job
    monkeypatch.setattr(R, "execute_job", lambda job: (time.sleep(0.1), real(job))[1])
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, seen := [], lane_jobs=3))  # its start: 3 jobs long
    monkeypatch.setattr(R, "starts_private", lambda address: True)
    s = run_suite(toml, tmp_path / "out", executor="ray", workers=2, progress=False, ray_after=0.25)
    lane = [j for j in JOBS if j not in fake.submitted]
    assert seen == [(None, 2), "closed"] and s.ray_started and 3 <= len(lane) < 5
    assert lane == JOBS[:len(lane)] and fake.submitted == JOBS[len(lane):] and s.while_starting == len(lane)
    assert content(tmp_path / "out") == content(ref)
    # A session that does not run the lane (as a joined one would not): the runner stops it itself
    # before Ray gets the queue, so no job runs twice.
    fake = FakeRay({})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, []))
    s = run_suite(toml, tmp_path / "again", executor="ray", workers=2, progress=False, ray_after=0.25)
    lane = [j for j in JOBS if j not in fake.submitted]
    assert 2 <= len(lane) < 5 and fake.submitted == JOBS[len(lane):] and s.while_starting == len(lane)
    assert content(tmp_path / "again") == content(ref)


def test_ctrl_c_before_ray_is_started_keeps_what_the_lane_finished(tiny, tmp_path, monkeypatch):
    toml, ref = tiny
    real_job = R.execute_job
    monkeypatch.setattr(R, "execute_job", lambda job: (time.sleep(0.05), real_job(job))[1])  # asked between jobs
    monkeypatch.setattr(R, "ray_session", fake_session(fake := FakeRay({}), seen := []))
    monkeypatch.setattr(R, "starts_private", lambda address: True)
    real = R.LocalLane.work_left

    def work_left(self):
        if self.ran >= 2:
            raise KeyboardInterrupt
        return real(self)
    monkeypatch.setattr(R.LocalLane, "work_left", work_left)
    out = tmp_path / "out"
    with pytest.raises(RunInterrupted) as info:
        run_suite(toml, out, executor="ray", workers=2, progress=False, ray_after=60, batch_seconds=1000)
    assert seen == [] and fake.submitted == [] and info.value.summary.interrupted
    stored = read_runs_table(out).column("job_id").to_pylist()
    assert len(stored) >= 2 and sorted(stored) == sorted(JOBS[:len(stored)])
    again = run_local(toml, out)
    assert (again.resumed, again.ran) == (len(stored), 6 - len(stored)) and content(out) == content(ref)


def test_a_failure_in_the_lane_before_ray_is_started_is_the_runs_failure(tiny, tmp_path, monkeypatch):
    real = S.BatchWriter.add

    def add(self, row, gens):
        if row["job_id"] == JOBS[3]:
            raise OSError("disk full")
        return real(self, row, gens)

    monkeypatch.setattr(S.BatchWriter, "add", add)
    monkeypatch.setattr(R, "ray_session", fake_session(FakeRay({}), seen := []))
    monkeypatch.setattr(R, "starts_private", lambda address: True)
    with pytest.raises(OSError, match="disk full"):
        run_suite(tiny[0], tmp_path / "out", executor="ray", workers=2, progress=False, ray_after=60)
    assert seen == []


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


def test_run_suite_takes_a_suite_object(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    s = run_suite(load_suite(toml), out, executor="local", progress=False)
    assert (s.ran, s.failed) == (6, 2) and content(out) == content(ref)


def test_the_manifest_is_on_disk_before_the_first_job_runs(tiny, tmp_path, monkeypatch):
    toml, _ = tiny
    out = tmp_path / "out"
    seen = []
    real = R.execute_job

    def spy(job):
        seen.append(read_manifest(out)["sessions"])
        return real(job)

    monkeypatch.setattr(R, "execute_job", spy)
    run_local(toml, out)
    first = seen[0]
    assert len(seen) == 6 and len(first) == 1
    assert set(first[0]) == {"started", "executor", "address", "workers"}  # no "damaged": nothing was
    session = read_manifest(out)["sessions"][0]
    assert set(session) == {"started", "executor", "address", "workers", "interrupted", "ran", "failed", "retried",
                            "commits", "compacted", "finished"}
    assert (session["commits"], session["compacted"]) == (1, 0)  # six fast jobs: one batch, nothing to merge


def test_summary_times_and_workers(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    shutil.copytree(ref, out)
    t0 = time.perf_counter()
    s = run_local(toml, out)
    assert 0 <= s.seconds <= time.perf_counter() - t0
    # Nothing pending: no Ray is started, and the summary names the workers asked for (one by default).
    assert run_suite(toml, out, executor="ray", workers=3, progress=False).workers == 3
    assert run_suite(toml, out, executor="ray", progress=False).workers == 1
    assert run_suite(toml, out, executor="local", workers=3, progress=False).workers == 1


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_the_progress_a_suite_prints(tiny, tmp_path, monkeypatch):
    """Off a terminal: a line per failure, the first and the last job; on a terminal one redrawn line,
    closed by a newline; a damaged part is named, with what happens to its job."""
    toml, ref = tiny
    out = tmp_path / "out"
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    run_suite(toml, out, executor="local")
    lines = err.getvalue().splitlines()
    assert lines[0].split()[2] == "1/6" and lines[0].split("  ")[-1] == JOBS[0]  # the first job, whenever it ends
    assert sum("FAILED sphere-n8-s" in x for x in lines) == 2 and lines[-1].split()[2] == "6/6"
    # a cut-off part and a stray: both named, only the first reruns a job (the index knows it held one)
    store = Store(out)
    p = store.runs / split_parts(out)[1]
    p.write_bytes(p.read_bytes()[:40])
    (store.runs / "zzz.parquet").write_bytes(b"x")
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    run_suite(toml, out, executor="local")
    text = tty.getvalue()
    notes = [x for x in text.splitlines() if x.startswith("damaged part moved to ")]
    assert len(notes) == 2 and text.endswith("\n") and "\r" in text
    assert notes[0].endswith("; rerunning its 1 job") and f"runs/{p.name}: unreadable (" in notes[0]
    assert "runs/zzz.parquet: unreadable (" in notes[1] and not notes[1].endswith("job")


def test_retries_are_announced(tiny, tmp_path, monkeypatch):
    toml, _ = tiny
    fake = FakeRay({JOBS[1]: ["WorkerCrashedError"]})
    monkeypatch.setattr(R, "ray_session", fake_session(fake, []))
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    run_suite(toml, tmp_path / "out", executor="ray")
    retry = [x for x in err.getvalue().splitlines() if x.startswith("RETRY")]
    assert len(retry) == 1 and retry[0].startswith(
        f"RETRY {JOBS[1]} (attempt 2 of {ATTEMPTS}) after a system failure: WorkerCrashedError")


# ---------------------------------------------------------------------------
# SIGKILL at every durable step; two runs into one folder
# ---------------------------------------------------------------------------

PAIR = TINY.replace("sets = 2", "sets = 1").replace('''[methods.bad]
kind = "ga"
mutation = "sideways"
''', "")


def _killed_at(k: int, run) -> None:
    """Run ``run()`` in a forked child that SIGKILLs itself at the store's k-th durable step."""
    pid = os.fork()
    if pid == 0:  # the child: never returns
        try:
            count = [0]

            def kill(label):
                count[0] += 1
                if count[0] == k:
                    os.kill(os.getpid(), signal.SIGKILL)

            P.checkpoint = kill
            run()
        finally:
            os._exit(3)  # not killed: k was past the last step
    _, status = os.waitpid(pid, 0)
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL, f"step {k} not reached"


def _steps(run) -> list[str]:
    steps: list[str] = []
    P.checkpoint = steps.append
    try:
        run()
    finally:
        P.checkpoint = None
    return steps


def test_a_run_killed_at_any_durable_step_resumes_to_the_same_tables(tmp_path):
    """A SIGKILL between any two writes of a run (kill points injected at each durable step: every
    temp file written, rename, folder sync, deletion, index and manifest write): the rerun stores every
    job exactly once, and the folder ends as an undisturbed run's, its index agreeing with its parts."""
    toml = write_suite(tmp_path, PAIR)
    ref = tmp_path / "ref"
    steps = _steps(lambda: run_local(toml, ref, batch_seconds=0))
    assert sum(s.startswith("renamed runs/") for s in steps) == 3  # two batches and the merged part
    kinds = {s.split()[0] for s in steps}
    assert kinds == {"written", "renamed", "synced", "deleted"}
    for k in range(1, len(steps) + 1):
        out = tmp_path / f"k{k}"
        _killed_at(k, lambda out=out: run_local(toml, out, batch_seconds=0))
        s = run_local(toml, out)
        assert s.resumed + s.ran == 2 and s.failed == 0, steps[k - 1]
        assert content(out) == content(ref), steps[k - 1]  # (a job stored twice would not read)
        listed, truth = Store(out).read_index(), Store(out).scan(use_index=False)
        assert listed == truth.parts and truth.damaged == [] and truth.superseded == [], steps[k - 1]
        assert len(list((out / "runs").glob("*.parquet"))) == 1, steps[k - 1]


def test_a_resume_killed_while_it_repairs_resumes_again(tmp_path):
    """The states a kill leaves that need repair -- an uncommitted generations part, a merge committed
    but its sources not yet deleted -- and a second kill at every step of the repairing rerun."""
    toml = write_suite(tmp_path, PAIR)
    ref = tmp_path / "ref"
    steps = _steps(lambda: run_local(toml, ref, batch_seconds=0))
    for k in (steps.index(next(s for s in steps if s.startswith("renamed generations/"))) + 1,  # gens only
              max(i for i, s in enumerate(steps) if s.startswith("synced runs/")) + 1):  # merge committed
        broken = tmp_path / f"broken{k}"
        _killed_at(k, lambda: run_local(toml, broken, batch_seconds=0))
        probe = tmp_path / f"probe{k}"
        shutil.copytree(broken, probe)
        repair_steps = _steps(lambda: run_local(toml, probe))
        assert any(s.startswith(("moved aside", "deleted")) for s in repair_steps)
        for j in range(1, len(repair_steps) + 1):
            out = tmp_path / f"k{k}-j{j}"
            shutil.copytree(broken, out)
            _killed_at(j, lambda out=out: run_local(toml, out))
            run_local(toml, out)
            assert content(out) == content(ref), (steps[k - 1], repair_steps[j - 1])
            assert Store(out).read_index() == Store(out).scan(use_index=False).parts


def test_two_runs_into_one_folder_never_store_a_job_twice(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    store = Store(out)
    with store.lock():  # another run holds the folder
        with pytest.raises(InputError, match=f"^{str(out)!r} is in use by another mintet run or compact"):
            run_local(toml, out)
    # Two commands started together: one runs, the other is refused in one line (or runs after it).
    cmd = _mintet("run", toml, "--executor", "local", "--out", str(out))
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [p.communicate(timeout=300) + (p.returncode,) for p in procs]
    codes = sorted(r[2] for r in results)
    assert codes in ([0, 0], [0, 2]), results
    for out_text, err, code in results:
        assert "Traceback" not in err
        if code == 2:
            assert err.strip().splitlines()[-1].startswith(f"mintet: error: {str(out)!r} is in use by another mintet run")
    assert content(out) == content(ref)
    assert len(read_runs_table(out)) == 6


