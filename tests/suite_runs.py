"""Tiny suites and a stand-in Ray for the runner's tests (jobs, executors, runner, store).

``TINY``: per set a baseline (no generation rows), a GA, and a GA with a bad
parameter (it fails wherever it runs); ``EVERY_KIND``: every method kind once,
on one small set.  :class:`FakeRay` is what the Ray executor uses of Ray, with
the order of events fixed, so retries and Ctrl-C can be pinned exactly.
"""

from __future__ import annotations

import shutil
import textwrap
import time
from contextlib import contextmanager
from types import SimpleNamespace

import pyarrow.compute as pc
import pytest

from mintet.islands.jobs import execute_batch
from mintet.islands.runner import run_suite
from mintet.islands.store import TIMING_COLUMNS, Store, read_generations_table, read_runs_table
from mintet.islands.suite import load_suite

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



def write_suite(tmp_path, text: str = TINY, name: str = "tiny.toml") -> str:
    """``text`` as a suite file in ``tmp_path``; its path."""
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def run_local(toml, out, **kw):
    """``run_suite`` in-process, without progress."""
    return run_suite(toml, out, executor="local", progress=False, **kw)


def content(folder):
    """Both tables of a folder without their timing columns, as rows (pytest diffs them readably)."""
    runs = read_runs_table(folder).drop_columns(list(TIMING_COLUMNS)).to_pylist()
    gens = read_generations_table(folder).drop_columns(list(TIMING_COLUMNS)).to_pylist()
    return runs, gens


def split_parts(folder, reverse: bool = False) -> list[str]:
    """Rewrite the folder as one part per job, committed in job order (as a run with tiny batches leaves
    it) or in reverse; the part names in job order."""
    store = Store(folder)
    store.scan()
    runs, gens = read_runs_table(folder), read_generations_table(folder)
    for name in list(store.parts):
        store._delete(name)
    store.parts = {}
    names = []
    for i in (reversed if reverse else list)(range(runs.num_rows)):
        r = runs.slice(i, 1)
        g = gens.filter(pc.equal(gens.column("job_id"), r.column("job_id")[0]))
        names.append(store.commit(r, g).name)
    store.write_index()
    return names[::-1] if reverse else names


# ---------------------------------------------------------------------------
# a folder of the store's own tiny suite: two baselines (no generation rows) and a GA
# (four generation rows) on each of two sets
# ---------------------------------------------------------------------------

GA0, GA1 = "sphere-n8-s0/ga", "sphere-n8-s1/ga"
STORE_TINY = textwrap.dedent("""
    name = "store_tiny"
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
    [methods.rp]
    kind = "baseline"
    baseline = "rp"
""")


@pytest.fixture(scope="module")
def store_tiny(tmp_path_factory):
    """(suite path, a folder holding the whole suite run in-process: one part)."""
    d = tmp_path_factory.mktemp("store_tiny")
    toml = d / "store_tiny.toml"
    toml.write_text(STORE_TINY)
    out = d / "out"
    assert run_suite(str(toml), out, executor="local", progress=False).ran == 6
    return toml, out


