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
from mintet.islands import parts as P
from mintet.islands import runner as R
from mintet.islands.jobs import failed_row
from mintet.islands.runner import ATTEMPTS, RunInterrupted, Summary, run_suite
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
from mintet.problem import prepare
from mintet.tetra import verify
from report_rows import run_main
from suite_runs import JOBS, TINY, FakeRay, content, fake_session, run_local, split_parts, write_suite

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
    cluster = Cluster(initialize_head=True, head_node_args=dict(num_cpus=0, include_dashboard=False))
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
    # What the user sees: a RETRY line for each job of the lost task, and the summary says so.
    retry = [line for line in done.stderr.splitlines() if line.startswith("RETRY ")]
    assert len(retry) >= 2 and all("(attempt 2 of 3) after a system failure: NodeDiedError" in line for line in retry), done.stderr[-3000:]
    assert "12 of 12 jobs stored" in done.stdout and "none failed" in done.stdout, done.stdout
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

# Two jobs, each committed on its own (batch_seconds=0), then merged: every kind of durable step.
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


# ---------------------------------------------------------------------------
# a suite over files
# ---------------------------------------------------------------------------


def test_a_folder_of_convex_pieces_runs_as_a_suite_and_resumes(tmp_path):
    """20 convex pieces written by the test (OFF and CSV), one that is not in convex position and one that does
    not read: the good ones are tetrahedralized and verified, the two bad ones are failed jobs with their reasons;
    a rerun has nothing to do; a piece that changes afterwards is refused; the table shows the files."""
    from mintet.points import generate, write_points
    from mintet.solids import solid

    pieces = tmp_path / "suite" / "pieces"
    pieces.mkdir(parents=True)
    shapes = [generate("sphere", n, seed) for seed, n in enumerate(range(6, 22))]
    shapes += [solid(k) for k in ("cube", "octahedron", "cuboctahedron", "icosahedron")]
    for i, shape in enumerate(shapes):
        write_points(pieces / f"piece{i:02d}.{'off' if i % 2 else 'csv'}", shape)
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
    assert set(runs.kind) == {"file"} and runs.loc["pieces/piece00.csv/pulling", "n"] == 6
    assert "pieces/piece19.off/ls" in runs.index and runs.loc["pieces/piece17.off/pulling", "n"] == 6  # octahedron
    for job in ("pieces/zz-inside.csv/pulling", "pieces/zz-inside.csv/ls"):
        assert runs.loc[job, "status"] == "failed" and "convex position" in runs.loc[job, "error"]
    assert runs.loc["pieces/zz-garbled.off/ls", "error"].startswith("InputError: ")
    assert "\n" not in "".join(runs.error.dropna())
    ok = runs[runs.status == "ok"]
    for r in ok.itertuples():
        assert verify(prepare(np.stack(r.points)), np.stack(r.tets)), r.Index
    np.testing.assert_array_equal(np.stack(runs.loc["pieces/piece03.off/ls", "points"]), shapes[3])
    # Resume: nothing to do.
    again = run_local(str(toml), out)
    assert (again.resumed, again.ran) == (44, 0)
    # The table: the pieces by size, and all of them.
    assert run_main(["table", str(out)]) == 0
    # A piece that changed since: its stored results are of another polyhedron.
    write_points(pieces / "piece00.csv", generate("sphere", 7, 123))
    with pytest.raises(InputError, match="holds results of pieces/piece00.csv as it was before it changed"):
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
