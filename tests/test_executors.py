"""The executors: Ray tasks with retries (on a stand-in Ray that fixes the order of events, and on a
real one whose workers die), and the one way mintet starts Ray."""

from __future__ import annotations

import logging
import os
import re
import secrets
import subprocess
import sys
import textwrap
from types import SimpleNamespace

import pytest

import mintet.results
from mintet.errors import InputError
from mintet.results import mintet_version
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


def test_the_lanes_estimate_of_the_work_left_leaves_the_first_jobs_warm_up_out(monkeypatch):
    """work_left on a clock the jobs advance: while only the first job is known, its time beyond the
    warm-up for each job queued; then the mean of the jobs after it for each queued, plus the running
    job's time beyond that mean, once."""
    import threading
    from collections import deque

    now = [100.0]
    monkeypatch.setattr(E.time, "monotonic", lambda: now[0])
    took = {"a": 0.5, "b": 0.02, "c": 0.04}
    lane = E.LocalLane(deque(["a", "b", "c", "d", "e", "f"]), lambda *a: None, None, threading.Lock())

    def execute(job):
        now[0] += took[job]
        if job == "c":
            lane.stop()  # the lane stops here: d, e, f stay queued
        return {}, []
    lane.execute = execute
    assert lane.work_left() == 0.0  # nothing run, nothing running
    lane._running_since = now[0] - 0.5  # the first job, running for 0.5 s
    assert lane.work_left() == pytest.approx((0.5 - E.LocalLane.WARM_UP) * 6)
    lane._running_since = None
    lane.start()
    lane.start()  # a started lane goes on (the session enters it again)
    lane.join()
    assert (lane.ran, list(lane.queue)) == (3, ["d", "e", "f"])
    assert (lane.busy, lane._first) == (pytest.approx(0.56), 0.5)
    assert lane.work_left() == pytest.approx(0.03 * 3)  # the mean of b and c for each of d, e, f
    lane._running_since = now[0] - 0.1  # d running longer than that mean: its excess, once
    assert lane.work_left() == pytest.approx(0.03 * 3 + 0.07)
    lane._running_since = now[0] - 0.01
    assert lane.work_left() == pytest.approx(0.03 * 3)
    first_only = E.LocalLane(deque(["x"]), None, None, threading.Lock())
    first_only.ran, first_only.busy, first_only._first = 1, 0.2, 0.2
    assert first_only.work_left() == 0.0  # a first job within the warm-up counts for nothing
    first_only._first = 0.9
    assert first_only.work_left() == pytest.approx(0.9 - E.LocalLane.WARM_UP)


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
    calls = []
    monkeypatch.setattr(ray, "is_initialized", lambda: False)  # whether or not this module's Ray runs
    monkeypatch.setattr(ray, "init", lambda **kw: calls.append(kw))
    monkeypatch.setattr(ray, "shutdown", lambda: calls.append("shutdown"))
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")  # nothing listens on port 1
    with pytest.raises(InputError, match="^cannot reach the Ray cluster at 127.0.0.1:1: "):
        with ray_session():
            pass
    assert calls == []  # refused before ray.init would retry for minutes
    monkeypatch.setattr(RS, "_check_reachable", lambda address: None)
    monkeypatch.setattr(RS, "check_workers", lambda ray, address: calls.append(("check", address)))
    with ray_session(workers=3):
        pass
    assert calls == [dict(address="127.0.0.1:1", logging_level=logging.WARNING, log_to_driver=False),
                     ("check", "127.0.0.1:1"), "shutdown"]
    calls.clear()
    with ray_session("ray://elsewhere:10001"):
        pass
    assert calls == [dict(address="ray://elsewhere:10001"), ("check", "ray://elsewhere:10001"), "shutdown"]
    calls.clear()

    def refuse(ray, address):
        calls.append(("check", address))
        raise InputError("no mintet there")
    monkeypatch.setattr(RS, "check_workers", refuse)
    monkeypatch.setattr(ray, "is_initialized", lambda: bool(calls))  # joined once ray.init was called
    with pytest.raises(InputError, match="^no mintet there$"):
        with ray_session("10.0.0.1:6379"):
            pass
    assert calls == [dict(address="10.0.0.1:6379", logging_level=logging.WARNING, log_to_driver=False),
                     ("check", "10.0.0.1:6379"), "shutdown"]  # a refused cluster is left at once
    calls.clear()
    monkeypatch.setattr(ray, "is_initialized", lambda: False)

    def fail(**kw):
        raise ConnectionError("GCS went away\nand more lines")
    monkeypatch.setattr(ray, "init", fail)
    for address, where in (("10.0.0.1:6379", "the Ray cluster at '10.0.0.1:6379'"), (None, "a local Ray")):
        monkeypatch.setenv("RAY_ADDRESS", address or "")
        with pytest.raises(InputError, match=rf"^cannot start or join {re.escape(where)}: ConnectionError: GCS went away$"):
            with ray_session():
                pass

    def unauthorised(**kw):
        raise ray.exceptions.AuthenticationError("bad token")
    monkeypatch.setattr(ray, "init", unauthorised)
    with pytest.raises(InputError, match="^the Ray cluster at '10.0.0.1:6379' did not accept this client's authentication token"):
        with ray_session("10.0.0.1:6379"):
            pass
    monkeypatch.delenv("RAY_ADDRESS")
    with pytest.raises(InputError, match="^cannot start a local Ray: AuthenticationError: bad token"):
        with ray_session():
            pass
    assert calls == []
    monkeypatch.setattr(ray, "init", lambda **kw: calls.append(kw))
    with ray_session(workers=3):  # the private Ray: fresh, sized, minimal
        pass
    assert calls == [dict(address="local", num_cpus=3, include_dashboard=False, _system_config=E.PRIVATE_RAY_CONFIG,
                          logging_level=logging.WARNING, log_to_driver=False), "shutdown"]
    # A copy each start: Ray writes the session's spill folder into it, which a later start would reuse.
    assert calls[0]["_system_config"] is not RS.PRIVATE_RAY_CONFIG