@pytest.fixture
def folder(store_tiny, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(store_tiny[1], out)
    return out


def jobs_of(store_tiny) -> list[str]:
    return [j.job_id for j in load_suite(str(store_tiny[0])).jobs()]


def runs_of(folder) -> list[str]:
    return read_runs_table(folder).column("job_id").to_pylist()


def gens_of(folder) -> list[str]:
    return read_generations_table(folder).column("job_id").to_pylist()


def content_of(folder):
    return (read_runs_table(folder).drop_columns(["seconds"]).to_pylist(),
            read_generations_table(folder).drop_columns(["seconds"]).to_pylist())


def index_agrees_of(folder) -> None:
    """The index lists exactly what reading every part finds: the same parts, stats, jobs and failures."""
    store = Store(folder)
    listed = store.read_index()
    truth = Store(folder).scan(use_index=False)
    assert listed == truth.parts and truth.damaged == [] and truth.superseded == []


def damage_of(scan) -> dict[str, tuple[tuple, str]]:
    return {f"{d.kind}/{d.path.name}": (d.jobs, d.reason) for d in scan.damaged}


# ---------------------------------------------------------------------------
# a stand-in for Ray
# ---------------------------------------------------------------------------


class Exceptions:
    class RayError(Exception):
        pass

    class WorkerCrashedError(RayError):
        pass

    class NodeDiedError(RayError):
        pass

    class RayTaskError(RayError):  # a job's own exception, raised in the worker: not a system failure
        pass


class FakeRay:
    """What the Ray executor uses of Ray: remote(jobs) -> ref, wait (first submitted first ready), get, cancel.

    ``plan[job_id]`` lists what each attempt of a job does: "ok" (it runs), or
    the name of an exception in Exceptions, which its task's get raises (the
    first such job of a task decides).  ``tasks`` records each task's job ids.
    """

    exceptions = Exceptions

    def __init__(self, plan: dict[str, list[str]], interrupt_after: int | None = None, cancel_fails: bool = False,
                 cpus: int = 2):
        self.cpus = cpus
        self.plan = {k: list(v) for k, v in plan.items()}
        self.submitted: list[str] = []
        self.tasks: list[list[str]] = []
        self.live: dict[int, list] = {}
        self.most = 0
        self.cancelled: list[str] = []
        self.gets = 0
        self.interrupt_after = interrupt_after
        self.cancel_fails = cancel_fails

    def submit(self, jobs):
        ref = len(self.tasks)
        self.tasks.append([j.job_id for j in jobs])
        self.submitted += [j.job_id for j in jobs]
        self.live[ref] = jobs
        self.most = max(self.most, len(self.live))
        return ref

    def wait(self, refs, num_returns=1, timeout=None):
        assert num_returns == 1 and refs and timeout is not None
        if self.interrupt_after is not None and self.gets >= self.interrupt_after:
            raise KeyboardInterrupt
        return [refs[0]], refs[1:]

    def get(self, ref):
        jobs = self.live.pop(ref)
        self.gets += 1
        whats = [self.plan[j.job_id].pop(0) if self.plan.get(j.job_id) else "ok" for j in jobs]
        for what in whats:
            if what != "ok":
                raise getattr(Exceptions, what)(f"{what.lower()} says why\nmore lines")
        return execute_batch(jobs)

    def cluster_resources(self):
        return {"CPU": self.cpus}

    def remote(self, **options):
        assert options == {"num_cpus": 1, "max_retries": 0}
        return lambda fn: SimpleNamespace(remote=self.submit)

    def cancel(self, ref, force=False):
        assert force
        self.cancelled += [j.job_id for j in self.live[ref]]
        if self.cancel_fails:
            raise RuntimeError("cannot cancel")


def rows_of(result) -> list[dict]:
    """The runs rows of a task's result (its two tables)."""
    return result[0].to_pylist()


def fake_pool(fake, slots=2):
    return SimpleNamespace(ray=fake, slots=slots, remote=SimpleNamespace(remote=fake.submit))



def fake_session(fake, seen: list, lane_jobs: int = 0, fail: BaseException | None = None, until=None):
    """A stand-in for executors.ray_session: records (address, workers) on entry and "closed" on exit.

    With ``lane_jobs`` it starts like a private Ray that takes its time: its ``meanwhile`` (the
    runner's local lane) runs until it has sunk that many jobs (or, with ``until``, until
    ``until()`` is true); then ``fail`` (e.g. KeyboardInterrupt: Ctrl-C during the start), if
    given, is raised instead of Ray.
    """

    def session(address=None, workers=None, meanwhile=None):
        seen.append((address, workers))
        if (lane_jobs or until) and meanwhile is not None:
            done = until or (lambda: meanwhile.ran >= lane_jobs)
            with meanwhile:
                deadline = time.monotonic() + 60
                while not done() and time.monotonic() < deadline:
                    time.sleep(0.002)
                if fail is not None:
                    raise fail
        try:
            yield fake
        finally:
            seen.append("closed")

    return contextmanager(session)
