"""The suite runner end to end: suites -> jobs -> Parquet, under both executors.

The ``smoke`` suite (every method kind but exact on small instances) is run once in-process
and is the reference: a run on Ray (1 and 2 workers, on a separately started local
cluster, through ``ray job submit``), an interrupted-then-resumed run, a run with damaged
parts, a run that loses a node, and the stored certificates are all checked against it.
Only the timing columns may differ.  A folder of convex pieces runs as a suite of files.
tests/test_resume.py pins the runner's promises on tiny suites.
"""

from __future__ import annotations

import json
import logging
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mintet.errors import InputError
from mintet.islands.runner import run_suite
from mintet.islands.store import (
    TIMING_COLUMNS,
    Store,
    read_generations,
    read_generations_table,
    read_manifest,
    read_runs,
    read_runs_table,
)
from mintet.islands.suite import load_suite
from mintet.points import sphere, write_points
from mintet.problem import prepare
from mintet.reference.verify import verify
from report_rows import run_main
from suite_runs import run_local, split_parts, write_suite

BIN = Path(sys.executable).parent
SMOKE_JOBS = len(load_suite("smoke").jobs())


def _content(folder) -> tuple[list[dict], list[dict]]:
    """Both tables without their timing columns, as rows (pytest diffs them readably)."""
    runs = read_runs_table(folder).drop_columns(list(TIMING_COLUMNS))
    gens = read_generations_table(folder).drop_columns(list(TIMING_COLUMNS))
    return runs.to_pylist(), gens.to_pylist()


def _mintet(*args: str) -> list[str]:
    exe = BIN / "mintet"
    return [str(exe), *args] if exe.exists() else [sys.executable, "-m", "mintet.cli.main", *args]


def _sigint_default() -> None:
    # A child of a background job inherits SIGINT ignored; Ctrl-C must reach it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _parts(folder: Path) -> int:
    runs = folder / "runs"
    return len(list(runs.glob("*.parquet"))) if runs.is_dir() else 0


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The smoke suite run in-process: the tables every other run must reproduce."""
    out = tmp_path_factory.mktemp("smoke-local")
    summary = run_suite("smoke", out, executor="local", progress=False)
    assert summary.ran == summary.total == SMOKE_JOBS and summary.failed == 0
    return out


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR)
    yield ray
    ray.shutdown()


# ---------------------------------------------------------------------------
# the smoke suite, end to end
# ---------------------------------------------------------------------------


def test_every_stored_tetrahedralization_reverifies(reference):
    runs = read_runs(reference)
    assert len(runs) == SMOKE_JOBS and (runs.status == "ok").all()
    assert set(runs.method_kind) == {"baseline", "ga", "islands", "local_search"}
    for row in runs.itertuples():
        points = np.stack(row.points)
        tets = np.stack(row.tets)
        problem = prepare(points)
        verdict = verify(problem, tets)
        assert verdict, f"{row.job_id}: {verdict.reason}"
        assert len(tets) == row.tetrahedra == row.best + row.n - 3
        if row.method_kind == "baseline":
            assert row.initial_best == row.baseline_best <= row.baseline_one
            assert row.best == (row.baseline_best if row.best_from == "baseline_best" else row.baseline_one)
        else:
            assert row.best_from == "search" and row.best <= row.initial_best == row.baseline_best
    gens = read_generations(reference)
    searched = runs[runs.method_kind != "baseline"]
    assert set(gens.job_id) == set(searched.job_id)
    assert not gens.duplicated(["job_id", "island", "generation"]).any()
    manifest = read_manifest(reference)
    assert manifest["suite"] == "smoke" and manifest["jobs"] == SMOKE_JOBS
    assert {"mintet", "numpy", "ray"} <= set(manifest["versions"]) and manifest["started"]


@pytest.mark.ray
@pytest.mark.parametrize("workers", [1, 2])
def test_ray_matches_local(reference, ray_local, tmp_path, workers):
    summary = run_suite("smoke", tmp_path / "ray", executor="ray", workers=workers, progress=False)
    assert summary.workers == workers and summary.ran == SMOKE_JOBS
    assert _content(tmp_path / "ray") == _content(reference)


def _no_space(*args, **kwargs):
    raise OSError(28, "No space left on device")


def test_the_background_compaction_hands_back_its_value_or_its_error_and_never_holds_the_exit():
    """The thread the Ray path compacts in: result() waits and returns the value, or raises the error
    (a failed compaction must end the run); a daemon, so a Ctrl-C'd interpreter can still exit."""
    from mintet.islands.runner import _Background

    gate = threading.Event()
    job = _Background(lambda: gate.wait(5) and (3, "part"))
    assert job._thread.daemon and job._thread.is_alive()
    gate.set()
    assert job.result() == (3, "part") and not job._thread.is_alive()
    with pytest.raises(OSError, match="No space left"):
        _Background(_no_space).result()