def test_a_private_ray_is_started_only_without_a_running_ray_an_address_or_ray_address(monkeypatch):
    ray = pytest.importorskip("ray")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    assert RS.starts_private(None) and not RS.starts_private("auto") and not RS.starts_private("ray://h:10001")
    monkeypatch.setenv("RAY_ADDRESS", "10.0.0.1:6379")
    assert not RS.starts_private(None)
    monkeypatch.setenv("RAY_ADDRESS", "")
    assert RS.starts_private(None)
    monkeypatch.setattr(ray, "is_initialized", lambda: True)
    assert not RS.starts_private(None)


def test_a_private_rays_monitor_is_killed_before_ray_stops_the_rest():
    """Ray stops the GCS before the autoscaler's monitor, whose SIGTERM handler then blocks on the
    stopped GCS until Ray kills it a second later: the session kills the monitor first, and only it.
    A joined driver's node has no processes of its own; a Ray whose process table moved just shuts down."""
    events = []

    class Process:
        def __init__(self, kind):
            self.kill = lambda: events.append(f"kill {kind}")

    def fake_ray(node):
        return SimpleNamespace(_private=SimpleNamespace(worker=SimpleNamespace(_global_node=node)),
                               shutdown=lambda: events.append("shutdown"))

    table = {kind: [SimpleNamespace(process=Process(kind))] for kind in ("raylet", "gcs_server", "monitor", "log_monitor")}
    RS._shutdown(fake_ray(SimpleNamespace(is_head=lambda: True, all_processes=table)))
    assert events == ["kill monitor", "shutdown"]
    for node in (SimpleNamespace(is_head=lambda: False, all_processes=table), None, SimpleNamespace()):
        events.clear()
        RS._shutdown(fake_ray(node))
        assert events == ["shutdown"]


