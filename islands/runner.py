"""Run a suite's jobs in-process or on Ray, commit them in batches, resume after interruption.

``run_suite(suite, out_dir)`` expands the suite (:mod:`mintet.islands.suite`),
takes the folder's lock, skips the jobs already stored soundly in ``out_dir``
(resume; a part that does not read back sound is moved to ``out_dir/damaged/``
and its jobs rerun), runs the rest (:mod:`mintet.islands.jobs`, on an executor
of :mod:`mintet.islands.executors`), commits the finished jobs in batches of
about ``batch_seconds`` (:mod:`mintet.islands.store`) and merges the small
parts at the end, so an interruption loses at most the jobs in flight and the
last batch.  A job that raises becomes a ``failed`` row with its error; the
suite goes on.  Ctrl-C cancels what is pending, commits every finished job and
raises :class:`RunInterrupted`.

Executors: ``"local"`` runs the jobs in this process, in job order; ``"ray"``
runs them as Ray tasks of a few jobs each (``num_cpus=1``) with at most
``workers`` tasks in flight, on the running Ray, the cluster at ``address``
(or ``$RAY_ADDRESS``), or a private local Ray started here.  A task lost to the
cluster (worker or node died, result object lost) has its jobs run again,
:data:`ATTEMPTS` times at most; a job's own error is a failed row at once.  A
job is a pure function of its description (all seeds derive from stable
keys), so both executors and any worker count store the same rows apart from
the timing columns.
"""

from __future__ import annotations

import json
import platform
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any, Callable

import numpy as np

from mintet.errors import InputError

from .executors import ATTEMPTS, LocalLane, ray_pool, ray_session, run_local, run_ray, starts_private
from .jobs import execute_batch, execute_job, failed_batch
from .progress import Progress
from .store import BatchWriter, Store
from .suite import FILE_KIND, Job, Suite, expand, load_suite

__all__ = ["run_suite", "Summary", "RunInterrupted", "EXECUTORS", "ATTEMPTS"]

EXECUTORS = ("ray", "local")


# ---------------------------------------------------------------------------
# the suite
# ---------------------------------------------------------------------------