@pytest.mark.ray
def test_on_ray_the_store_is_compacted_beside_the_shutdown_and_its_failure_reaches_the_caller(
        reference, ray_local, tmp_path, monkeypatch):
    """On Ray the store is compacted in a thread while Ray shuts down: it finds every job committed (the
    last batch too), a run of a commit a task ends in one part, and a compaction that fails still ends
    the run with its error, every finished job committed (a rerun has nothing to do and compacts)."""
    seen, real = [], Store.compact
    with monkeypatch.context() as m:  # no batch due before the end: the last flush precedes the compaction
        m.setattr(Store, "compact", lambda self, *a: seen.append(sum(len(p.jobs) for p in self.parts.values()))
                  or real(self, *a))
        run_suite("smoke", tmp_path / "tail", executor="ray", workers=2, progress=False, batch_seconds=1000)
    assert seen == [SMOKE_JOBS] and _content(tmp_path / "tail") == _content(reference)
    whole = run_suite("smoke", tmp_path / "whole", executor="ray", workers=2, progress=False, batch_seconds=0)
    assert whole.ran == SMOKE_JOBS and _parts(tmp_path / "whole") == 1
    assert read_manifest(tmp_path / "whole")["sessions"][-1]["compacted"] > 1
    assert _content(tmp_path / "whole") == _content(reference)
    out = tmp_path / "ray"
    with monkeypatch.context() as m:
        m.setattr(Store, "compact", _no_space)
        with pytest.raises(OSError, match="No space left"):
            run_suite("smoke", out, executor="ray", workers=2, progress=False, batch_seconds=0)
    assert _parts(out) > 1  # one part a commit, none merged
    again = run_suite("smoke", out, executor="ray", workers=2, progress=False)
    assert again.ran == 0 and again.resumed == SMOKE_JOBS
    assert _content(out) == _content(reference) and _parts(out) == 1


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill"])
def test_interrupted_run_resumes_to_the_same_tables(reference, tmp_path, sig):
    out = tmp_path / "smoke"
    # Each finished job committed at once (a part each), so the kill finds some stored.
    proc = subprocess.Popen(_mintet("run", "smoke", "--executor", "local", "--out", str(out), "--batch-seconds", "0"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default)
    try:
        deadline = time.monotonic() + 60
        while _parts(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    kept = _parts(out)
    assert 3 <= kept < SMOKE_JOBS, "the run was not interrupted mid-way"
    if sig == signal.SIGINT:
        assert proc.returncode == 130
        assert "Traceback" not in err and "interrupted" in err
    summary = run_suite("smoke", out, executor="local", progress=False)
    assert summary.resumed == kept and summary.resumed + summary.ran == SMOKE_JOBS
    runs, gens = _content(out)
    assert len({r["job_id"] for r in runs}) == len(runs) == SMOKE_JOBS
    assert (runs, gens) == _content(reference)
    # A further rerun has nothing left to do.
    assert run_suite("smoke", out, executor="local", progress=False).ran == 0


def test_failing_jobs_are_recorded_and_the_rest_finish(tmp_path):
    toml = tmp_path / "broken.toml"
    toml.write_text(textwrap.dedent("""
        seed = 3
        [ga]
        generations = 5
        population = 6
        [[instances]]
        kind = "sphere"
        n = [3, 9]        # 3 points: not a polyhedron, every job on it fails
        [methods.pulling]
        kind = "baseline"
        baseline = "pulling"
        [methods.ga_bad]
        kind = "ga"
        mutation = "sideways"   # a bad parameter: fails wherever it runs
        [methods.ga]
        kind = "ga"
    """))
    out = tmp_path / "out"
    summary = run_suite(str(toml), out, executor="local", progress=False)
    assert summary.suite == "broken" and summary.total == 6 and summary.failed == 4
    runs = read_runs(out).set_index("job_id")
    assert list(runs.status) == ["failed", "failed", "failed", "ok", "failed", "ok"]
    assert "needs n >= 4" in runs.loc["sphere-n3-s0/ga", "error"]
    assert "unknown mutation 'sideways'" in runs.loc["sphere-n9-s0/ga_bad", "error"]
    assert runs.loc["sphere-n3-s0/pulling", "tets"].size == 0
    ok = runs[runs.status == "ok"]
    assert ok.best.notna().all() and ok.error.isna().all()
    # Failed jobs are results too: a rerun keeps them, and says how to run them again.
    kept = run_suite(str(toml), out, executor="local", progress=False)
    assert kept.ran == 0 and kept.failed == 4 and "--retry-failed" in kept.text()
    again = run_suite(str(toml), out, executor="local", progress=False, retry_failed=True)
    assert (again.resumed, again.ran, again.retried_failed, again.failed) == (2, 4, 4, 4)
    assert list(read_runs(out).status) == list(runs.status)  # the same failures, stored once each
    # A different suite into the same folder is refused rather than mixed in.
    with pytest.raises(InputError, match="different suite"):
        run_suite("smoke", out, executor="local", progress=False)


def test_resume_moves_damaged_parts_aside_and_reruns_their_jobs(reference, tmp_path, capsys):
    out = tmp_path / "smoke"
    shutil.copytree(reference, out)
    ids = [j.job_id for j in load_suite("smoke").jobs()]
    part = dict(zip(ids, split_parts(out)))  # a part per job, as a run with tiny batches leaves them
    runs, gens = out / "runs", out / "generations"
    truncated = runs / part["sphere-n10-s0/ga_rp_random"]
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])  # a cut-off write: no footer
    bad_footer = gens / part["sphere-n10-s1/islands"]
    bad_footer.write_bytes(bad_footer.read_bytes()[:-8] + b"\0" * 8)
    # A second copy of a part, a part of other columns, a part without its generations, a job of no suite of ours.
    copy = "~" + part["stacked-n10-s0/rp"]
    for d in (runs, gens):
        shutil.copyfile(d / part["stacked-n10-s0/rp"], d / copy)
    pq.write_table(pa.table({"job_id": ["bi-umbrella-n8-s0/pulling"], "best": [1]}), runs / part["bi-umbrella-n8-s0/pulling"])
    shutil.copyfile(runs / part["stacked-n10-s0/op"], runs / "stray.parquet")
    foreign = pq.read_table(runs / part["stacked-n10-s0/pulling"])
    pq.write_table(foreign.set_column(foreign.schema.get_field_index("job_id"), "job_id", pa.array(["sphere-n99-s0/zzz"])),
                   runs / part["stacked-n10-s0/pulling"])
    # A part of an older layout, without a nullable column added since, is sound: kept, read with nulls.
    older = runs / part["sphere-n10-s0/rp"]
    pq.write_table(pq.read_table(older).drop_columns(["lower_bound"]), older)
    with pytest.raises(InputError, match="corrupt part file|expected columns"):
        read_runs(out)  # the readers refuse the folder as it is

    summary = run_suite("smoke", out, executor="local")
    reasons = dict(d.split(": ", 1) for d in summary.damaged)
    assert reasons == {
        f"runs/{part['sphere-n10-s0/ga_rp_random']}": reasons[f"runs/{part['sphere-n10-s0/ga_rp_random']}"],
        f"generations/{part['sphere-n10-s1/islands']}": reasons[f"generations/{part['sphere-n10-s1/islands']}"],
        f"runs/{copy}": f"holds stacked-n10-s0/rp, already stored in {part['stacked-n10-s0/rp']}",
        f"runs/{part['bi-umbrella-n8-s0/pulling']}": reasons[f"runs/{part['bi-umbrella-n8-s0/pulling']}"],
        "runs/stray.parquet": "its generations part is missing",
        f"runs/{part['stacked-n10-s0/pulling']}": "holds rows of sphere-n99-s0/zzz, not a job of this suite",
    }
    assert reasons[f"runs/{part['sphere-n10-s0/ga_rp_random']}"].startswith("unreadable")
    assert reasons[f"generations/{part['sphere-n10-s1/islands']}"].startswith("unreadable")
    assert reasons[f"runs/{part['bi-umbrella-n8-s0/pulling']}"].startswith("wrong schema (lacks suite, job_index")
    # The four jobs are rerun, the rest kept; the folder ends as the undisturbed run, compacted again.
    assert (summary.resumed, summary.ran, summary.failed) == (SMOKE_JOBS - 4, 4, 0)
    assert _content(out) == _content(reference)
    assert len(list(runs.glob("*.parquet"))) == len(list(gens.glob("*.parquet"))) == 1
    err = capsys.readouterr().err
    assert err.count("damaged part moved to") == 6 and err.count("; rerunning its 1 job") == 4
    assert "6 damaged part files moved to" in summary.text() and "their jobs rerun" in summary.text()
    # Both files of each damaged part went aside, for a look at what happened.
    aside = Path(summary.damaged_dir)
    assert aside.parent == out / "damaged"
    assert sorted(p.relative_to(aside).as_posix() for p in aside.rglob("*.parquet")) == sorted(
        [f"{k}/{n}" for n in (part["sphere-n10-s0/ga_rp_random"], part["sphere-n10-s1/islands"], copy,
                              part["bi-umbrella-n8-s0/pulling"], part["stacked-n10-s0/pulling"])
         for k in ("runs", "generations")] + ["runs/stray.parquet"])
    assert read_manifest(out)["sessions"][-1]["damaged"] == summary.damaged
    again = run_suite("smoke", out, executor="local", progress=False)
    assert (again.ran, again.damaged) == (0, [])


