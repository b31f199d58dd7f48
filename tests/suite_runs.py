"""Tiny suites and a stand-in Ray for the runner's tests (jobs, executors, runner, store).

``TINY``: per set a baseline (no generation rows), a GA, and a GA with a bad
parameter (it fails wherever it runs); ``EVERY_KIND``: every method kind once,
on one small set.  :class:`FakeRay` is what the Ray executor uses of Ray, with
the order of events fixed, so retries and Ctrl-C can be pinned exactly.
"""

from __future__ import annotations

import textwrap
from contextlib import contextmanager
from types import SimpleNamespace

from mintet.islands.jobs import execute_job
from mintet.islands.runner import run_suite
from mintet.islands.store import TIMING_COLUMNS, read_generations_table, read_runs_table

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
    """What the Ray executor uses of Ray: remote(job) -> ref, wait (first submitted first ready), get, cancel.

    ``plan[job_id]`` lists what each attempt does: "ok" (runs execute_job), or
    the name of an exception in Exceptions to raise from get.
    """

    exceptions = Exceptions

    def __init__(self, plan: dict[str, list[str]], interrupt_after: int | None = None, cancel_fails: bool = False,
                 cpus: int = 2):
        self.cpus = cpus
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
        raise getattr(Exceptions, what)(f"{what.lower()} says why\nmore lines")

    def cluster_resources(self):
        return {"CPU": self.cpus}

    def remote(self, **options):
        assert options == {"num_cpus": 1, "max_retries": 0}
        return lambda fn: SimpleNamespace(remote=self.submit)

    def cancel(self, ref, force=False):
        assert force
        self.cancelled.append(self.live[ref].job_id)
        if self.cancel_fails:
            raise RuntimeError("cannot cancel")


def fake_pool(fake, slots=2):
    return SimpleNamespace(ray=fake, slots=slots, remote=SimpleNamespace(remote=fake.submit))



def fake_session(fake, seen: list):
    """A stand-in for executors.ray_session: records (address, workers) on entry and "closed" on exit."""

    def session(address=None, workers=None):
        seen.append((address, workers))
        try:
            yield fake
        finally:
            seen.append("closed")

    return contextmanager(session)
