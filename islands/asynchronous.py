"""The asynchronous archipelago: islands that evolve without waiting for one another.

In the synchronous archipelago (:mod:`.archipelago`) every epoch ends at a
barrier, so each island waits for the slowest and a run is reproducible.
Here, as in pagmo's islands, each island is a Ray actor that runs its own
loop until the deadline: take the migrants waiting in its inbox, evolve
``interval`` generations, post its emigrants to the inboxes of its
destinations.  The inboxes live in one small actor, the :class:`MigrantBoard`
(pagmo's migrant database): it keeps the latest emigrants of each island and
hands every island those of its sources that it has not seen yet, so a slow
island never receives a backlog and a fast one never blocks.  On a private
Ray, island 0 is not an actor but a thread of the driver
(:class:`_DriverIsland`), started before Ray: the seconds Ray takes to start
are its first generations, and the driver's core is not left idle.

What this gives up, honestly: **the same seed does not give the same
result.** Each island's random stream is still seeded from the run's seed,
but which migrants arrive before which generation depends on timing, so two
runs differ as soon as a migrant is accepted.  Every result is still
verified (the best of every island passes ``verify`` before it is
reported), and the result has the same shape as the synchronous one.  The
stop conditions are the deadline (wall clock, checked between chunks of
``interval`` generations), the per-island generation budget, convergence of
a memetic island, or any island reaching the target (posted on the board).
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np

from mintet.anytime import wall_clock
from mintet.problem import prepare

from .archipelago import ArchipelagoConfig, ArchipelagoResult, _policies, gather, island_configs, island_seed
from .island import Island
from .topology import sources, topology

__all__ = ["MigrantBoard", "run_async"]

TetList = list[list[int]]


class MigrantBoard:
    """The islands' inboxes: the latest emigrants of each island, a version each, rows, and a stop flag.

    >>> b = MigrantBoard(2)
    >>> b.post(0, [[[0, 1, 2, 3]]], [{"island": 0, "best": 1}], False)
    >>> b.take(1, [0])
    ([[[0, 1, 2, 3]]], False)
    >>> b.take(1, [0])  # already delivered
    ([], False)
    >>> b.rows()
    [{'island': 0, 'best': 1}]
    """

    def __init__(self, k: int):
        self.latest: list[list] = [[] for _ in range(k)]
        self.version = [0] * k
        self.seen = [[0] * k for _ in range(k)]  # seen[dst][src]: the version of src that dst last took
        self.pending: list[dict] = []
        self.stopped = False

    def post(self, src: int, emigrants: list[TetList], rows: list[dict], reached: bool) -> None:
        """Island ``src`` posts its emigrants and its new statistics rows; ``reached``: it hit the target."""
        self.latest[src] = emigrants
        self.version[src] += 1
        self.pending.extend(rows)
        self.stopped = self.stopped or reached

    def take(self, dst: int, srcs: list[int]) -> tuple[list[TetList], bool]:
        """The emigrants of ``srcs`` that ``dst`` has not taken yet (in source order), and the stop flag."""
        out: list[TetList] = []
        for s in srcs:
            if self.version[s] > self.seen[dst][s]:
                self.seen[dst][s] = self.version[s]
                out.extend(self.latest[s])
        return out, self.stopped

    def stop(self) -> None:
        """Every island stops at its next take (the driver was asked to stop)."""
        self.stopped = True

    def rows(self) -> list[dict]:
        """The statistics rows posted since the last call (for progress and the history)."""
        out, self.pending = self.pending, []
        return out


def _loop(isl: Island, i: int, post: Callable, take: Callable, links, topo_rng, k: int, interval: int,
          generations: int, target: int | None, wall_deadline: float | None, halt: Callable[[], bool]) -> dict:
    """One island's own loop: take migrants, evolve ``interval`` generations, post emigrants; its report."""
    post(i, [], [isl.initial()], False)
    gen = epoch = 0
    while gen < generations and not halt():
        if wall_deadline is not None and time.time() >= wall_deadline:
            break
        srcs = sources(links.edges(epoch, topo_rng), k)[i]
        migrants, stopped = take(i, list(srcs))
        if stopped:
            break
        isl.immigrate(migrants)
        rows = isl.evolve(min(interval, generations - gen))
        reached = target is not None and isl.best()[0] <= target
        post(i, isl.emigrants(), rows, reached)
        if not rows or reached:
            break  # stopped itself: target, budget or convergence
        gen += len(rows)
        epoch += 1
    return isl.report()


class _Runner:
    """One island and its own loop (a Ray actor)."""

    def __init__(self, points, config, seed, index: int, offset: int, policies: dict, topo_seed):
        self.island = Island(points, config, seed, index=index, offset=offset, **policies)
        self.index = index
        self.topo_rng = np.random.default_rng(topo_seed)

    def run(self, board, links, k: int, interval: int, generations: int, target: int | None,
            wall_deadline: float | None) -> dict:
        import ray

        return _loop(self.island, self.index, lambda *a: board.post.remote(*a),
                     lambda *a: ray.get(board.take.remote(*a)), links, self.topo_rng, k, interval, generations,
                     target, wall_deadline, lambda: False)