def test_a_joined_cluster_whose_nodes_cannot_run_mintet_is_refused_in_one_line(ray_local, monkeypatch):
    """check_workers runs a task on every CPU node: a node that cannot import what the jobs need,
    or runs another mintet, stops the command before any job is sent (a job would fail on it three
    times, each with a traceback)."""
    RS.check_workers(ray_local, "auto")  # this machine's workers import the compiled core
    theirs = mintet_version()
    hint = "install mintet in" if theirs == "unknown" else f"install mintet {theirs} in"
    with pytest.raises(InputError, match=r"^the workers of the Ray cluster at HOST:1 cannot run mintet \(node [^:]+: "
                       rf"ModuleNotFoundError: No module named 'mintet_nowhere'\): {re.escape(hint)} the Python its nodes run$"):
        RS.check_workers(ray_local, "HOST:1", module="mintet_nowhere")
    monkeypatch.setattr(mintet.results, "mintet_version", lambda: "0.0.0+other")  # the driver's; workers say theirs
    if theirs == "unknown":
        RS.check_workers(ray_local, "HOST:1")  # a tree that is not installed has no version to compare
    else:
        with pytest.raises(InputError, match=rf"^the Ray cluster at HOST:1 runs mintet {re.escape(theirs)} on .+, "
                           r"this command 0.0.0\+other: install the same version on every node$"):
            RS.check_workers(ray_local, "HOST:1")


def test_the_worker_error_is_the_last_error_line_of_rays_text():
    """What a worker without mintet makes Ray raise (its text, abridged, colour codes included)."""
    text = ("\x1b[36mray::execute_batch()\x1b[39m (pid=24947, ip=192.0.2.2)\n"
            "  At least one of the input arguments for this task could not be computed:\n"
            "ray.exceptions.RaySystemError: System error: No module named 'mintet'\n"
            "traceback: Traceback (most recent call last):\n"
            "  File \"/venv/lib/python3.11/site-packages/ray/_private/serialization.py\", line 378, in x\n"
            "    obj = pickle.loads(in_band)\n"
            "ModuleNotFoundError: No module named 'mintet'\n")
    assert RS._worker_error(RuntimeError(text)) == "ModuleNotFoundError: No module named 'mintet'"
    assert RS._worker_error(RuntimeError("\x1b[31mno error line here\x1b[0m")) == "RuntimeError: no error line here"


class _ProbedRay:
    """A stand-in Ray for check_workers: records where each probe was sent; every probe answers."""

    exceptions = SimpleNamespace(RayError=RuntimeError)

    def __init__(self, nodes: list[dict]):
        self._nodes, self.sent = nodes, []

    def nodes(self) -> list[dict]:
        return self._nodes

    def remote(self, **options):
        ray = self

        class Remote:
            def options(self, scheduling_strategy):
                return SimpleNamespace(remote=lambda module: ray._send(scheduling_strategy, module))

            def remote(self, module):
                return ray._send(None, module)
        return lambda fn: Remote()

    def _send(self, strategy, module):
        self.sent.append(None if strategy is None else (strategy.node_id, strategy.soft))
        return len(self.sent)

    def wait(self, refs, num_returns, timeout):
        return refs, []

    def get(self, ref):
        return "host", mintet_version()


def test_every_alive_node_with_cpus_is_probed_once_and_a_client_probes_once():
    pytest.importorskip("ray")
    a, b, c, d, e, f = (x * 56 for x in "123456")  # node ids: 28 bytes in hex (all f: the nil id)
    nodes = [dict(NodeID=a, Alive=True, Resources=dict(CPU=2.0)), dict(NodeID=b, Alive=False, Resources=dict(CPU=4.0)),
             dict(NodeID=c, Alive=True, Resources=dict(CPU=0.0)), dict(NodeID=d, Alive=True, Resources={}),
             dict(NodeID=e, Alive=True, Resources=dict(CPU=0.5)), dict(NodeID=f, Alive=True, Resources=dict(CPU=1.0))]
    fake = _ProbedRay(nodes)
    RS.check_workers(fake, "HEAD:6379")
    assert fake.sent == [(a, False), (e, False), (f, False)]  # pinned to the node: no other may answer for it
    fake = _ProbedRay(nodes)
    RS.check_workers(fake, "ray://HEAD:10001")
    assert fake.sent == [None]
    fake = _ProbedRay([dict(NodeID=c, Alive=True, Resources=dict(CPU=0.0))])
    RS.check_workers(fake, "HEAD:6379")  # no node with CPUs (an autoscaler's head): a task wherever Ray puts it
    assert fake.sent == [None]
