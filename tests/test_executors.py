"""The executors: Ray tasks with retries (on a stand-in Ray that fixes the order of events, and on a
real one whose workers die), and the one way mintet starts Ray."""

from __future__ import annotations

import logging
import os
import secrets
import subprocess
import sys
import textwrap
from types import SimpleNamespace

import pytest

from mintet.errors import InputError
from mintet.islands import executors as E
from mintet import raysession as RS
from mintet.islands.executors import ATTEMPTS, ray_session
from mintet.islands.jobs import execute_batch, execute_job, failed_batch
from mintet.islands.suite import load_suite, parse_suite
from suite_runs import JOBS, TINY, Exceptions, FakeRay, fake_pool, rows_of


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR)
    yield ray
    ray.shutdown()


def _collect(rows: list):
    """A sink that records (job id, runs row) of every job of every task result, in arrival order."""
    return lambda jobs, result: rows.extend((r["job_id"], r) for r in rows_of(result))


def test_system_failures_are_retried_next_and_a_jobs_own_ray_error_is_not():
    jobs = parse_suite(TINY).jobs()[:4]  # pulling, ga, bad, pulling
    fake = FakeRay({jobs[0].job_id: ["WorkerCrashedError"],  # lost once, then fine
                     jobs[1].job_id: ["NodeDiedError"] * ATTEMPTS,  # lost every time
                     jobs[3].job_id: ["RayTaskError"]})  # a Ray error that is no system failure
    rows: list[tuple[str, dict]] = []
    retries: list[tuple[str, int, str]] = []
    ticks = []
    E.run_ray(jobs, _collect(rows), fake_pool(fake), failed_batch,
              lambda job, attempt, error: retries.append((job.job_id, attempt, error)), lambda: ticks.append(1),
              max_chunk=1)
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
    assert fake.cancelled == [] and len(ticks) == 7  # one tick per wait


def test_tasks_grow_to_the_work_they_should_hold_and_a_lost_task_reruns_each_of_its_jobs_alone(monkeypatch):
    suite = parse_suite(TINY.replace("sets = 2", "sets = 8"))
    jobs = suite.jobs()  # 24 jobs
    now = [0.0]

    class Clock:  # every task takes 0.1 s per job, whenever the driver looks
        @staticmethod
        def monotonic():
            return now[0]

    fake = FakeRay({jobs[5].job_id: ["NodeDiedError"]})
    real_submit, real_get, started = fake.submit, fake.get, {}

    def submit(chunk):
        ref = real_submit(chunk)
        started[ref] = now[0]
        return ref

    def get(ref):  # a task ends 0.1 s per job after it was submitted
        now[0] = max(now[0], started[ref] + 0.1 * len(fake.live[ref]))
        return real_get(ref)

    fake.submit, fake.get = submit, get
    monkeypatch.setattr(E, "time", Clock)
    rows, retries = [], []
    E.run_ray(jobs, _collect(rows), fake_pool(fake), failed_batch,
              lambda job, attempt, error: retries.append((job.job_id, attempt)), chunk_seconds=0.3)
    ids = [j.job_id for j in jobs]
    sizes = [len(t) for t in fake.tasks]
    # One job a task until times are known, then about 0.3 s of work (three jobs), never more than
    # a fair share of what is left (the last tasks shrink); the lost task's jobs each run alone next.
    assert sizes[:2] == [1, 1] and max(sizes) == 3
    lost = next(t for t in fake.tasks if ids[5] in t)
    assert len(lost) == 3 and retries == [(j, 2) for j in lost]
    after = fake.tasks[fake.tasks.index(lost) + 1:]
    assert [t for t in after if len(t) == 1 and t[0] in lost][:3] == [[j] for j in lost]
    assert sorted(j for j, _ in rows) == sorted(ids) and len(rows) == len(ids)  # each job sunk once
    assert all(r["status"] == "ok" for j, r in rows if not j.endswith("/bad"))


