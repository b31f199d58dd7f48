"""The asynchronous archipelago: islands that evolve without waiting for one another.

In the synchronous archipelago (:mod:`.archipelago`) every epoch ends at a
barrier, so each island waits for the slowest and a run is reproducible.
Here, as in pagmo's islands, each island is a Ray actor that runs its own
loop until the deadline: take the migrants waiting in its inbox, evolve
``interval`` generations, post its emigrants to the inboxes of its
destinations.  The inboxes live in one small actor, the :class:`MigrantBoard`
(pagmo's migrant database): it keeps the latest emigrants of each island and
hands every island those of its sources that it has not seen yet, so a slow
island never receives a backlog and a fast one never blocks.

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

import time
from typing import Callable

import numpy as np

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

    def rows(self) -> list[dict]:
        """The statistics rows posted since the last call (for progress and the history)."""
        out, self.pending = self.pending, []
        return out


class _Runner:
    """One island and its own loop (a Ray actor)."""

    def __init__(self, points, config, seed, index: int, offset: int, policies: dict, topo_seed):
        self.island = Island(points, config, seed, index=index, offset=offset, **policies)
        self.index = index
        self.topo_rng = np.random.default_rng(topo_seed)

    def run(self, board, links, k: int, interval: int, generations: int, target: int | None,
            wall_deadline: float | None) -> dict:
        import ray

        isl, i = self.island, self.index
        board.post.remote(i, [], [isl.initial()], False)
        gen = epoch = 0
        while gen < generations:
            if wall_deadline is not None and time.time() >= wall_deadline:
                break
            srcs = sources(links.edges(epoch, self.topo_rng), k)[i]
            migrants, stopped = ray.get(board.take.remote(i, list(srcs)))
            if stopped:
                break
            isl.immigrate(migrants)
            rows = isl.evolve(min(interval, generations - gen))
            reached = target is not None and isl.best()[0] <= target
            board.post.remote(i, isl.emigrants(), rows, reached)
            if not rows or reached:
                break  # stopped itself: target, budget or convergence
            gen += len(rows)
            epoch += 1
        return isl.report()


def run_async(
    points,
    config: ArchipelagoConfig = ArchipelagoConfig(),
    seed: int | np.random.SeedSequence = 0,
    on_generation: Callable[[dict], None] | None = None,
    deadline: float | None = None,
    workers: int | None = None,
    address: str | None = None,
) -> ArchipelagoResult:
    """The island model with asynchronous migration on Ray; same arguments and result as ``run_archipelago``.

    Not reproducible (see the module docstring); every island's best is
    verified.  ``deadline`` is a time.monotonic() value; ``workers`` and
    ``address`` choose the Ray as :func:`mintet.raysession.ray_session` does.
    """
    from .executors import ray_session

    t0 = time.perf_counter()
    problem = prepare(points)
    k = len(config.islands)
    configs, offsets = island_configs(config, problem.n)
    links = topology(config.topology, k)
    policies = _policies(config, configs)
    wall = None if deadline is None else time.time() + (deadline - time.monotonic())
    history: list[dict] = []

    def record(rows: list[dict]) -> None:
        for row in rows:
            history.append(row)
            if on_generation is not None:
                on_generation(dict(row))

    with ray_session(address, workers) as ray:
        board = ray.remote(MigrantBoard).options(num_cpus=0).remote(k)
        cls = ray.remote(_Runner)
        actors = [cls.remote(problem.points, c, island_seed(seed, i), i, offsets[i], policies[i],
                             island_seed(seed, k + 1 + i))
                  for i, c in enumerate(configs)]
        try:
            runs = [a.run.remote(board, links, k, config.interval, c.generations, config.target, wall)
                    for a, c in zip(actors, configs)]
            pending = list(runs)
            while pending:
                _, pending = ray.wait(pending, num_returns=len(pending), timeout=0.5)
                record(ray.get(board.rows.remote()))
            reports = ray.get(runs)
            record(ray.get(board.rows.remote()))
        finally:
            for a in [*actors, board]:
                ray.kill(a)

    return gather(problem, reports, history, t0)