_LOSSY_CLUSTER = textwrap.dedent("""
    # A head without CPUs and two 1-CPU nodes on loopback; once OUT holds two parts (the
    # first two tasks, of one job each, are done: every later task holds several) and the
    # first node is busy, that node is removed (SIGKILL, as a lost machine).
    import logging, sys, time
    from pathlib import Path
    import ray
    from ray._private.state import available_resources_per_node
    from ray.cluster_utils import Cluster

    out = Path(sys.argv[1])
    # A lost node is noticed after 3 missed 0.5 s health checks (Ray's default: 5 of 3 s).
    quick = dict(health_check_initial_delay_ms=500, health_check_period_ms=500, health_check_timeout_ms=500,
                 health_check_failure_threshold=3)
    cluster = Cluster(initialize_head=True, head_node_args=dict(num_cpus=0, include_dashboard=False,
                                                                _system_config=quick))
    nodes = [cluster.add_node(num_cpus=1) for _ in range(2)]
    cluster.wait_for_nodes()
    ray.init(address=cluster.address, logging_level=logging.ERROR, log_to_driver=False)
    print("ADDRESS", cluster.address, flush=True)
    deadline = time.monotonic() + 240
    while len(list((out / "runs").glob("*.parquet"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    while available_resources_per_node().get(nodes[0].node_id, {}).get("CPU", 0) > 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    cluster.remove_node(nodes[0], allow_graceful=False)
    print("REMOVED", flush=True)
    sys.stdin.readline()
    ray.shutdown()
    cluster.shutdown()
""")


