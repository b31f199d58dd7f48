"""The suite runner end to end: suites -> jobs -> Parquet, under both executors, and its promises.

The ``smoke`` suite (every method kind but exact on small instances) is run once in-process
and is the reference: a run on Ray (1 and 2 workers, and on a separately
started local cluster), an interrupted-then-resumed run, and the stored
certificates are all checked against it.  Only the timing columns may differ.

The ``tiny`` suite (:data:`suite_runs.TINY`) pins the details those runs cannot see:
- resume refuses a folder whose manifest holds another suite definition, even
  one with the same job ids (changed parameters); ``--no-resume`` starts clean;
- a rerun counts every stored failure, and ``--retry-failed`` reruns exactly those;
- a crash between a job's two part writes, or Ctrl-C, loses only that job: a
  rerun runs it again and the folder ends as an undisturbed run;
- on Ray (a stand-in that fixes the order of events) retries are counted and announced
  and the session is closed; the summary and the progress a suite prints.
"""

from __future__ import annotations

import io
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
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mintet.errors import InputError
from mintet.islands import runner as R
from mintet.islands import store as S
from mintet.islands.jobs import failed_row
from mintet.islands.runner import ATTEMPTS, RunInterrupted, Summary, run_suite
from mintet.islands.store import (
    TIMING_COLUMNS,
    Store,
    part_name,
    read_generations,
    read_generations_table,
    read_manifest,
    read_runs,
    read_runs_table,
)
from mintet.islands.suite import load_suite
from mintet.problem import prepare
from mintet.reference.verify import verify
from suite_runs import JOBS, TINY, FakeRay, content, fake_session, run_local, write_suite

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


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill"])
def test_interrupted_run_resumes_to_the_same_tables(reference, tmp_path, sig):
    out = tmp_path / "smoke"
    proc = subprocess.Popen(_mintet("run", "smoke", "--executor", "local", "--out", str(out)),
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
    runs, gens = out / "runs", out / "generations"
    truncated = runs / "sphere-n10-s0__ga_rp_random.parquet"
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])  # a cut-off write: no footer
    bad_footer = gens / "sphere-n10-s1__islands.parquet"
    bad_footer.write_bytes(bad_footer.read_bytes()[:-8] + b"\0" * 8)
    # A part under another job's name, a part of other columns, a part of no job at all.
    shutil.copyfile(runs / "stacked-n10-s0__rp.parquet", runs / "stacked-n10-s0__op.parquet")
    pq.write_table(pa.table({"job_id": ["bi-umbrella-n8-s0/pulling"], "best": [1]}), runs / "bi-umbrella-n8-s0__pulling.parquet")
    shutil.copyfile(runs / "stacked-n10-s0__rp.parquet", runs / "stray.parquet")
    # A part of an older layout, without a nullable column added since, is sound: kept, read with nulls.
    older = runs / "sphere-n10-s0__rp.parquet"
    pq.write_table(pq.read_table(older).drop_columns(["lower_bound"]), older)
    with pytest.raises(InputError, match="corrupt part file|expected columns"):
        read_runs(out)  # the readers refuse the folder as it is

    summary = run_suite("smoke", out, executor="local")
    reasons = dict(d.split(": ", 1) for d in summary.damaged)
    assert reasons == {
        "runs/sphere-n10-s0__ga_rp_random.parquet": reasons["runs/sphere-n10-s0__ga_rp_random.parquet"],
        "generations/sphere-n10-s1__islands.parquet": reasons["generations/sphere-n10-s1__islands.parquet"],
        "runs/stacked-n10-s0__op.parquet": "holds rows of stacked-n10-s0/rp, not of stacked-n10-s0/op",
        "runs/bi-umbrella-n8-s0__pulling.parquet": reasons["runs/bi-umbrella-n8-s0__pulling.parquet"],
        "runs/stray.parquet": "not a part of any job of this suite",
    }
    assert reasons["runs/sphere-n10-s0__ga_rp_random.parquet"].startswith("unreadable")
    assert reasons["generations/sphere-n10-s1__islands.parquet"].startswith("unreadable")
    assert reasons["runs/bi-umbrella-n8-s0__pulling.parquet"].startswith("wrong schema (lacks suite, job_index")
    # The four jobs are rerun, the rest kept; the folder ends as the undisturbed run.
    assert (summary.resumed, summary.ran, summary.failed) == (SMOKE_JOBS - 4, 4, 0)
    assert _content(out) == _content(reference)
    err = capsys.readouterr().err
    assert err.count("damaged part moved to") == 5 and "rerunning its job" in err
    assert "5 damaged part files moved to" in summary.text() and "their jobs rerun" in summary.text()
    # Both parts of each rerun job went aside, for a look at what happened.
    aside = Path(summary.damaged_dir)
    assert aside.parent == out / "damaged"
    assert sorted(p.relative_to(aside).as_posix() for p in aside.rglob("*.parquet")) == sorted(
        [f"{k}/{j}.parquet" for j in ("sphere-n10-s0__ga_rp_random", "sphere-n10-s1__islands", "stacked-n10-s0__op",
                                      "bi-umbrella-n8-s0__pulling") for k in ("runs", "generations")] + ["runs/stray.parquet"])
    assert read_manifest(out)["sessions"][-1]["damaged"] == summary.damaged
    again = run_suite("smoke", out, executor="local", progress=False)
    assert (again.ran, again.damaged) == (0, [])