def test_a_pool_keeps_its_depth_of_tasks_in_flight_per_worker():
    """Two tasks per worker in flight once the first is back (so a worker never waits for the driver to store a
    result), never more; before, one single-job task per worker."""
    jobs = parse_suite(TINY).jobs()
    for depth in (1, 2):
        fake = FakeRay({})
        rows = []
        E.run_ray(jobs, _collect(rows), SimpleNamespace(**vars(fake_pool(fake, slots=2)), depth=depth), failed_batch)
        assert fake.most == 2 * depth and sorted(j for j, _ in rows) == sorted(j.job_id for j in jobs)
        early = FakeRay({}, interrupt_after=0)  # interrupted at the first wait: what went out before any result
        with pytest.raises(KeyboardInterrupt):
            E.run_ray(jobs, _collect([]), SimpleNamespace(**vars(fake_pool(early, slots=2)), depth=depth), failed_batch)
        assert early.tasks == [[j.job_id] for j in jobs[:2]]
    assert E.RayPool(None, 2, None).depth == 1


def test_ctrl_c_on_ray_cancels_what_is_in_flight():
    jobs = parse_suite(TINY).jobs()
    for fails in (False, True):  # a cancel that fails does not hide the interrupt
        fake = FakeRay({}, interrupt_after=1, cancel_fails=fails)
        rows = []
        with pytest.raises(KeyboardInterrupt):
            E.run_ray(jobs, _collect(rows), fake_pool(fake, slots=3), failed_batch)
        assert [j for j, _ in rows] == [JOBS[0]] and fake.submitted == JOBS[:4]
        assert fake.cancelled == JOBS[1:4]


def test_system_failure_names_are_rays():
    ray = pytest.importorskip("ray")
    missing = [n for n in E.SYSTEM_FAILURES if not isinstance(getattr(ray.exceptions, n, None), type)]
    assert missing == []
    assert E.system_failure(ray, ray.exceptions.WorkerCrashedError())
    assert not E.system_failure(ray, ray.exceptions.RayError())
    # Names a Ray version lacks are skipped, not an error.
    assert E.system_failure(SimpleNamespace(exceptions=Exceptions), Exceptions.NodeDiedError())
    assert not E.system_failure(SimpleNamespace(exceptions=Exceptions), Exceptions.RayTaskError())


@pytest.mark.ray
def test_jobs_lost_with_their_worker_are_run_again_a_bounded_number_of_times(ray_local, tmp_path):
    """run_ray on the test's own Ray: a worker that dies under a job (os._exit, as a lost node
    would) gets the job run again; one that dies every time ends as a failed row after ATTEMPTS."""
    jobs = load_suite("smoke").jobs()[7:10]  # sphere-n10-s1: rp, op, pulling
    flaky, doomed = jobs[0].job_id, jobs[1].job_id
    marker = str(tmp_path / "crashed-once")

    def task(chunk):  # pickled by value into the workers
        import os

        from mintet.islands.jobs import execute_batch as run

        ids = [job.job_id for job in chunk]
        if flaky in ids and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)  # the worker process dies with the job in it
        if doomed in ids:
            os._exit(1)
        return run(chunk)

    pool = E.ray_pool(ray_local, 2, task)
    rows: list = []
    retries: list[tuple[str, int, str]] = []
    E.run_ray(jobs, _collect(rows), pool, failed_batch,
              lambda job, attempt, error: retries.append((job.job_id, attempt, error.split(":")[0])))
    assert sorted(retries) == sorted([(flaky, 2, "WorkerCrashedError")] +
                                     [(doomed, a, "WorkerCrashedError") for a in range(2, ATTEMPTS + 1)])
    assert len(rows) == 3
    rows = dict(rows)
    untimed = lambda row: {k: v for k, v in row.items() if k != "seconds"}  # noqa: E731
    alone = execute_batch(jobs[:1])[0].to_pylist()[0]
    assert untimed(rows[flaky]) == untimed(alone) and rows[flaky]["status"] == "ok"
    assert rows[doomed]["status"] == "failed"
    assert rows[doomed]["error"].startswith("WorkerCrashedError")
    assert rows[doomed]["error"].endswith(f"(a system failure, {ATTEMPTS} attempts)")
    assert rows[jobs[2].job_id]["status"] == "ok"