def _lossy_run(toml, out) -> subprocess.CompletedProcess:
    """The suite on Ray on a 3-node loopback cluster whose first node is removed mid-run (_LOSSY_CLUSTER)."""
    # RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0: every node, the driver included, on 127.0.0.1.
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    cluster = subprocess.Popen([sys.executable, "-c", _LOSSY_CLUSTER, str(out)], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env,
                               start_new_session=True)

    def said(word: str) -> str:
        # The helper is a Ray driver too: Ray prints its notices (a raylet died ...) among our lines.
        for line in cluster.stdout:
            if line.startswith(word):
                return line[len(word):].strip()
        raise AssertionError(f"the cluster helper ended without saying {word}")

    try:
        address = said("ADDRESS")
        assert address.startswith("127.0.0.1:"), address
        # Each task's result committed at once; after the first task tasks take all the work
        # they may (a fair share of what is left: several jobs each).
        driver = (f"from mintet.islands.runner import run_suite; print(run_suite({str(toml)!r}, {str(out)!r}, "
                  f"executor='ray', address={address!r}, workers=2, batch_seconds=0, task_seconds=1e9).text())")
        done = subprocess.run([sys.executable, "-c", driver], capture_output=True, text=True, timeout=300, env=env)
        said("REMOVED")
    finally:
        try:
            cluster.communicate("\n", timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(cluster.pid, signal.SIGKILL)
            cluster.wait()
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    assert "12 of 12 jobs stored" in done.stdout and "none failed" in done.stdout, done.stdout
    return done


@pytest.mark.ray
@pytest.mark.cluster
def test_a_suite_survives_a_lost_node(tmp_path):
    """A suite on a 3-node ray.cluster_utils.Cluster (loopback, joined by address); a node is removed
    while it runs a task of several jobs.  Each of those jobs is run again elsewhere, every job is
    stored once, and the tables are those of an undisturbed in-process run."""
    toml = tmp_path / "lossy.toml"
    # Jobs of about half a second (GA at n = 60), so the removed node is caught working.
    toml.write_text(textwrap.dedent("""
        seed = 11
        [ga]
        generations = 3000
        population = 40
        [[instances]]
        kind = "sphere"
        n = [60]
        sets = 12
        [methods.ga_rp_random]
        kind = "ga"
    """))
    undisturbed = tmp_path / "undisturbed"
    assert run_suite(str(toml), undisturbed, executor="local", progress=False).failed == 0
    # The helper removes the node once Ray reports it busy and two parts are stored; on a loaded machine
    # that can be as a task ends (the node goes holding only a finished result, which Ray recovers
    # itself) or while one of the first one-job tasks runs.  Then the removal missed a task of several
    # jobs, which is what this test is about, and the scenario runs again (up to three times); every
    # run's store must be whole and every RETRY line right all the same.
    for attempt in range(3):
        out = tmp_path / f"lossy{attempt}"
        done = _lossy_run(toml, out)
        # What the user sees: a RETRY line for each job of the lost task, and the summary says so.
        retry = [line for line in done.stderr.splitlines() if line.startswith("RETRY ")]
        assert all("(attempt 2 of 3) after a system failure: NodeDiedError" in line for line in retry), done.stderr[-3000:]
        if retry:
            assert f"{len(retry)} job{'s' if len(retry) > 1 else ''} lost to a system failure and run again" in done.stdout
        assert _content(out) == _content(undisturbed)
        if len(retry) >= 2:
            break
    assert len(retry) >= 2, done.stderr[-3000:]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _job_cli_missing() -> str | None:
    """Why Ray's job CLI cannot run here (it needs ray[default]: the dashboard's packages), or None."""
    try:
        import ray.dashboard.optional_deps  # noqa: F401  (the import Ray itself uses to decide)
    except ImportError as exc:
        return f"Ray's job CLI needs ray[default] (pip install -e '.[cluster]'): {exc}"
    return None


def _stop_group(proc: subprocess.Popen) -> None:
    # The head runs with --block in its own session: SIGTERM takes its Ray
    # processes down with it (`ray stop` would stop every Ray on the machine).
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@pytest.fixture(scope="module")
def ray_head(tmp_path_factory):
    """A `ray start --head` cluster on loopback with token authentication, as README's cluster section runs it.

    The token is this fixture's own (RAY_AUTH_TOKEN), so ~/.ray/auth_token is
    neither read nor written; the dashboard (which serves `ray job submit`)
    is on, on 127.0.0.1 only, where ray[default] is installed.  Yields
    (GCS address, dashboard address or None, the clients' environment, the head's temp folder).
    """
    ray_bin = BIN / "ray"
    if not ray_bin.exists():
        pytest.skip("no ray executable beside the interpreter")
    port, dash_port = _free_port(), _free_port()
    log = tmp_path_factory.mktemp("head") / "head.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_AUTH")}
    # Loopback only: without RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 and --node-ip-address
    # Ray advertises (and binds) the host's address.
    env.update(RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0", RAY_AUTH_MODE="token", RAY_AUTH_TOKEN=secrets.token_hex(32))
    dashboard = _job_cli_missing() is None
    # Its own short temp dir (Unix socket paths are limited to ~107 bytes), so
    # the head does not leave /tmp/ray/ray_current_cluster behind for every
    # later ray.init() on this machine to trip over.
    temp_dir = tempfile.mkdtemp(prefix="mt-ray-", dir="/tmp")
    cmd = [str(ray_bin), "start", "--head", "--block", "--port", str(port), "--num-cpus", "2",
           "--node-ip-address", "127.0.0.1", "--disable-usage-stats", "--temp-dir", temp_dir]
    # The job agent's HTTP port too: its default (52365) is taken by any other Ray on the
    # machine (this session's private one, for instance), and then no job is accepted.
    cmd += (["--include-dashboard=true", "--dashboard-host", "127.0.0.1", "--dashboard-port", str(dash_port),
             "--dashboard-agent-listen-port", str(_free_port())]
            if dashboard else ["--include-dashboard=false"])
    with open(log, "w") as fh:
        head = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True, env=env)
    try:
        deadline = time.monotonic() + 120
        while "Ray runtime started" not in log.read_text() and head.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert head.poll() is None and "Ray runtime started" in log.read_text(), f"ray start failed:\n{log.read_text()[-2000:]}"
        yield f"127.0.0.1:{port}", (f"http://127.0.0.1:{dash_port}" if dashboard else None), env, Path(temp_dir)
    finally:
        _stop_group(head)
        shutil.rmtree(temp_dir, ignore_errors=True)


