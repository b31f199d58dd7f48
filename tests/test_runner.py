"""The suite runner end to end: suites -> jobs -> Parquet, under both executors.

The ``smoke`` suite (28 small jobs, every method kind) is run once in-process
and is the reference: a run on Ray (1 and 2 workers, and on a separately
started local cluster), an interrupted-then-resumed run, and the stored
certificates are all checked against it.  Only the timing columns may differ.
"""

from __future__ import annotations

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

from mintet.islands.runner import run_suite
from mintet.islands.store import (
    TIMING_COLUMNS,
    read_generations,
    read_generations_table,
    read_manifest,
    read_runs,
    read_runs_table,
)
from mintet.islands.suite import builtin_suites, expand, load_suite, parse_suite
from mintet.errors import InputError
from mintet.problem import prepare
from mintet.reference.verify import verify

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
def ray_session():
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR)
    yield ray
    ray.shutdown()


# ---------------------------------------------------------------------------
# suites
# ---------------------------------------------------------------------------


def test_builtin_suites_expand_with_stable_ids_and_seeds():
    assert {"paper-table", "paper-fig2", "known-optimum", "polytopes", "smoke"} <= set(builtin_suites())
    suite = load_suite("paper-table")
    jobs, notes = expand(suite)
    assert notes == []
    assert len(jobs) == 4 * 10 * 11  # nine heuristic columns, memetic islands and exact
    assert len({j.job_id for j in jobs}) == len(jobs)
    assert jobs[0].job_id == "sphere-n10-s0/rp"
    again = load_suite("paper-table").jobs()
    assert [(j.job_id, j.seed, j.method_seed, j.points_entropy) for j in jobs] == [
        (j.job_id, j.seed, j.method_seed, j.points_entropy) for j in again
    ]
    by = {j.job_id: j for j in jobs}
    for n, pop in ((10, 40), (15, 40), (20, 50), (30, 50)):
        ga = by[f"sphere-n{n}-s3/ga_rp_random"].params
        assert (ga["generations"], ga["population"], ga["crossover_rate"], ga["elitism"], ga["mutation_rate"], ga["flip_rate"]) == (
            20 * n, pop, 0.05, 1, 0.7, 0.5)
        isl = by[f"sphere-n{n}-s3/islands"].params
        assert (isl["generations"], isl["population"]) == (ga["generations"], ga["population"])
        assert [s["init"] for s in isl["islands"]] == ["rp", "op", "pulling"]
        assert by[f"sphere-n{n}-s3/local_search"].params["flips"] == round(0.7 * (pop - 1) * 20 * n)
        assert by[f"sphere-n{n}-s3/rp"].params == {"baseline": "rp", "report": "best", "population": pop}
        mem = by[f"sphere-n{n}-s3/memetic"].params
        assert [s["init"] for s in mem["islands"]] == ["pulling", "rp", "op"] and mem["memetic"]["improve"] == min(300 * n, max(1000, 4 * n * n))
    # A job's seeds depend on its own keys only, not on the rest of the suite.
    small = parse_suite(textwrap.dedent("""
        seed = 2002
        [[instances]]
        kind = "sphere"
        n = [30]
        sets = 4
        [methods.ga_rp_random]
        kind = "ga"
    """))
    j = small.jobs()[3]
    assert j.job_id == "sphere-n30-s3/ga_rp_random"
    assert (j.seed, j.method_seed, j.points_entropy) == (
        by[j.job_id].seed, by[j.job_id].method_seed, by[j.job_id].points_entropy)
    known = {j.job_id: j for j in load_suite("known-optimum").jobs()}
    assert known["bi-umbrella-n22-s0/ga_rp_random"].params["target"] == 1
    assert known["stacked-n100-s2/islands"].params["target"] == 0


def test_suite_errors_and_exact_placeholder(tmp_path):
    with pytest.raises(InputError, match="unknown suite 'nope'"):
        load_suite("nope")
    with pytest.raises(InputError, match="unknown key 'popsize'"):
        parse_suite('[[instances]]\nkind="sphere"\nn=[8]\n[methods.g]\nkind="ga"\npopsize=3\n')
    with pytest.raises(InputError, match="unknown generator kind"):
        parse_suite('[[instances]]\nkind="dodecagon"\nn=[8]\n[methods.g]\nkind="ga"\n')
    suite = parse_suite('[[instances]]\nkind="sphere"\nn=[8]\n[methods.x]\nkind="exact"\ntime_limit=5\n[methods.g]\nkind="ga"\n')
    jobs, notes = expand(suite)
    try:
        import mintet.exact  # noqa: F401
    except ImportError:
        assert [j.method for j in jobs] == ["g"]
        assert "mintet.exact" in notes[0] and "skipped" in notes[0]
    else:
        assert [j.method for j in jobs] == ["x", "g"]