@pytest.mark.ray
def test_a_session_inside_a_running_ray_uses_it_and_leaves_it_running(ray_local):
    with ray_session("no-such-host:1", 5) as ray:  # neither joined nor started: the running one is used
        assert ray is ray_local and ray.cluster_resources()["CPU"] == 2
    assert ray_local.is_initialized()
    pool = E.ray_pool(ray_local, 5, execute_job)
    assert pool.slots == 2  # at most the cluster's CPUs
    assert E.ray_pool(ray_local, 1, execute_job).slots == 1 and E.ray_pool(ray_local, None, execute_job).slots == 2


@pytest.mark.ray
def test_the_private_local_ray_refuses_clients_without_its_token(tmp_path):
    """The Ray that `mintet run` starts for itself runs in token mode: Ray says so, and its GCS
    lets in a client holding the token but refuses one with a wrong token or none."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_AUTH")}  # Ray's defaults
    owner = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent("""
            import sys, ray
            from ray._raylet import AuthenticationMode, get_authentication_mode
            from mintet.islands.executors import ray_session
            with ray_session(None, 1):  # what `mintet run` does without --address
                print(ray.get_runtime_context().gcs_address, get_authentication_mode() == AuthenticationMode.TOKEN, flush=True)
                sys.stdin.readline()
        """)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    client = textwrap.dedent("""
        import logging, sys, ray
        try:
            ray.init(address=sys.argv[1], logging_level=logging.ERROR, log_to_driver=False)
        except ray.exceptions.AuthenticationError:
            sys.exit(3)
        sys.exit(0 if ray.cluster_resources().get("CPU") == 1 else 1)
    """)
    try:
        gcs, token_mode = owner.stdout.readline().split()
        assert token_mode == "True"

        def join(**extra) -> int:
            return subprocess.run([sys.executable, "-c", client, gcs], capture_output=True, timeout=120,
                                  env={**env, **extra}).returncode

        assert join() == 0  # the token ray.init made (or found) lets this machine's user in
        assert join(RAY_AUTH_TOKEN=secrets.token_hex(32)) == 3
        assert join(RAY_AUTH_MODE="disabled") == 3  # no token sent at all
    finally:
        owner.communicate("\n", timeout=60)



def test_a_session_joins_ray_address_when_no_address_is_given(monkeypatch):
    """RAY_ADDRESS names the cluster to join (as `ray job submit` sets it); an explicit address wins."""
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        pytest.skip("a Ray is running in this process")
    calls = []
    monkeypatch.setattr(ray, "init", lambda **kw: calls.append(kw))
    monkeypatch.setattr(ray, "shutdown", lambda: calls.append("shutdown"))
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")  # nothing listens on port 1
    with pytest.raises(InputError, match="^cannot reach the Ray cluster at 127.0.0.1:1: "):
        with ray_session():
            pass
    assert calls == []  # refused before ray.init would retry for minutes
    monkeypatch.setattr(RS, "_check_reachable", lambda address: None)
    with ray_session(workers=3):
        pass
    assert calls == [dict(address="127.0.0.1:1", logging_level=logging.WARNING, log_to_driver=False), "shutdown"]
    calls.clear()
    with ray_session("ray://elsewhere:10001"):
        pass
    assert calls == [dict(address="ray://elsewhere:10001"), "shutdown"]
    calls.clear()
    monkeypatch.delenv("RAY_ADDRESS")
    with ray_session(workers=3):  # the private Ray: fresh, sized, minimal
        pass
    assert calls == [dict(address="local", num_cpus=3, include_dashboard=False, _system_config=E.PRIVATE_RAY_CONFIG,
                          logging_level=logging.WARNING, log_to_driver=False), "shutdown"]
