"""Where jobs run: in this process, or as Ray tasks with retries; and the one way mintet starts Ray.

:func:`ray_session` (from :mod:`mintet.raysession`, re-exported here) is the
only place that starts or joins Ray: inside a running Ray it does nothing;
with an address it joins that cluster; otherwise it starts a private local
Ray for the command and stops it afterwards.

:func:`run_local` runs jobs one after another in this process and hands each
result to ``sink(job, row, gens)``; a :class:`LocalLane` does the same in a
thread while Ray starts; :func:`run_ray` runs them as Ray tasks of
a few jobs each, at most ``pool.slots`` in flight, hands each task's result to
``sink(jobs, result)``, and runs a job lost to a system failure (its worker or
node died, its result was lost) again, :data:`ATTEMPTS` runs at most.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

from mintet.errors import InputError, one_line
from mintet.raysession import PRIVATE_RAY_CONFIG, ray_session, starts_private  # noqa: F401  (re-exported: the runner's names)

if TYPE_CHECKING:
    from .suite import Job

__all__ = ["ray_session", "starts_private", "RayPool", "ray_pool", "run_local", "LocalLane", "run_ray", "one_line", "ATTEMPTS", "SYSTEM_FAILURES"]

Sink = Callable[["Job", dict, list], None]  # (job, its runs row, its generation rows)
BatchSink = Callable[[list, Any], None]  # (jobs, the result of running them)
Retry = Callable[["Job", int, str], None]  # (job, the attempt about to start, the error)
Lost = Callable[["Job", str], Any]  # (job, error) -> the result of a job that did not finish

#: Attempts per job on Ray: a job lost to a system failure is run again, at most this often in all.
ATTEMPTS = 3

# Failures of the cluster, not of the job: the worker process, its node or the
# object holding the result went away.  A job's own errors never get here
# (execute_job turns them into a failed row); what remains is Ray telling us
# the job did not get to finish, so running it again is safe (it is a pure
# function of its description) and gives the same rows.
SYSTEM_FAILURES = ("WorkerCrashedError", "NodeDiedError", "ObjectLostError", "RayActorError", "LocalRayletDiedError",
                   "OutOfMemoryError", "ObjectStoreFullError", "OutOfDiskError", "RaySystemError", "RpcError")


# ---------------------------------------------------------------------------
# executors
# ---------------------------------------------------------------------------


@dataclass
class RayPool:
    """What :func:`run_ray` needs of Ray: the module, the workers it may use, the remote job function,
    and the tasks kept in flight per worker (``depth``)."""

    ray: Any
    slots: int
    remote: Any
    depth: int = 1


def ray_pool(ray, workers: int | None, fn: Callable) -> RayPool:
    """A pool on the running Ray running ``fn`` remotely on ``workers`` CPUs at most (default: the cluster's).

    Two tasks per worker are kept in flight, so a worker that finishes one
    starts the next while the driver stores the first one's results.
    """
    cpus = int(ray.cluster_resources().get("CPU", 1))
    # At most `workers` tasks running at once, even on a bigger (or shared) cluster.
    slots = max(1, min(workers, cpus) if workers else cpus)
    return RayPool(ray, slots, ray.remote(num_cpus=1, max_retries=0)(fn), depth=2)


def run_local(jobs: list["Job"], sink: Sink, execute: Callable) -> None:
    """Run ``jobs`` in this process with ``execute``, in order; sink each result."""
    for job in jobs:
        row, gens = execute(job)
        sink(job, row, gens)


class LocalLane:
    """Jobs from the front of a queue, run in a thread of this process, while Ray starts.

    A private Ray takes seconds to start; a lane spends them on the first
    jobs instead of waiting (:func:`ray_session` uses it for a private start
    only, not when joining a cluster).  The compiled
    searches release the GIL, so ``ray.init`` in the main thread goes on
    meanwhile.  As the ``meanwhile`` of :func:`ray_session`: entering starts
    the thread; leaving stops it taking jobs, so the queue is the caller's
    again (the job the lane is running still finishes and is sunk); then
    :meth:`join` waits for that job, or :meth:`close` drops it (Ctrl-C: it is
    not stored and runs again on resume).  ``sink(job, row, gens)`` is called
    with ``lock`` held, the lock the caller holds around its own use of the
    sink's store.  Results equal :func:`run_local`'s: a job is a pure function
    of its description.

    >>> lane = LocalLane(deque(jobs), sink, execute_job, threading.Lock())   # doctest: +SKIP
    >>> with ray_session(meanwhile=lane) as ray:                             # doctest: +SKIP
    ...     run_ray(list(lane.queue), ...)
    >>> lane.join()                                                          # doctest: +SKIP
    """

    def __init__(self, queue: deque, sink: Sink, execute: Callable, lock: threading.Lock):
        self.queue, self.sink, self.execute, self.lock = queue, sink, execute, lock
        self.ran = 0
        self.busy = 0.0  # seconds the lane's finished jobs took
        self._first = 0.0  # of them, the first one's
        self._running_since: float | None = None  # when the job it runs now started
        self._taking = threading.Lock()  # held while a job leaves the queue, so stop() leaves none half-taken
        self._stopped = self._closed = False
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="mintet-local-lane", daemon=True)

    def __enter__(self) -> "LocalLane":
        self.start()
        return self

    def start(self) -> None:
        """Start taking jobs (once; a lane already started goes on)."""
        if self._thread.ident is None:
            self._thread.start()

    #: What a process's first job may spend warming up (its imports and first allocations take tenths
    #: of a second, where the next jobs of a small suite take milliseconds): not counted as work while
    #: only that job is known.
    WARM_UP = 0.3

    def work_left(self) -> float:
        """Seconds of one core the queued jobs would take: as many times the mean of the jobs run so far
        (the first left out, for its warm-up), and what the job running now has taken beyond that mean."""
        since = self._running_since
        running = 0.0 if since is None else time.monotonic() - since
        if self.ran < 2:  # only the first job known: its time beyond a warm-up, for each job queued
            return max(0.0, (self._first if self.ran else running) - self.WARM_UP) * len(self.queue)
        mean = (self.busy - self._first) / (self.ran - 1)
        return mean * len(self.queue) + max(0.0, running - mean)

    def run_until(self, seconds: float, poll: float = 0.01) -> bool:
        """Let the lane run until its queued jobs look like more than ``seconds`` of work (True) or it
        has run them all (False, after :meth:`join`).  The runner asks it before starting a private Ray,
        which costs seconds of its own: a suite with less work than that ends here without one."""
        self.start()
        while self._thread.is_alive():
            if self.work_left() > seconds:
                return True
            self._thread.join(poll)
        self.join()
        return False

    def __exit__(self, *exc) -> None:
        self.stop()

    def stop(self) -> None:
        """No job leaves the queue for the lane after this returns."""
        with self._taking:
            self._stopped = True

    def close(self) -> None:
        """Stop, and drop the result of the job running now (nothing reaches the sink after this returns)."""
        self.stop()
        with self.lock:
            self._closed = True

    def join(self) -> None:
        """Wait for the lane's last job to be sunk; re-raise what went wrong in the thread, if anything."""
        self.stop()
        if self._thread.ident is not None:  # started
            self._thread.join()
        if self._error is not None:
            raise self._error

    def _next(self):
        with self._taking:
            return None if self._stopped or not self.queue else self.queue.popleft()

    def _run(self) -> None:
        try:
            while (job := self._next()) is not None:
                self._running_since = start = time.monotonic()
                row, gens = self.execute(job)
                took = time.monotonic() - start
                self._running_since = None  # a commit in the sink below (an fsync) is not the job's work
                with self.lock:
                    if self._closed:
                        return
                    self.sink(job, row, gens)
                    if not self.ran:
                        self._first = took
                    self.busy += took
                    self.ran += 1
        except BaseException as exc:  # e.g. the store failed: the main thread re-raises it at join()
            self._error = exc


def system_failure(ray, exc: BaseException) -> bool:
    """Whether ``exc`` is Ray saying a job did not get to finish (see :data:`SYSTEM_FAILURES`)."""
    kinds = tuple(k for k in (getattr(ray.exceptions, n, None) for n in SYSTEM_FAILURES) if isinstance(k, type))
    return isinstance(exc, kinds)


def run_ray(jobs: list["Job"], sink: BatchSink, pool: RayPool, lost: Lost, on_retry: Retry | None = None,
            tick: Callable[[], None] | None = None, chunk_seconds: float = 0.5, max_chunk: int = 256) -> None:
    """Run the jobs as Ray tasks of a few jobs each, at most ``pool.slots * pool.depth`` in flight, in job order.

    Until the first task is back, ``pool.slots`` tasks of one job each run.

    ``pool.remote`` runs a list of jobs and returns one result for all of
    them, which goes to ``sink(jobs, result)``.  A task's size grows from one
    job to about ``chunk_seconds`` of work (by the time its jobs have taken so
    far; at most ``max_chunk`` and a fair share of what is left, so the last
    tasks end together).  The jobs of a task lost to a system failure
    (:data:`SYSTEM_FAILURES`) go back to the front of the queue, each then run
    alone, up to :data:`ATTEMPTS` runs in all (``on_retry`` hears of each: job,
    the attempt about to start, the error); after that, or for any other Ray
    error, each job is sunk alone as ``lost(job, error)``.  ``tick()`` is
    called at least once a second while tasks run (the runner commits a batch
    there).
    """
    ray = pool.ray
    depth = getattr(pool, "depth", 1)
    queue: deque = deque(jobs)
    alone: set[str] = set()  # retried jobs: one per task, so a job that kills its worker takes no other with it
    inflight: dict = {}  # ref -> (jobs, submitted at)
    attempts: dict[str, int] = {}
    finished, busy = 0, 0.0  # jobs done and the seconds their tasks took

    def take() -> list:
        if queue[0].job_id in alone:
            return [queue.popleft()]
        size = 1 if finished == 0 else round(chunk_seconds * finished / max(busy, 1e-6))
        size = max(1, min(size, max_chunk, -(-len(queue) // (2 * pool.slots))))
        chunk = []
        while queue and len(chunk) < size and queue[0].job_id not in alone:
            chunk.append(queue.popleft())
        return chunk

    try:
        while queue or inflight:
            # Until a first task is back (and tasks know their size), one single-job task per worker.
            while queue and len(inflight) < pool.slots * (depth if finished else 1):
                chunk = take()
                for job in chunk:
                    attempts[job.job_id] = attempts.get(job.job_id, 0) + 1
                inflight[pool.remote.remote(chunk)] = (chunk, time.monotonic())
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=1.0)
            for ref in ready:
                chunk, started = inflight.pop(ref)
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayError as exc:  # the jobs did not finish: Ray says why
                    error = one_line(exc)
                    again = []
                    for job in chunk:
                        n = attempts[job.job_id]
                        if system_failure(ray, exc) and n < ATTEMPTS:
                            if on_retry is not None:
                                on_retry(job, n + 1, error)
                            again.append(job)
                        else:
                            suffix = f" (a system failure, {n} attempts)" if system_failure(ray, exc) else ""
                            sink([job], lost(job, error + suffix))
                    for job in reversed(again):  # next to run, in job order
                        alone.add(job.job_id)
                        queue.appendleft(job)
                    continue
                finished += len(chunk)
                # A task waits behind the others queued on its worker: its own share of the wall time.
                busy += (time.monotonic() - started) / depth
                sink(chunk, result)
            if tick is not None:
                tick()
    finally:
        # Normal exit leaves nothing in flight; on Ctrl-C stop what is running.
        for ref in inflight:
            try:
                ray.cancel(ref, force=True)
            except Exception:
                pass
