"""Run a suite's jobs in-process or on Ray, store each as it finishes, resume after interruption.

``run_suite(suite, out_dir)`` expands the suite (:mod:`mintet.islands.suite`), skips
the jobs already stored soundly in ``out_dir`` (resume; a part that does not
read back sound is moved to ``out_dir/damaged/`` and its job rerun), runs the
rest and writes every finished job's parts at once (:mod:`mintet.islands.store`), so
an interruption loses at most the jobs in flight.  A job that raises becomes a
``failed`` row with its error; the suite goes on.  Ctrl-C cancels what is
pending, keeps every finished part and raises :class:`RunInterrupted`.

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
import logging
import math
import os
import platform
import socket
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Callable

import numpy as np

from mintet.errors import InputError
from mintet.ga import GAConfig, evolve, initial_population
from mintet.initializers import baseline
from mintet.points import generate
from mintet.problem import Problem, prepare
from mintet.rngs import Stream
from mintet.reference.verify import verify

from .store import Store
from .suite import Job, Suite, expand, load_suite

__all__ = ["run_suite", "execute_job", "Summary", "RunInterrupted", "EXECUTORS", "ATTEMPTS"]

EXECUTORS = ("ray", "local")


# ---------------------------------------------------------------------------
# one job (runs in the driver or in a Ray worker)
# ---------------------------------------------------------------------------


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    msg = text[0] if text else ""
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def _base_row(job: Job) -> dict:
    return {
        "suite": job.suite,
        "job_index": job.index,
        "job_id": job.job_id,
        "instance_id": job.instance_id,
        "kind": job.kind,
        "n": job.n,
        "set": job.set,
        "optimum": job.optimum,
        "method": job.method,
        "method_kind": job.method_kind,
        "params": json.dumps(job.params, sort_keys=True),
        "seed": job.seed,
        "method_seed": job.method_seed,
        "status": "failed",
        "error": None,
        "points": [],
        "tets": [],
    }


def failed_row(job: Job, error: str, points: list | None = None, seconds: float | None = None) -> dict:
    """The runs row of a job that did not produce a result."""
    row = _base_row(job)
    row.update(error=error, points=points or [], seconds=seconds)
    return row


def _gen_row(job: Job, r: dict, island: int, init: str | None, seconds) -> dict:
    return {
        "suite": job.suite,
        "job_id": job.job_id,
        "instance_id": job.instance_id,
        "n": job.n,
        "method": job.method,
        "island": island,
        "init": init,
        "generation": r["generation"],
        "best": r.get("best"),
        "mean": None if r.get("mean") is None else float(r["mean"]),
        "worst": r.get("worst"),
        "distinct": r.get("distinct"),
        "flips_23": r.get("flips_23"),
        "flips_32": r.get("flips_32"),
        "crossovers": r.get("crossovers"),
        "migrants_in": r.get("migrants_in", 0),
        "seconds": seconds,
    }


class _Clock:
    """A history callback that times each row: seconds since the previous row (or the start)."""

    def __init__(self) -> None:
        self.last = time.perf_counter()
        self.durations: list[float] = []

    def __call__(self, _row=None) -> None:
        now = time.perf_counter()
        self.durations.append(now - self.last)
        self.last = now

    def at(self, i: int):
        return self.durations[i] if i < len(self.durations) else None


def one_baseline(problem: Problem, method: str, seed: int):
    return baseline(problem, method, seed)


def _population_best(problem: Problem, init: str, size: int, seed: int):
    # The stream is the one the GA with this seed starts from, so member 0 is
    # the one-draw baseline and the best can only be better.
    members = initial_population(problem, init, size, Stream(np.random.default_rng(seed)))
    return min(members, key=lambda T: T.internal_edges)


def _run_baseline(job: Job, problem: Problem):
    p = job.params
    one = one_baseline(problem, p["baseline"], job.method_seed)
    best = one if p["population"] is None else _population_best(problem, p["baseline"], p["population"], job.method_seed)
    if best.internal_edges > one.internal_edges:  # cannot happen (member 0 is `one`); keep the promise anyway
        best = one
    T, source = (best, "baseline_best") if p["report"] == "best" else (one, "baseline_one")
    fields = dict(
        best_from=source,
        best_generation=0,
        generations=0,
        initial_best=best.internal_edges,
        baseline_one=one.internal_edges,
        baseline_best=best.internal_edges,
    )
    return T, fields, []


def _search_fields(res, baseline_one: int) -> dict:
    """The runs fields of a search (GA, islands, local search) result."""
    return dict(
        best_from="search",
        best_generation=res.best_generation,
        generations=res.generations,
        initial_best=res.initial_best,
        baseline_one=baseline_one,
        baseline_best=res.initial_best,
    )


def _run_ga(job: Job, problem: Problem):
    cfg = GAConfig(**job.params)
    clock = _Clock()
    res = evolve(problem, cfg, seed=job.method_seed, callback=clock)
    gens = [_gen_row(job, r, 0, cfg.init, clock.at(i)) for i, r in enumerate(res.history)]
    return res.best, _search_fields(res, one_baseline(problem, cfg.init, job.method_seed).internal_edges), gens


def _run_islands(job: Job, problem: Problem):
    from .archipelago import ArchipelagoConfig, IslandSpec, run_archipelago

    p = job.params
    specs = tuple(IslandSpec(s["init"], s["mutation"], s["population"]) for s in p["islands"])
    cfg = ArchipelagoConfig(
        islands=specs,
        topology=p["topology"],
        interval=p["interval"],
        migrants=p["migrants"],
        generations=p["generations"],
        population=p["population"],
        ga=GAConfig(**p["ga"]),
        target=p["target"],
    )
    # In-process inside this job: the suite's parallelism is across jobs.
    res = run_archipelago(problem.points, cfg, seed=job.method_seed, executor="local")
    gens = [_gen_row(job, r, int(r["island"]), r.get("init"), r.get("seconds")) for r in res.history]
    inits = sorted({s["init"] for s in p["islands"]})
    one = min(one_baseline(problem, init, job.method_seed).internal_edges for init in inits)
    return res.best, _search_fields(res, one), gens


def _run_memetic(job: Job, problem: Problem):
    from mintet.memetic import MemeticConfig

    from .archipelago import ArchipelagoConfig, IslandSpec, run_archipelago

    p = job.params
    specs = tuple(IslandSpec(s["init"], s["mutation"], s["population"]) for s in p["islands"])
    cfg = ArchipelagoConfig(
        islands=specs, topology=p["topology"], interval=p["interval"], migrants=p["migrants"],
        generations=p["generations"], target=p["target"], algorithm="memetic", memetic=MemeticConfig(**p["memetic"]),
    )
    # In-process inside this job: the suite's parallelism is across jobs.
    res = run_archipelago(problem.points, cfg, seed=job.method_seed, executor="local")
    gens = [_gen_row(job, r, int(r["island"]), r.get("init"), r.get("seconds")) for r in res.history]
    inits = sorted({s["init"] for s in p["islands"]})
    one = min(one_baseline(problem, init, job.method_seed).internal_edges for init in inits)
    return res.best, _search_fields(res, one), gens


def _run_local_search(job: Job, problem: Problem):
    from mintet.localsearch import local_search

    p = dict(job.params)
    flips, init = p.pop("flips"), p.pop("init")
    clock = _Clock()
    res = local_search(problem.points, flips, init=init, seed=job.method_seed, callback=clock, **p)
    gens = [_gen_row(job, r, 0, init, clock.at(i)) for i, r in enumerate(res.history)]
    return res.best, _search_fields(res, one_baseline(problem, init, job.method_seed).internal_edges), gens


def _run_exact(job: Job, problem: Problem):
    """The proven minimum by integer programming; ``best_from`` says whether it is proven."""
    from mintet.exact import solve_exact

    res = solve_exact(problem, time_limit=job.params.get("time_limit", 60))
    # "optimal"/"certified": proven; "time limit": the best found, with res.lower_bound below it.
    proven = res.status in ("certified", "optimal")
    # lower_bound: the best proven lower bound (internal edges; = best when proven), so a
    # table can show the gap where the time ran out.
    fields = dict(best_from="optimal" if proven else "time limit", best_generation=None, generations=None,
                  initial_best=None, baseline_one=None, baseline_best=None,
                  lower_bound=int(res.lower_bound) - (problem.n - 3))
    return res.tetrahedralization, fields, []


def execute_job(job: Job) -> tuple[dict, list[dict]]:
    """Run one job: (its runs row, its generations rows).  Never raises for a job's own failure.

    The result is a pure function of ``job`` apart from the ``seconds`` fields.
    KeyboardInterrupt (and other BaseExceptions) propagate: an interrupted job
    is not a failed one.
    """
    t0 = time.perf_counter()
    points: list = []
    try:
        if job.error is not None:
            raise InputError(job.error)
        problem = prepare(generate(job.kind, job.n, job.points_seed()))
        points = problem.points.tolist()
        if job.method_kind == "baseline":
            T, fields, gens = _run_baseline(job, problem)
        elif job.method_kind == "ga":
            T, fields, gens = _run_ga(job, problem)
        elif job.method_kind == "islands":
            T, fields, gens = _run_islands(job, problem)
        elif job.method_kind == "memetic":
            T, fields, gens = _run_memetic(job, problem)
        elif job.method_kind == "local_search":
            T, fields, gens = _run_local_search(job, problem)
        elif job.method_kind == "exact":
            T, fields, gens = _run_exact(job, problem)
        else:
            raise InputError(f"unknown method kind {job.method_kind!r}")
        tets = T.tet_array()
        # Nothing is stored that the certificate does not accept.
        verdict = verify(problem, tets)
        if not verdict:
            raise AssertionError(f"invalid tetrahedralization: {verdict.reason}")
        row = _base_row(job)
        row.update(fields)
        row.update(
            status="ok",
            best=int(T.internal_edges),
            tetrahedra=int(T.tetrahedra),
            seconds=time.perf_counter() - t0,
            points=points,
            tets=tets.tolist(),
        )
        return row, gens
    except Exception as exc:  # a job's failure is data, not the suite's end
        return failed_row(job, _one_line(exc), points, time.perf_counter() - t0), []


# ---------------------------------------------------------------------------
# progress
# ---------------------------------------------------------------------------


def _clock_text(s: float) -> str:
    s = int(s)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """A one-line progress bar on stderr (redrawn on a terminal, throttled lines otherwise)."""

    def __init__(self, name: str, total: int, already: int, enabled: bool = True, stream=None) -> None:
        self.name = name
        self.total = total
        self.done = already
        self.failed = 0
        self.enabled = enabled and total > 0
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._last = -math.inf  # the first finished job is always shown
        self._width = 0
        if self.enabled and not self.tty and already:
            self._line(f"{already} of {total} already stored")

    def _text(self, last: str = "") -> str:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(24 * frac) + "-" * (24 - int(24 * frac))
        fail = f"  failed {self.failed}" if self.failed else ""
        return f"{self.name} [{bar}] {self.done}/{self.total}{fail}  {_clock_text(time.perf_counter() - self.t0)}  {last}".rstrip()

    def _line(self, extra: str) -> None:
        self.stream.write(self._text(extra) + "\n")
        self.stream.flush()

    def update(self, job_id: str, status: str, error: str | None = None) -> None:
        self.done += 1
        if status != "ok":
            self.failed += 1
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            text = self._text(job_id)
            self.stream.write("\r" + text.ljust(self._width))
            self._width = len(text)
            self.stream.flush()
        elif status != "ok":
            self._line(f"FAILED {job_id}: {error}")
        elif now - self._last >= 5.0 or self.done == self.total:
            self._line(job_id)
            self._last = now
        if self.tty and status != "ok":
            self.stream.write(f"\nFAILED {job_id}: {error}\n")
            self.stream.flush()
            self._width = 0

    def note(self, text: str) -> None:
        """A line of its own (before the bar starts on a terminal)."""
        if self.enabled:
            self.stream.write(("\n" if self.tty and self._width else "") + text + "\n")
            self.stream.flush()
            self._width = 0

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------------
# executors
# ---------------------------------------------------------------------------

Sink = Callable[[Job, dict, list], None]


def _run_local(jobs: list[Job], sink: Sink) -> None:
    for job in jobs:
        row, gens = execute_job(job)
        sink(job, row, gens)


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """Fail fast (InputError) if a HOST:PORT or "auto" Ray address has nothing listening.

    ray.init retries an unreachable GCS for minutes, and "auto" happily picks a
    stale address left in Ray's temp folder by a cluster that has since stopped.
    """
    target = address
    if address == "auto":
        try:
            from ray._private.services import canonicalize_bootstrap_address_or_die

            target = canonicalize_bootstrap_address_or_die("auto")
        except ConnectionError as exc:
            raise InputError(f"no running Ray cluster found for --address auto: {_one_line(exc)}") from None
        except Exception:
            return  # a private helper that moved: let ray.init decide
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        return  # not HOST:PORT; ray.init will say what is wrong
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as exc:
        found = f" (found {target} for auto)" if address == "auto" else ""
        raise InputError(f"cannot reach the Ray cluster at {target}{found}: {exc.strerror or exc}") from None


class _RayPool:
    """Ray set-up and tear-down: joins ``address`` or starts a local Ray it then owns.

    The local Ray is private to this run (``address="local"``) and has no
    dashboard.  Its ports listen on every interface (Ray has no option to bind
    them to loopback), so what guards them is Ray's token authentication, on by
    default from Ray 2.59 (``ray.init`` creates ~/.ray/auth_token if it is
    missing); only an explicit ``RAY_AUTH_MODE=disabled`` turns it off, and
    Ray then warns.
    """

    def __init__(self, address: str | None, workers: int | None) -> None:
        import ray

        self.ray = ray
        self.owned = False
        if not ray.is_initialized():
            quiet = dict(logging_level=logging.WARNING, log_to_driver=False)
            try:
                if address is None:
                    # "local": always a fresh instance, even where a `ray start`
                    # cluster (or a stale address file of one) is around.
                    ray.init(address="local", num_cpus=workers or os.cpu_count() or 1, include_dashboard=False, **quiet)
                elif address.startswith("ray://"):
                    ray.init(address=address)  # Ray Client forwards unknown kwargs to the server
                else:
                    _check_reachable(address)
                    ray.init(address=address, **quiet)
            except InputError:
                raise
            except ray.exceptions.AuthenticationError as exc:
                if address is None:  # e.g. RAY_AUTH_TOKEN_PATH naming a missing file
                    raise InputError(f"cannot start a local Ray: {_one_line(exc)}") from None
                # Ray's own message is a paragraph; say what to do in one line.
                raise InputError(
                    f"the Ray cluster at {address!r} did not accept this client's authentication token (missing or "
                    "wrong): put the token that `ray get-auth-token` prints on the head node in ~/.ray/auth_token "
                    "here, or in RAY_AUTH_TOKEN (a cluster started with RAY_AUTH_MODE=disabled needs it here too)") from None
            except (ConnectionError, ValueError, RuntimeError) as exc:
                where = f"the Ray cluster at {address!r}" if address else "a local Ray"
                raise InputError(f"cannot start or join {where}: {_one_line(exc)}") from None
            self.owned = True
        cpus = int(ray.cluster_resources().get("CPU", 1))
        # At most `workers` jobs in flight, even on a bigger (or shared) cluster.
        self.slots = max(1, min(workers, cpus) if workers else cpus)
        self.remote = ray.remote(num_cpus=1, max_retries=0)(execute_job)

    def close(self) -> None:
        if self.owned:
            self.ray.shutdown()


#: Attempts per job on Ray: a job lost to a system failure is run again, at most this often in all.
ATTEMPTS = 3

# Failures of the cluster, not of the job: the worker process, its node or the
# object holding the result went away.  A job's own errors never get here
# (execute_job turns them into a failed row); what remains is Ray telling us
# the job did not get to finish, so running it again is safe (it is a pure
# function of its description) and gives the same rows.
_SYSTEM_FAILURES = ("WorkerCrashedError", "NodeDiedError", "ObjectLostError", "RayActorError", "LocalRayletDiedError",
                    "OutOfMemoryError", "ObjectStoreFullError", "OutOfDiskError", "RaySystemError", "RpcError")


def _system_failure(ray, exc: BaseException) -> bool:
    kinds = tuple(k for k in (getattr(ray.exceptions, n, None) for n in _SYSTEM_FAILURES) if isinstance(k, type))
    return isinstance(exc, kinds)


Retry = Callable[[Job, int, str], None]


def _run_ray(jobs: list[Job], sink: Sink, pool: _RayPool, on_retry: Retry | None = None) -> None:
    """Run the jobs as Ray tasks, at most ``pool.slots`` in flight, in job order; sink each result.

    A job lost to a system failure (:data:`_SYSTEM_FAILURES`) goes back to
    the front of the queue, up to :data:`ATTEMPTS` runs in all (``on_retry``
    hears of each: job, the attempt about to start, the error); after that,
    or for any other Ray error, it is sunk as a failed row.
    """
    ray = pool.ray
    queue = list(reversed(jobs))  # pop() from the end = job order
    inflight: dict = {}
    attempts: dict[str, int] = {}
    try:
        while queue or inflight:
            while queue and len(inflight) < pool.slots:
                job = queue.pop()
                attempts[job.job_id] = attempts.get(job.job_id, 0) + 1
                inflight[pool.remote.remote(job)] = job
            ready, _ = ray.wait(list(inflight), num_returns=1)
            for ref in ready:
                job = inflight.pop(ref)
                try:
                    row, gens = ray.get(ref)
                except ray.exceptions.RayError as exc:  # the job did not finish: Ray says why
                    error = _one_line(exc)
                    n = attempts[job.job_id]
                    if _system_failure(ray, exc) and n < ATTEMPTS:
                        if on_retry is not None:
                            on_retry(job, n + 1, error)
                        queue.append(job)  # next to run
                        continue
                    if _system_failure(ray, exc):
                        error += f" (a system failure, {n} attempts)"
                    row, gens = failed_row(job, error), []
                sink(job, row, gens)
    finally:
        # Normal exit leaves nothing in flight; on Ctrl-C stop what is running.
        for ref in inflight:
            try:
                ray.cancel(ref, force=True)
            except Exception:
                pass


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

    pool = None
    n_workers = 1 if executor == "local" else (workers or 1)
    interrupted = False
    try:
        if executor == "local":
            _run_local(pending, sink)
        elif pending:
            pool = _RayPool(address, workers)
            n_workers = pool.slots
            _run_ray(pending, sink, pool, on_retry)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        if pool is not None:
            # On Ctrl-C (or an unexpected error) a failing shutdown must not hide the cause.
            _quietly(pool.close)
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