class _DriverIsland:
    """Island 0 in a thread of the driver, from the first second.

    A private Ray takes seconds to start; this island evolves meanwhile (the
    compiled searches release the GIL, so ``ray.init`` goes on beside it).
    Its rows go straight to ``record`` (the run's history, as they happen);
    until :meth:`connect` hands it the board it migrates with nobody: its
    latest emigrants wait, and it takes nothing.
    Used as ray_session's ``meanwhile``: entering starts it (so only a
    private Ray gets one; on a cluster every island is an actor).
    """

    def __init__(self, runner_args: tuple, loop_args: tuple, record: Callable[[list], None]):
        """``runner_args``: :class:`_Runner`'s (built in the thread: an island's first population takes
        time); ``loop_args``: :func:`_loop`'s (links, k, interval, generations, target, wall_deadline);
        ``record(rows)``: where its rows go (thread-safe)."""
        self.runner_args, self.loop_args, self.record = runner_args, loop_args, record
        self.lock = threading.Lock()
        self.board = None
        self.waiting: tuple = ([], False)  # emigrants, reached: what it posted before the board existed
        self.halted = False
        self.report: dict | None = None
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, name="mintet-driver-island", daemon=True)

    def __enter__(self) -> "_DriverIsland":
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        pass  # it runs on beside the Ray islands

    @property
    def started(self) -> bool:
        return self.thread.ident is not None

    def connect(self, board) -> None:
        with self.lock:
            emigrants, reached = self.waiting
            board.post.remote(0, emigrants, [], reached)
            self.board = board

    def halt(self) -> None:
        self.halted = True

    def join(self) -> dict:
        self.thread.join()
        if self.error is not None:
            raise self.error
        return self.report

    def _post(self, i, emigrants, rows, reached) -> None:
        self.record(rows)
        with self.lock:
            if self.board is not None:
                self.board.post.remote(i, emigrants, [], reached)
            else:
                self.waiting = (emigrants, self.waiting[1] or reached)

    def _take(self, i, srcs):
        import ray

        with self.lock:
            board = self.board
        return ([], False) if board is None else ray.get(board.take.remote(i, srcs))

    def _run(self) -> None:
        try:
            r = _Runner(*self.runner_args)
            links, *rest = self.loop_args
            self.report = _loop(r.island, r.index, self._post, self._take, links, r.topo_rng, *rest,
                                lambda: self.halted)
        except BaseException as exc:  # re-raised by join() in the main thread
            self.error = exc


def run_async(
    points,
    config: ArchipelagoConfig = ArchipelagoConfig(),
    seed: int | np.random.SeedSequence = 0,
    on_generation: Callable[[dict], None] | None = None,
    deadline: float | None = None,
    workers: int | None = None,
    address: str | None = None,
    driver_island: bool | None = None,
    stop: Callable[[], bool] | None = None,
) -> ArchipelagoResult:
    """The island model with asynchronous migration on Ray; same arguments and result as ``run_archipelago``.

    Not reproducible (see the module docstring); every island's best is
    verified.  ``deadline`` is a time.monotonic() value; ``workers`` and
    ``address`` choose the Ray as :func:`mintet.raysession.ray_session` does.
    ``driver_island``: island 0 runs in a thread of this process from the
    start (:class:`_DriverIsland`) and the others as actors; None (default):
    exactly when a private Ray is started (so the driver's CPU does the work
    the start would leave idle; a cluster's driver computes nothing).
    ``stop()``, asked every half second, stops every island at its next
    migration once it is true (as the target does).
    """
    from .executors import ray_session

    t0 = time.perf_counter()
    problem = prepare(points)
    k = len(config.islands)
    configs, offsets = island_configs(config, problem.n)
    links = topology(config.topology, k)
    policies = _policies(config, configs)
    wall = None if deadline is None else wall_clock(deadline)
    history: list[dict] = []

    recording = threading.Lock()  # the driver island records from its thread

    def record(rows: list[dict]) -> None:
        with recording:
            for row in rows:
                history.append(row)
                if on_generation is not None:
                    on_generation(dict(row))

    def runner_args(i: int) -> tuple:
        return (problem.points, configs[i], island_seed(seed, i), i, offsets[i], policies[i],
                island_seed(seed, k + 1 + i))

    def loop_args(i: int) -> tuple:
        return links, k, config.interval, configs[i].generations, config.target, wall

    lead = None if driver_island is False else _DriverIsland(runner_args(0), loop_args(0), record)
    try:
        with ray_session(address, workers, meanwhile=lead) as ray:  # a private start starts the lead
            if lead is not None and not lead.started:
                if driver_island:
                    lead.__enter__()
                else:
                    lead = None  # joined a running Ray: every island is an actor
            board = ray.remote(MigrantBoard).options(num_cpus=0).remote(k)
            cls = ray.remote(_Runner)
            first = 0 if lead is None else 1
            actors = [cls.remote(*runner_args(i)) for i in range(first, k)]
            try:
                if lead is not None:
                    lead.connect(board)
                runs = [a.run.remote(board, *loop_args(i)) for i, a in zip(range(first, k), actors)]
                pending = list(runs)
                asked = False
                while pending or (lead is not None and lead.thread.is_alive()):
                    if not asked and stop is not None and stop():
                        asked = True
                        board.stop.remote()
                        if lead is not None:
                            lead.halt()
                    if pending:
                        _, pending = ray.wait(pending, num_returns=len(pending), timeout=0.5)
                    else:
                        lead.thread.join(0.5)
                    record(ray.get(board.rows.remote()))
                reports = ([lead.join()] if lead is not None else []) + ray.get(runs)
                record(ray.get(board.rows.remote()))
            finally:
                for a in [*actors, board]:
                    ray.kill(a)
    finally:
        if lead is not None:
            lead.halt()  # also when Ray failed to start or on Ctrl-C: it stops after its current generations

    return gather(problem, reports, history, t0)
