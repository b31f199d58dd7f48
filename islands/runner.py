"""Run a suite's jobs in-process or on Ray, store each as it finishes, resume after interruption.

``run_suite(suite, out_dir)`` expands the suite (:mod:`mintet.islands.suite`), skips
the jobs already stored soundly in ``out_dir`` (resume; a part that does not
read back sound is moved to ``out_dir/damaged/`` and its job rerun), runs the
rest (:mod:`mintet.islands.jobs`, on an executor of
:mod:`mintet.islands.executors`) and writes every finished job's parts at once
(:mod:`mintet.islands.store`), so an interruption loses at most the jobs in
flight.  A job that raises becomes a ``failed`` row with its error; the suite
goes on.  Ctrl-C cancels what is pending, keeps every finished part and raises
:class:`RunInterrupted`.

Executors: ``"local"`` runs the jobs in this process, in job order; ``"ray"``
runs each as a Ray task (``num_cpus=1``) with at most ``workers`` in flight,
on a local Ray started here (``num_cpus`` = workers or the machine's cores)
or, with ``address`` (``"auto"``, ``"HOST:PORT"``, ``"ray://HOST:PORT"``), on
an existing cluster.  A task lost to the cluster (worker or node died, result
object lost) is run again, :data:`ATTEMPTS` times at most; a job's own error
is a failed row at once.  A job is a pure function of its description (all seeds
derive from stable keys), so both executors and any worker count store the
same rows apart from the timing columns.
"""

from __future__ import annotations

import json
import platform
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import numpy as np

from mintet.errors import InputError

from .executors import ATTEMPTS, ray_pool, ray_session, run_local, run_ray
from .jobs import execute_job, failed_row
from .progress import Progress
from .store import Store
from .suite import Job, Suite, expand, load_suite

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

    @property
    def stored(self) -> int:
        return self.resumed + self.ran

    def text(self) -> str:
        """A one-paragraph human summary."""
        where = f"{self.executor}, {self.workers} worker{'s' if self.workers != 1 else ''}"
        head = "interrupted" if self.interrupted else "done"
        parts = [f"suite {self.suite} {head}: {self.stored} of {self.total} jobs stored in {self.out_dir}"]
        parts.append(f"{self.ran} run now in {self.seconds:.1f} s ({where})")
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
) -> Summary:
    """Run every job of ``suite`` not yet stored in ``out_dir``; return a Summary.

    ``retry_failed``: also run again the jobs stored as failed (a failed row
    is a result, kept by default: most failures are the job's own and
    deterministic).  On Ray a job lost to a system failure (its worker or node
    died, its result was lost) is rerun within this run, :data:`ATTEMPTS` runs
    at most, and only then stored as failed.

    Raises InputError for a bad suite/executor/folder (one line) and
    RunInterrupted on Ctrl-C (after cancelling pending work; parts kept).
    """
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor {executor!r}; choose from: {', '.join(EXECUTORS)}")
    if address is not None and executor != "ray":
        raise InputError("--address joins a Ray cluster: it needs --executor ray")
    if workers is not None and workers < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    if not isinstance(suite, Suite):
        suite = load_suite(suite)
    jobs, notes = expand(suite)
    if executor == "local" and workers and workers > 1:
        notes = [*notes, f"the local executor runs one job at a time (--workers {workers} applies to Ray)"]
    store = Store(out_dir)
    if store.root.exists() and not store.root.is_dir():
        raise InputError(f"output {str(out_dir)!r} exists and is not a folder")

    old = store.read_manifest() if resume else None
    if old is not None and (old.get("definition") != _normal(suite.definition) or old.get("job_ids") != [j.job_id for j in jobs]):
        raise InputError(
            f"{str(out_dir)!r} holds results of a different suite definition ({old.get('suite')!r}); "
            "use another --out or --no-resume"
        )
    if not resume:
        store.clear()
    store.prepare()

    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    manifest = old or {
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
    session = {"started": started, "executor": executor, "address": address, "workers": workers}
    manifest["sessions"].append(session)
    store.write_manifest(manifest)

    # Resume trusts only parts that read back sound; the rest go aside and their jobs rerun.
    scan = store.scan(j.job_id for j in jobs)
    damaged_dir = None
    if scan.damaged:
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        damaged_dir = str(store.move_aside(scan.damaged, stamp))
        session["damaged"] = [d.text() for d in scan.damaged]
    done = scan.status
    again = {j for j, status in done.items() if status != "ok"} if retry_failed else set()
    done = {j: status for j, status in done.items() if j not in again}
    pending = [j for j in jobs if j.job_id not in done]
    failed_before = sum(1 for status in done.values() if status != "ok")

    bar = Progress(suite.name, len(jobs), len(done), enabled=progress)
    for d in scan.damaged:
        bar.note(f"damaged part moved to {damaged_dir}: {d.text()}" + ("" if d.job_id is None else "; rerunning its job"))
    failures: list[tuple[str, str]] = []
    retried: list[tuple[str, str]] = []
    ran = 0
    t0 = time.perf_counter()

    def sink(job: Job, row: dict, gens: list) -> None:
        nonlocal ran
        store.write_job(row, gens)
        ran += 1
        if row["status"] != "ok":
            failures.append((job.job_id, row["error"]))
        bar.update(job.job_id, row["status"], row["error"])

    def on_retry(job: Job, attempt: int, error: str) -> None:
        retried.append((job.job_id, error))
        bar.note(f"RETRY {job.job_id} (attempt {attempt} of {ATTEMPTS}) after a system failure: {error}")

    n_workers = 1 if executor == "local" else (workers or 1)
    interrupted = False
    try:
        if executor == "local":
            run_local(pending, sink, execute_job)
        elif pending:
            with ray_session(address, workers) as ray:
                pool = ray_pool(ray, workers, execute_job)
                n_workers = pool.slots
                run_ray(pending, sink, pool, failed_row, on_retry)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
    summary = Summary(suite.name, str(out_dir), executor, n_workers, len(jobs), len(done), ran,
                      failed_before + len(failures), time.perf_counter() - t0, notes, failures, interrupted,
                      damaged=[d.text() for d in scan.damaged], damaged_dir=damaged_dir, retried=retried,
                      retried_failed=len(again))
    session.update(interrupted=interrupted, ran=ran, failed=len(failures), retried=len(retried),
                   finished=datetime.now(timezone.utc).isoformat(timespec="seconds"))
    if interrupted:
        _quietly(store.write_manifest, manifest)
        raise RunInterrupted(summary) from None
    store.write_manifest(manifest)
    return summary


def _quietly(fn, *args) -> None:
    # During Ctrl-C clean-up a second failure must not hide the first.
    try:
        fn(*args)
    except BaseException:
        pass