@dataclass
class Summary:
    """What a suite run did: counts, timing, the failures and skipped methods."""

    suite: str
    out_dir: str
    executor: str
    workers: int
    total: int  # jobs of the suite
    resumed: int  # already stored before this run
    ran: int  # finished in this run
    failed: int  # failed rows in the folder after this run
    seconds: float
    notes: list[str] = field(default_factory=list)
    failures: list[tuple[str, str]] = field(default_factory=list)  # (job id, error) of this run
    interrupted: bool = False
    damaged: list[str] = field(default_factory=list)  # part files found unsound and moved aside (their jobs rerun)
    damaged_dir: str | None = None  # where they went
    retried: list[tuple[str, str]] = field(default_factory=list)  # (job id, error) of each rerun after a system failure
    retried_failed: int = 0  # jobs stored as failed before this run, rerun now (retry_failed)
    while_starting: int = 0  # of those run now, run in the driver while a private Ray started (the local lane)
    ray_started: bool = True  # executor ray: whether Ray was started or joined (not when the lane ran every job)
    lane_seconds: float = 0.0  # the lane's jobs' own seconds

    @property
    def stored(self) -> int:
        return self.resumed + self.ran

    def text(self) -> str:
        """A one-paragraph human summary."""
        where = f"{self.executor}, {self.workers} worker{'s' if self.workers != 1 else ''}"
        head = "interrupted" if self.interrupted else "done"
        parts = [f"suite {self.suite} {head}: {self.stored} of {self.total} jobs stored in {self.out_dir}"]
        lane = f"; {self.while_starting} of them here while Ray started" if self.while_starting else ""
        if self.executor == "ray" and not self.ray_started and self.ran:
            where, lane = "ray not started", f": {self.lane_seconds:.1f} s of work, run here"
        parts.append(f"{self.ran} run now in {self.seconds:.1f} s ({where}{lane})")
        if self.resumed:
            parts.append(f"{self.resumed} kept from an earlier run")
        if self.retried_failed:
            parts.append(f"{self.retried_failed} that had failed run again")
        parts.append(f"{self.failed} failed" if self.failed else "none failed")
        text = "; ".join(parts) + "."
        if self.damaged:
            text += (f" {len(self.damaged)} damaged part file{'s' if len(self.damaged) != 1 else ''} moved to "
                     f"{self.damaged_dir} and their jobs rerun (first: {self.damaged[0]}).")
        if self.retried:
            jobs = len({j for j, _ in self.retried})
            text += (f" {jobs} job{'s' if jobs != 1 else ''} lost to a system failure and run again "
                     f"({len(self.retried)} retr{'ies' if len(self.retried) != 1 else 'y'}; first: {self.retried[0][0]}: "
                     f"{self.retried[0][1]}).")
        if self.failures:
            job, err = self.failures[0]
            more = f" (and {len(self.failures) - 1} more)" if len(self.failures) > 1 else ""
            text += f" First failure: {job}: {err}{more}."
        for note in self.notes:
            text += f" Note: {note}."
        if self.interrupted:
            text += " Rerun the same command to resume."
        elif self.failed:
            text += " Failed jobs are kept as results; add --retry-failed to run them again."
        return text


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a suite run: finished parts are kept; ``summary`` says how far it got."""

    def __init__(self, summary: Summary) -> None:
        super().__init__(summary.text())
        self.summary = summary


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _normal(obj) -> object:
    # Key order is kept: the order of [methods.*] tables is the job order.
    return json.loads(json.dumps(obj, default=str))


def run_suite(
    suite: Suite | str | Path,
    out_dir: str | Path,
    executor: str = "ray",
    address: str | None = None,
    workers: int | None = None,
    resume: bool = True,
    progress: bool = True,
    retry_failed: bool = False,
    batch_seconds: float = 2.0,
    task_seconds: float = 0.5,
    ray_after: float = 0.0,
) -> Summary:
    """Run every job of ``suite`` not yet stored in ``out_dir``; return a Summary.

    ``retry_failed``: also run again the jobs stored as failed (a failed row
    is a result, kept by default: most failures are the job's own and
    deterministic).  On Ray a job lost to a system failure (its worker or node
    died, its result was lost) is rerun within this run, :data:`ATTEMPTS` runs
    at most, and only then stored as failed.

    ``batch_seconds``: finished jobs are committed together once the oldest
    uncommitted one is this old (and at the end, and on Ctrl-C), so a kill
    loses at most that much finished work besides the jobs in flight.
    ``task_seconds``: on Ray, about this much work goes into one task (by the
    time the jobs have taken so far; the first tasks hold one job each).
    ``ray_after``: where a private Ray would be started, the jobs first run
    here until what is left looks like more than this many seconds of work
    (one core's); a suite that ends before that never starts Ray, whose start
    and stop cost seconds (``mintet run`` uses 6; 0: start Ray at once).

    Raises InputError for a bad suite/executor/folder (one line) and
    RunInterrupted on Ctrl-C (after cancelling pending work; parts kept).
    """
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor {executor!r}; choose from: {', '.join(EXECUTORS)}")
    if address is not None and executor != "ray":
        raise InputError("--address joins a Ray cluster: it needs --executor ray")
    if workers is not None and workers < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    if not batch_seconds >= 0 or not task_seconds >= 0 or not ray_after >= 0:
        raise InputError(f"batch, task and ray-after seconds must be >= 0, got {batch_seconds}, {task_seconds} "
                         f"and {ray_after}")
    if not isinstance(suite, Suite):
        suite = load_suite(suite)
    jobs, notes = expand(suite)
    if executor == "local" and workers and workers > 1:
        notes = [*notes, f"the local executor runs one job at a time (--workers {workers} applies to Ray)"]
    store = Store(out_dir)
    if store.root.exists() and not store.root.is_dir():
        raise InputError(f"output {str(out_dir)!r} exists and is not a folder")
    with store.lock():
        return _run_locked(suite, jobs, notes, store, executor, address, workers, resume, progress, retry_failed,
                           batch_seconds, task_seconds, ray_after)


class _Background:
    """``fn()`` in a thread of its own; :meth:`result` waits for it and returns its value or raises its error."""

    def __init__(self, fn: Callable[[], Any]) -> None:
        self._value: Any = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(fn,), name="mintet-compaction", daemon=True)
        self._thread.start()

    def _run(self, fn: Callable[[], Any]) -> None:
        try:
            self._value = fn()
        except BaseException as exc:  # handed to result()'s caller
            self._error = exc

    def wait(self) -> None:
        self._thread.join()

    def result(self) -> Any:
        self.wait()
        if self._error is not None:
            raise self._error
        return self._value


def _file_digests(jobs: list[Job]) -> dict[str, str | None]:
    """Each file instance's SHA-256 (None for a file that could not be read)."""
    return {j.instance_id: j.digest for j in jobs if j.kind == FILE_KIND}


def _new_manifest(suite: Suite, jobs: list[Job], notes: list[str], started: str) -> dict:
    return {
        "suite": suite.name,
        "description": suite.description,
        "source": suite.source,
        "definition": _normal(suite.definition),
        "toml": suite.text,
        "jobs": len(jobs),
        "job_ids": [j.job_id for j in jobs],
        "skipped": notes,
        "started": started,
        "versions": {
            "mintet": _version("mintet"),
            "numpy": np.__version__,
            "ray": _version("ray"),
            "pyarrow": _version("pyarrow"),
            "pandas": _version("pandas"),
            "python": platform.python_version(),
        },
        "host": platform.node(),
        "sessions": [],
    }


def _run_locked(suite: Suite, jobs: list[Job], notes: list[str], store: Store, executor: str, address: str | None,
                workers: int | None, resume: bool, progress: bool, retry_failed: bool, batch_seconds: float,
                task_seconds: float, ray_after: float) -> Summary:
    out_dir = str(store.root)
    try:
        old = store.read_manifest() if resume else None
    except InputError as exc:  # without it, results of another definition could be taken for this one's
        raise InputError(f"{exc}; it tells which suite the folder holds: --no-resume starts the folder afresh") from None
    if old is not None and (old.get("definition") != _normal(suite.definition) or old.get("job_ids") != [j.job_id for j in jobs]):
        raise InputError(
            f"{out_dir!r} holds results of a different suite definition ({old.get('suite')!r}); "
            "use another --out or --no-resume"
        )
    files = _file_digests(jobs)
    changed = [iid for iid, digest in files.items() if old is not None and old.get("files", {}).get(iid) != digest]
    if changed:
        raise InputError(f"{out_dir!r} holds results of {changed[0]} as it was before it changed"
                         + (f" (and {len(changed) - 1} more files)" if len(changed) > 1 else "")
                         + "; use another --out or --no-resume")
    if not resume:
        store.clear()
    store.prepare()

    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    manifest = old or _new_manifest(suite, jobs, notes, started)
    if files:
        manifest["files"] = files
    session = {"started": started, "executor": executor, "address": address, "workers": workers}
    manifest["sessions"].append(session)
    store.write_manifest(manifest)

    # Resume trusts only parts that read back sound; the rest go aside and their jobs rerun.
    scan = store.scan(j.job_id for j in jobs)
    damaged_dir = store.repair(scan)
    if scan.damaged:
        session["damaged"] = [d.text() for d in scan.damaged]
    done = scan.status
    again = {j for j, status in done.items() if status != "ok"} if retry_failed else set()
    store.drop(again)  # their failed rows go, so the new ones are stored once
    done = {j: status for j, status in done.items() if j not in again}
    pending = [j for j in jobs if j.job_id not in done]
    failed_before = sum(1 for status in done.values() if status != "ok")

    bar = Progress(suite.name, len(jobs), len(done), enabled=progress)
    for d in scan.damaged:
        rerun = len(set(d.jobs) & {j.job_id for j in pending})
        bar.note(f"damaged part moved to {damaged_dir}: {d.text()}"
                 + (f"; rerunning its {rerun} job{'s' if rerun != 1 else ''}" if rerun else ""))
    failures: list[tuple[str, str]] = []
    retried: list[tuple[str, str]] = []
    ran = 0
    t0 = time.perf_counter()
    writer = BatchWriter(store, seconds=batch_seconds)

    def finished(job_id: str, status: str, error: str | None) -> None:
        nonlocal ran
        ran += 1
        if status != "ok":
            failures.append((job_id, error))
        bar.update(job_id, status, error)

    def sink(job: Job, row: dict, gens: list) -> None:
        writer.add(row, gens)
        finished(job.job_id, row["status"], row["error"])
        if writer.due():
            writer.flush()

    # The writer and the bar are shared with the local lane's thread while Ray starts.
    shared = threading.Lock()

    def sink_batch(chunk: list[Job], result) -> None:
        runs, gens = result
        with shared:
            writer.add_tables(runs, gens)
            for job_id, status, error in zip(*(runs.column(c).to_pylist() for c in ("job_id", "status", "error"))):
                finished(job_id, status, error)
            if writer.due():
                writer.flush()

    def tick() -> None:
        with shared:
            if writer.due():
                writer.flush()

    def on_retry(job: Job, attempt: int, error: str) -> None:
        retried.append((job.job_id, error))
        bar.note(f"RETRY {job.job_id} (attempt {attempt} of {ATTEMPTS}) after a system failure: {error}")

    n_workers = 1 if executor == "local" else (workers or 1)
    ray_started = False
    interrupted = False
    lane = None
    compaction = None
    try:
        if executor == "local":
            run_local(pending, sink, execute_job)
        elif pending:
            # The first jobs run here while Ray starts, and before it while the work left is too little
            # to pay for its start (ARCHITECTURE.md, "The batch runner on Ray").
            lane = LocalLane(deque(pending), sink, execute_job, shared)
            if ray_after > 0 and starts_private(address) and not lane.run_until(ray_after):
                n_workers = 1  # all done here: Ray would not have paid for its start
            else:
                with ray_session(address, workers, meanwhile=lane) as ray:
                    ray_started = True
                    pool = ray_pool(ray, workers, execute_batch)
                    n_workers = pool.slots
                    lane.stop()  # (the session stopped it already, if it ran it): no job taken twice
                    run_ray(list(lane.queue), sink_batch, pool, failed_batch, on_retry, tick, chunk_seconds=task_seconds)
                    lane.join()
                    with shared:
                        writer.flush()
                    # A private Ray's shutdown waits on its processes, the CPUs idle:
                    # the store is compacted meanwhile (ARCHITECTURE.md, "The batch runner on Ray").
                    compaction = _Background(store.compact)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if lane is not None:
            # After join() a no-op; else (Ctrl-C, Ray failed to start) the job it runs is not
            # stored: it runs again on resume.
            lane.close()
        bar.close()
        # Every finished job is committed, also on Ctrl-C (a second failure must not hide the first).
        with shared:
            if interrupted:
                _quietly(writer.flush)
            else:
                writer.flush()
        if compaction is not None:
            compaction.wait()  # atomic and idempotent, but the folder's lock must outlive it
    merged = 0
    if not interrupted:
        merged, _ = compaction.result() if compaction is not None else store.compact()
    if executor == "ray" and pending:
        session["ray_started"] = ray_started
    session.update(interrupted=interrupted, ran=ran, failed=len(failures), retried=len(retried), commits=writer.commits,
                   compacted=merged, finished=datetime.now(timezone.utc).isoformat(timespec="seconds"))
    summary = Summary(suite.name, out_dir, executor, n_workers, len(jobs), len(done), ran,
                      failed_before + len(failures), time.perf_counter() - t0, notes, failures, interrupted,
                      damaged=[d.text() for d in scan.damaged], damaged_dir=None if damaged_dir is None else str(damaged_dir),
                      retried=retried, retried_failed=len(again), while_starting=0 if lane is None else lane.ran,
                      ray_started=ray_started, lane_seconds=0.0 if lane is None else lane.busy)
    if interrupted:
        _quietly(store.write_index)
        _quietly(store.write_manifest, manifest)
        raise RunInterrupted(summary) from None
    if writer.commits and not merged:
        store.write_index()
    store.write_manifest(manifest)
    return summary


def _quietly(fn, *args) -> None:
    # During Ctrl-C clean-up a second failure must not hide the first.
    try:
        fn(*args)
    except BaseException:
        pass