# ---------------------------------------------------------------------------
# runs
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
def test_ray_matches_local(reference, ray_session, tmp_path, workers):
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


@pytest.mark.ray
def test_jobs_lost_with_their_worker_are_run_again_a_bounded_number_of_times(ray_session, tmp_path):
    """_run_ray on the test's own Ray: a worker that dies under a job (os._exit, as a lost node
    would) gets the job run again; one that dies every time ends as a failed row after ATTEMPTS."""
    from types import SimpleNamespace

    from mintet.islands.runner import ATTEMPTS, _run_ray, execute_job

    jobs = load_suite("smoke").jobs()[7:10]  # sphere-n10-s1: rp, op, pulling
    flaky, doomed = jobs[0].job_id, jobs[1].job_id
    marker = str(tmp_path / "crashed-once")

    def task(job):  # pickled by value into the workers
        import os

        from mintet.islands.runner import execute_job as run

        if job.job_id == flaky and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)  # the worker process dies with the job in it
        if job.job_id == doomed:
            os._exit(1)
        return run(job)

    pool = SimpleNamespace(ray=ray_session, slots=2, remote=ray_session.remote(num_cpus=1, max_retries=0)(task))
    rows: dict[str, dict] = {}
    retries: list[tuple[str, int, str]] = []
    _run_ray(jobs, lambda job, row, gens: rows.setdefault(job.job_id, row), pool,
             lambda job, attempt, error: retries.append((job.job_id, attempt, error.split(":")[0])))
    assert sorted(retries) == sorted([(flaky, 2, "WorkerCrashedError")] +
                                     [(doomed, a, "WorkerCrashedError") for a in range(2, ATTEMPTS + 1)])
    untimed = lambda row: {k: v for k, v in row.items() if k != "seconds"}  # noqa: E731
    assert untimed(rows[flaky]) == untimed(execute_job(jobs[0])[0]) and rows[flaky]["status"] == "ok"
    assert rows[doomed]["status"] == "failed"
    assert rows[doomed]["error"].startswith("WorkerCrashedError")
    assert rows[doomed]["error"].endswith(f"(a system failure, {ATTEMPTS} attempts)")
    assert rows[jobs[2].job_id]["status"] == "ok" and len(rows) == 3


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


def test_readers_report_empty_and_corrupt_folders(reference, tmp_path):
    with pytest.raises(InputError, match="no runs"):
        read_runs(tmp_path)
    (tmp_path / "runs").mkdir()
    for p in (reference / "runs").glob("*.parquet"):
        (tmp_path / "runs" / p.name).write_bytes(p.read_bytes())
        break
    (tmp_path / "runs" / "zzz__broken.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(InputError, match="corrupt part file .*zzz__broken"):
        read_runs(tmp_path)
    (tmp_path / "runs" / "zzz__broken.parquet").unlink()
    # A temp file of an interrupted write is not a result.
    (tmp_path / "runs" / ".x.parquet.abc.tmp").write_bytes(b"half")
    assert len(read_runs(tmp_path)) == 1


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
    (GCS address, dashboard address or None, the clients' environment).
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
        yield f"127.0.0.1:{port}", (f"http://127.0.0.1:{dash_port}" if dashboard else None), env
    finally:
        _stop_group(head)
        shutil.rmtree(temp_dir, ignore_errors=True)


@pytest.mark.ray
def test_cli_joins_a_running_local_cluster(reference, ray_head, tmp_path):
    """`mintet run --address` against a `ray start --head` cluster (loopback, token authentication)
    stores the reference tables; a rerun resumes with nothing to do; a client
    with the wrong token is refused in one line and stores nothing.
    """
    address, _, env = ray_head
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
    _, dashboard, env = ray_head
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


@pytest.mark.ray
def test_the_private_local_ray_refuses_clients_without_its_token(tmp_path):
    """The Ray that `mintet run` starts for itself runs in token mode: Ray says so, and its GCS
    lets in a client holding the token but refuses one with a wrong token or none."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_AUTH")}  # Ray's defaults
    owner = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent("""
            import sys, ray
            from ray._raylet import AuthenticationMode, get_authentication_mode
            from mintet.islands.runner import _RayPool
            pool = _RayPool(None, 1)  # what `mintet run` does without --address
            print(ray.get_runtime_context().gcs_address, get_authentication_mode() == AuthenticationMode.TOKEN, flush=True)
            sys.stdin.readline()
            pool.close()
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