_LOSSY_CLUSTER = textwrap.dedent("""
    # A head without CPUs and two 1-CPU nodes on loopback; once OUT holds a part
    # and the first node is busy, that node is removed (SIGKILL, as a lost machine).
    import logging, sys, time
    from pathlib import Path
    import ray
    from ray._private.state import available_resources_per_node
    from ray.cluster_utils import Cluster

    out = Path(sys.argv[1])
    cluster = Cluster(initialize_head=True, head_node_args=dict(num_cpus=0, include_dashboard=False))
    nodes = [cluster.add_node(num_cpus=1) for _ in range(2)]
    cluster.wait_for_nodes()
    ray.init(address=cluster.address, logging_level=logging.ERROR, log_to_driver=False)
    print("ADDRESS", cluster.address, flush=True)
    deadline = time.monotonic() + 240
    while not list((out / "runs").glob("*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.05)
    while available_resources_per_node().get(nodes[0].node_id, {}).get("CPU", 0) > 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    cluster.remove_node(nodes[0], allow_graceful=False)
    print("REMOVED", flush=True)
    sys.stdin.readline()
    ray.shutdown()
    cluster.shutdown()
""")


@pytest.mark.ray
@pytest.mark.cluster
def test_a_suite_survives_a_lost_node(tmp_path):
    """`mintet run --address` on a 3-node ray.cluster_utils.Cluster (loopback); a busy node is
    removed mid-suite.  Its job is run again elsewhere, every job is stored once, and the
    tables are those of an undisturbed in-process run."""
    toml = tmp_path / "lossy.toml"
    # Jobs of about a second (GA at n = 60), so the removed node is caught working.
    toml.write_text(textwrap.dedent("""
        seed = 11
        [ga]
        generations = 6000
        population = 40
        [[instances]]
        kind = "sphere"
        n = [60]
        sets = 8
        [methods.ga_rp_random]
        kind = "ga"
    """))
    undisturbed = tmp_path / "undisturbed"
    assert run_suite(str(toml), undisturbed, executor="local", progress=False).failed == 0
    out = tmp_path / "lossy"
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
        done = subprocess.run(_mintet("run", str(toml), "--address", address, "--workers", "2", "--out", str(out)),
                              capture_output=True, text=True, timeout=300, env=env)
        said("REMOVED")
    finally:
        try:
            cluster.communicate("\n", timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(cluster.pid, signal.SIGKILL)
            cluster.wait()
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    # What the user sees: a RETRY line for the lost job, and the summary says so.
    retry = [line for line in done.stderr.splitlines() if line.startswith("RETRY ")]
    assert retry and all("(attempt 2 of 3) after a system failure: NodeDiedError" in line for line in retry), done.stderr[-3000:]
    assert "8 of 8 jobs stored" in done.stdout and "none failed" in done.stdout, done.stdout
    assert f"{len(retry)} job{'s' if len(retry) > 1 else ''} lost to a system failure and run again" in done.stdout
    assert _content(out) == _content(undisturbed)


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
    (GCS address, dashboard address or None, the clients' environment, the head's temp dir).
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
        yield f"127.0.0.1:{port}", (f"http://127.0.0.1:{dash_port}" if dashboard else None), env, temp_dir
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
    address, _, env, _ = ray_head
    out = tmp_path / "cluster"
    cmd = _mintet("run", "smoke", "--address", address, "--workers", "2", "--out", str(out))
    # (Ctrl-C and resume are tested with the local executor and a private Ray above;
    # a SIGINT landing inside a Ray client can end in Ray's own crash report.)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert f"{SMOKE_JOBS} of {SMOKE_JOBS} jobs stored" in done.stdout
    # A rerun against the same cluster resumes: nothing left to do, nothing duplicated.
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"{SMOKE_JOBS} kept from an earlier run" in again.stdout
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



# ---------------------------------------------------------------------------
# the tiny suite: the runner's promises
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


def test_a_rerun_counts_every_stored_failure_and_retry_failed_reruns_exactly_those(tiny, tmp_path):
    toml, ref = tiny
    out = tmp_path / "out"
    first = run_local(toml, out)
    assert (first.ran, first.failed, [j for j, _ in first.failures]) == (6, 2, [JOBS[2], JOBS[5]])
    assert first.failures[0][1] == "InputError: unknown mutation 'sideways'; choose from: random, ranking"
    # A job that succeeds on its own, stored as failed (as a lost worker leaves it).
    job = load_suite(toml).jobs()[1]
    Store(out).write_job(failed_row(job, "WorkerCrashedError: gone (a system failure, 3 attempts)"), [])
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


def test_a_crash_between_a_jobs_two_part_writes_reruns_that_job(tiny, tmp_path, monkeypatch):
    toml, ref = tiny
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
        run_local(toml, out)
    monkeypatch.setattr(S, "_write_atomic", real)
    assert seen == ["generations", "runs"]
    # Committed: the four jobs before it.  Its generations part is there, ignored.
    assert read_runs_table(out).column("job_id").to_pylist() == JOBS[:4]
    assert (out / "generations" / part_name(JOBS[4])).is_file()
    assert {r["job_id"] for r in read_generations_table(out).to_pylist()} == {JOBS[1]}
    s = run_local(toml, out)
    assert (s.resumed, s.ran, s.damaged) == (4, 2, [])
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
    assert set(read_manifest(out)["sessions"][0]) == {"started", "executor", "address", "workers", "interrupted",
                                                       "ran", "failed", "retried", "finished"}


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
    # a cut-off part and a stray: both named, only the first reruns a job
    store = Store(out)
    p = store.runs / part_name(JOBS[1])
    p.write_bytes(p.read_bytes()[:40])
    (store.runs / "zzz.parquet").write_bytes(b"x")
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    run_suite(toml, out, executor="local")
    text = tty.getvalue()
    notes = [x for x in text.splitlines() if x.startswith("damaged part moved to ")]
    assert len(notes) == 2 and text.endswith("\n") and "\r" in text
    assert notes[0].endswith("; rerunning its job") and f"runs/{part_name(JOBS[1])}: " in notes[0]
    assert "runs/zzz.parquet: not a part of any job of this suite" in notes[1] and not notes[1].endswith("job")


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