def _agent_log_tail(ray_head) -> str:
    """The last line of the head's dashboard agent log, for a skip message."""
    logs = sorted(Path(ray_head[3]).glob("session_*/logs/dashboard_agent.log"))
    lines = logs[-1].read_text(errors="replace").splitlines() if logs else []
    return lines[-1] if lines else "no dashboard_agent.log"


@pytest.mark.ray
def test_cli_joins_a_running_local_cluster(reference, ray_head, tmp_path):
    """`mintet run --address` against a `ray start --head` cluster (loopback, token authentication)
    stores the reference tables; a rerun resumes with nothing to do; a client
    with the wrong token is refused in one line and stores nothing.
    """
    address, _, env, temp_dir = ray_head
    out = tmp_path / "cluster"
    cmd = _mintet("run", "smoke", "--address", address, "--workers", "2", "--out", str(out))
    # (Ctrl-C and resume are tested with the local executor and a private Ray above;
    # a SIGINT landing inside a Ray client can end in Ray's own crash report.)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert f"{SMOKE_JOBS} of {SMOKE_JOBS} jobs stored" in done.stdout
    # A rerun that finds the cluster in RAY_ADDRESS (no --address) joins it too (its driver's log
    # is the cluster's) and runs only what is missing: nothing duplicated.
    store = Store(out)
    store.scan()
    store.drop([f"sphere-n10-s0/{m}" for m in ("ga_rp_random", "islands")])
    drivers = lambda: len(list(temp_dir.rglob("python-core-driver-*")))  # noqa: E731
    before = drivers()
    again = subprocess.run(_mintet("run", "smoke", "--out", str(out)), capture_output=True, text=True, timeout=300,
                           env={**env, "RAY_ADDRESS": address})
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"{SMOKE_JOBS - 2} kept from an earlier run" in again.stdout and "2 run now" in again.stdout
    assert drivers() == before + 1
    assert _content(out) == _content(reference)
    # The cluster's token is what lets a client in.
    for bad in ({"RAY_AUTH_TOKEN": secrets.token_hex(32)}, {"RAY_AUTH_MODE": "disabled", "RAY_AUTH_TOKEN": ""}):
        refused = subprocess.run(_mintet("run", "smoke", "--address", address, "--out", str(tmp_path / "refused")),
                                 capture_output=True, text=True, timeout=120, env={**env, **bad})
        assert refused.returncode == 2, refused.stderr[-2000:]
        assert "Traceback" not in refused.stderr
        assert refused.stderr.splitlines()[-1].startswith(f"mintet: error: the Ray cluster at '{address}' did not accept "
                                                          "this client's authentication token")
        assert _parts(tmp_path / "refused") == 0


@pytest.mark.ray
def test_commands_on_their_own_private_ray_give_the_in_process_results(reference, tmp_path):
    """`mintet run` on a private Ray runs its first jobs in the driver while Ray starts (a local lane)
    and stores the in-process tables; so does a run whose work is too little to start Ray for (the
    default --ray-after); `mintet solve --workers 2` (the synchronous islands as actors of its own Ray)
    finds the in-process tetrahedralization."""
    out = tmp_path / "lane"
    done = subprocess.run(_mintet("run", "smoke", "--workers", "2", "--ray-after", "0", "--out", str(out)),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "(ray, 2 workers" in done.stdout and _content(out) == _content(reference)
    out = tmp_path / "small"
    done = subprocess.run(_mintet("run", "smoke", "--workers", "2", "--ray-after", "1000", "--out", str(out)),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "(ray not started: " in done.stdout and _content(out) == _content(reference)
    pts = tmp_path / "s.csv"
    write_points(pts, sphere(16, 4))
    outs = []
    for where in ([], ["--workers", "2"]):
        res = tmp_path / f"r{len(outs)}.json"
        done = subprocess.run(_mintet("solve", str(pts), "--islands", "2", "--seed", "3", "--prove", "no",
                                      "-o", str(res), *where), capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        outs.append(json.loads(res.read_text()))
    assert outs[0]["tets"] == outs[1]["tets"] and outs[0]["per_island_best"] == outs[1]["per_island_best"]


@pytest.mark.ray
def test_solve_address_runs_the_islands_on_a_running_cluster(ray_head, tmp_path):
    """`mintet solve --address` joins the cluster (one more driver there) and finds what the in-process run finds."""
    address, _, env, temp_dir = ray_head
    pts = tmp_path / "s.csv"
    write_points(pts, sphere(16, 4))
    drivers = lambda: len(list(temp_dir.rglob("python-core-driver-*")))  # noqa: E731
    before = drivers()
    outs = []
    for where in ([], ["--address", address]):
        out = tmp_path / f"r{len(outs)}.json"
        done = subprocess.run(_mintet("solve", str(pts), "--islands", "2", "--seed", "3", "--prove", "no",
                                      "-o", str(out), *where), capture_output=True, text=True, timeout=300, env=env)
        assert done.returncode == 0, done.stderr[-2000:]
        outs.append(json.loads(out.read_text()))
    assert drivers() == before + 1
    assert outs[0]["tets"] == outs[1]["tets"] and outs[0]["per_island_best"] == outs[1]["per_island_best"]


@pytest.mark.ray
def test_ray_job_submit_runs_a_suite_on_the_cluster(reference, ray_head, tmp_path):
    """README's `ray job submit ... -- mintet run SUITE --address auto` on the same cluster."""
    _, dashboard, env, _ = ray_head
    if dashboard is None:
        pytest.skip(_job_cli_missing())
    out = tmp_path / "job"
    work = tmp_path / "work"  # the job's --working-dir: the job needs nothing from it but a folder
    work.mkdir()
    cmd = [str(BIN / "ray"), "job", "submit", "--address", dashboard, "--working-dir", str(work), "--",
           *_mintet("run", "smoke", "--address", "auto", "--out", str(out))]
    deadline = time.monotonic() + 120
    while True:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
        # A fresh head takes a while to register the agent that runs jobs; Ray says to try again.
        if "No available agent to submit job" not in done.stdout + done.stderr or time.monotonic() > deadline:
            break
        time.sleep(2)
    if "No available agent to submit job" in done.stdout + done.stderr:
        # Ray's own job agent never registered with the head (seen on a fresh CI machine, not
        # reproducible here): that is Ray's start-up, not mintet, so say so instead of failing;
        # test_cli_joins_a_running_local_cluster still covers --address on this head.
        pytest.skip("Ray's job agent did not register within 120 s: " + _agent_log_tail(ray_head))
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    assert f"{SMOKE_JOBS} of {SMOKE_JOBS} jobs stored" in done.stdout
    assert _content(out) == _content(reference)


# Two jobs, each committed on its own (batch_seconds=0), then merged: every kind of durable step.


# ---------------------------------------------------------------------------
# a suite over files
# ---------------------------------------------------------------------------


def test_a_folder_of_convex_pieces_runs_as_a_suite_and_resumes(tmp_path):
    """20 convex pieces written by the test (binary STL by meshio, each triangle's corners repeated; OFF; CSV), one
    that is not in convex position and one that does
    not read: the good ones are tetrahedralized and verified, the two bad ones are failed jobs with their reasons;
    a rerun has nothing to do; a piece that changes afterwards is refused; the table shows the files."""
    import meshio
    from scipy.spatial import ConvexHull

    from mintet.points import generate, write_points
    from mintet.solids import solid

    pieces = tmp_path / "suite" / "pieces"
    pieces.mkdir(parents=True)
    shapes = [generate("sphere", n, seed) for seed, n in enumerate(range(6, 22))]
    shapes += [solid(k) for k in ("cube", "octahedron", "cuboctahedron", "icosahedron")]
    for i, shape in enumerate(shapes):
        if i % 3:
            write_points(pieces / f"piece{i:02d}.{'off' if i % 3 == 1 else 'csv'}", shape)
        else:
            hull = ConvexHull(shape).simplices
            meshio.write(pieces / f"piece{i:02d}.stl", meshio.Mesh(shape, [("triangle", hull)]), binary=True)
    hollow = np.vstack([generate("sphere", 12, 99), [[0.0, 0.0, 0.0]]])  # a point inside: not convex position
    write_points(pieces / "zz-inside.csv", hollow, check=False)
    (pieces / "zz-garbled.off").write_text("OFF\n3 0 0\n1 2\n")
    toml = tmp_path / "suite" / "pieces.toml"
    toml.write_text(textwrap.dedent("""
        name = "pieces"
        seed = 4
        [[instances]]
        files = "pieces/*"
        [methods.pulling]
        kind = "baseline"
        baseline = "pulling"
        report = "one"
        [methods.ls]
        kind = "local_search"
        init = "rp"
        flips = 100
    """))
    out = tmp_path / "out"
    s = run_local(str(toml), out)
    assert (s.total, s.ran, s.failed) == (44, 44, 4)
    runs = read_runs(out).set_index("job_id")
    assert set(runs.kind) == {"file"} and runs.loc["pieces/piece00.stl/pulling", "n"] == 6
    assert "pieces/piece19.off/ls" in runs.index and runs.loc["pieces/piece17.csv/pulling", "n"] == 6  # octahedron
    for job in ("pieces/zz-inside.csv/pulling", "pieces/zz-inside.csv/ls"):
        assert runs.loc[job, "status"] == "failed" and "convex position" in runs.loc[job, "error"]
    assert runs.loc["pieces/zz-garbled.off/ls", "error"].startswith("InputError: ")
    assert "\n" not in "".join(runs.error.dropna())
    ok = runs[runs.status == "ok"]
    for r in ok.itertuples():
        assert verify(prepare(np.stack(r.points)), np.stack(r.tets)), r.Index
    np.testing.assert_array_equal(np.stack(runs.loc["pieces/piece04.off/ls", "points"]), shapes[4])
    # A binary STL's corners, each stored once per triangle (in float32), are its points once each, as stored.
    stl = np.stack(runs.loc["pieces/piece03.stl/ls", "points"])
    np.testing.assert_array_equal(np.unique(stl, axis=0), np.unique(shapes[3].astype(np.float32), axis=0))
    assert len(stl) == len(shapes[3])
    # Resume: nothing to do.
    again = run_local(str(toml), out)
    assert (again.resumed, again.ran) == (44, 0)
    # The table: the pieces by size, and all of them.
    assert run_main(["table", str(out)]) == 0
    # A piece that changed since: its stored results are of another polyhedron.
    write_points(pieces / "piece01.off", generate("sphere", 8, 123))
    with pytest.raises(InputError, match="holds results of pieces/piece01.off as it was before it changed"):
        run_local(str(toml), out)


def test_the_table_of_a_suite_over_files(tmp_path, capsys):
    from mintet.points import generate, write_points

    (tmp_path / "p").mkdir()
    for i, n in enumerate((8, 8, 10)):
        write_points(tmp_path / "p" / f"{i}.off", generate("sphere", n, i))
    toml = write_suite(tmp_path, textwrap.dedent("""
        [[instances]]
        files = ["p/0.off", "p/1.off", "p/2.off"]
        [methods.pulling]
        kind = "baseline"
        baseline = "pulling"
        report = "one"
    """), "files.toml")
    run_local(toml, tmp_path / "out")
    capsys.readouterr()
    assert run_main(["table", str(tmp_path / "out")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "files: mean best per method, in internal edges (e); baselines: as each suite method reports"
    assert [line.split("|")[1:4] for line in lines[4:7]] == [
        [" file ", " 8   ", " mean "], ["      ", " 10  ", " mean "], ["      ", " all ", " mean "]]
