"""Islands + topology + migration, in synchronous epochs, in-process or on Ray.

An epoch: every island evolves ``interval`` generations (in parallel under
Ray), then each island's ``migrants`` best are collected in island order and
delivered along the topology (:mod:`.topology`, drawn for each epoch):
destinations in island order, each receiving the migrants of its sources in
source order, admitted by the replacement policy (:mod:`.migration`; fair
replacement by default: a migrant only replaces the worst non-elite
chromosome, and only if strictly better).  Migrants accepted at a boundary show as ``migrants_in`` in the
receiver's first row of the next epoch.  The run ends when the per-island
budget is spent or, at the end of an epoch, when any island has reached the
target; an island that reaches it stops at once, the others finish the epoch.

Island i draws from child i of the run's SeedSequence (``spawn_key + (i,)``),
the topology from child k, and every exchange is plain data in a fixed order,
so both executors give the same result, timings aside.

Default interval, 10: an epoch costs one Ray round trip (immigrate, evolve
and emigrate are one call), so 10 generations put several times that round
trip of work against it at n = 30, and far more for larger n, while giving 2n
exchanges in the paper's 20n-generation budget: frequent enough for a good
pulling chromosome to reach every island of a 3-ring within two epochs, rare
enough (m migrants per epoch, never over an elite) that the islands keep some
of the diversity of their different initializers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from mintet import _core
from mintet.chromosome import chromosome
from mintet.errors import InputError
from mintet.ga import GAConfig
from mintet.memetic import MemeticConfig
from mintet.problem import prepare
from mintet.reference.verify import verify

from .island import Island, remote_island
from .migration import FairReplace, SelectBest
from .topology import Topology, sources, topology

__all__ = [
    "IslandSpec",
    "ArchipelagoConfig",
    "ArchipelagoResult",
    "run_archipelago",
    "island_configs",
    "island_seed",
    "EXECUTORS",
    "ALGORITHMS",
]

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class IslandSpec:
    """One island: its initializer, its mutation, and optionally its own population size."""

    init: str
    mutation: str = GAConfig.mutation
    population: int | None = None


ALGORITHMS = ("ga", "memetic")


@dataclass(frozen=True)
class ArchipelagoConfig:
    """The island model's settings.

    ``algorithm`` "ga" (the paper's GA): ``ga`` supplies the rest (its init,
    mutation, population, generations and target are overridden by the fields
    here) and ``population`` is the TOTAL, split over the islands.
    ``algorithm`` "memetic" (:mod:`mintet.memetic`): every island is a full
    population of ``memetic.population`` (or its spec's own), ``generations``
    defaults to the memetic budget, and an island also stops once it has
    converged (``memetic.patience``); the run ends when every island has stopped.
    """

    islands: tuple[IslandSpec, ...] = (IslandSpec("rp"), IslandSpec("op"), IslandSpec("pulling"))
    topology: str | tuple | Topology = "ring"  # a name of topology.TOPOLOGIES, (src, dst) edges, or a Topology
    interval: int = 10  # generations per epoch (see the module docstring)
    migrants: int = 1  # emigrants per island per epoch (the default selection: SelectBest(migrants))
    generations: int | None = None  # per-island budget; None -> the GA's (GAConfig.sized) or the memetic default
    population: int | None = None  # ga: total, split over the islands; None -> one GA run's
    ga: GAConfig = GAConfig()
    target: int | None = 0  # stop once any island's best has at most this many internal edges
    algorithm: str = "ga"
    memetic: MemeticConfig = MemeticConfig()
    selection: SelectBest | None = None  # None: SelectBest(migrants)
    replacement: FairReplace | None = None  # None: FairReplace protecting the GA's elite / the memetic best

    def __post_init__(self):
        # Lists become tuples so the config stays hashable and comparable.
        object.__setattr__(self, "islands", tuple(self.islands))
        if not isinstance(self.topology, (str, Topology)):
            object.__setattr__(self, "topology", tuple(tuple(e) for e in self.topology))
        if not self.islands:
            raise InputError("an archipelago needs at least one island")
        for s in self.islands:
            if not isinstance(s, IslandSpec):
                raise InputError(f"islands must be IslandSpec values, got {s!r}")
        if self.interval < 1:
            raise InputError(f"interval must be at least 1 generation, got {self.interval}")
        if self.migrants < 0:
            raise InputError(f"migrants must be >= 0, got {self.migrants}")
        if self.algorithm not in ALGORITHMS:
            raise InputError(f"unknown island algorithm {self.algorithm!r}; choose from: {', '.join(ALGORITHMS)}")
        topology(self.topology, len(self.islands))  # validates


@dataclass
class ArchipelagoResult:
    """The best tetrahedralization over all islands and how the run got there."""

    best: _core.Tetra
    internal_edges: int
    tetrahedra: int
    best_generation: int  # first generation (of the best island) at which the best was held
    best_island: int
    generations: int  # generations run by the longest-running island
    initial_best: int  # best internal edges over all initial populations
    seconds: float
    history: list[dict] = field(default_factory=list)
    per_island_best: list[int] = field(default_factory=list)
    per_island_tets: list[list[list[int]]] = field(default_factory=list)
    migrants_in: list[int] = field(default_factory=list)  # migrants accepted per island, in total


def island_seed(seed: int | np.random.SeedSequence, i: int) -> np.random.SeedSequence:
    """Island i's SeedSequence: what ``SeedSequence(seed).spawn(k)[i]`` gives, without mutating ``seed``."""
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    return np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, i), pool_size=root.pool_size)


def island_configs(config: ArchipelagoConfig, n: int) -> tuple[list, list[int]]:
    """Each island's resolved GAConfig (or MemeticConfig) for n points, and its op/pulling cycle offset.

    GA: the total population is split as evenly as possible (remainders to the
    first islands); memetic: every island gets the full population.  A spec's
    own population replaces its share.  Islands sharing an initializer
    continue one another's cycle (offset = the sizes before them).
    """
    k = len(config.islands)
    if config.algorithm == "memetic":
        configs, offsets, used = [], [], {}
        for spec in config.islands:
            c = replace(
                config.memetic,
                init=spec.init,
                mutation=spec.mutation,
                population=spec.population if spec.population is not None else config.memetic.population,
                generations=config.generations if config.generations is not None else config.memetic.generations,
                target=config.target,
            ).resolved(n)
            configs.append(c)
            offsets.append(used.get(spec.init, 0))
            used[spec.init] = used.get(spec.init, 0) + c.population
        return configs, offsets
    sizes = replace(config.ga, population=config.population, generations=config.generations).sized(n)
    total, generations = sizes.population, sizes.generations
    base, extra = divmod(total, k)
    configs, offsets, used = [], [], {}
    for i, spec in enumerate(config.islands):
        size = spec.population if spec.population is not None else base + (i < extra)
        if size < 1:
            raise InputError(f"island {i} gets a population of {size}: a total of {total} is too small for {k} islands")
        c = replace(
            config.ga,
            init=spec.init,
            mutation=spec.mutation,
            population=size,
            generations=generations,
            target=config.target,
        )
        configs.append(c.resolved(n))
        offsets.append(used.get(spec.init, 0))
        used[spec.init] = used.get(spec.init, 0) + size
    return configs, offsets


class _Local:
    """The islands as objects in this process."""

    def __init__(self, points, configs, seeds, offsets, policies):
        self.islands = [
            Island(points, c, s, index=i, offset=o, **policies[i])
            for i, (c, s, o) in enumerate(zip(configs, seeds, offsets))
        ]

    def call(self, method: str, args: list[tuple]) -> list:
        return [getattr(isl, method)(*a) for isl, a in zip(self.islands, args)]

    def close(self) -> None:
        self.islands = []


class _Ray:
    """The islands as one Ray actor each; a call runs on all of them in parallel."""

    def __init__(self, points, configs, seeds, offsets, policies, workers=None, address=None):
        from contextlib import ExitStack

        from .executors import ray_session

        # The one way mintet starts Ray: the running one, else a private local Ray (shut down in close()).
        self.session = ExitStack()
        self.ray = ray = self.session.enter_context(ray_session(address, workers=workers or 2))
        self.actors = []
        try:
            cls = remote_island()
            ref = ray.put(points)
            self.actors = [
                cls.remote(ref, c, s, index=i, offset=o, **policies[i])
                for i, (c, s, o) in enumerate(zip(configs, seeds, offsets))
            ]
        except BaseException:
            self.close()
            raise

    def call(self, method: str, args: list[tuple]) -> list:
        return self.ray.get([getattr(a, method).remote(*x) for a, x in zip(self.actors, args)])

    def close(self) -> None:
        for a in self.actors:
            self.ray.kill(a)
        self.actors = []
        self.session.close()


def _policies(config: ArchipelagoConfig, configs: list) -> list[dict]:
    """Each island's selection and replacement policies (the defaults follow its algorithm's elite)."""
    selection = config.selection or SelectBest(config.migrants)
    return [
        dict(selection=selection,
             replacement=config.replacement or FairReplace(1 if isinstance(c, MemeticConfig) else c.elitism))
        for c in configs
    ]


def run_archipelago(
    points,
    config: ArchipelagoConfig = ArchipelagoConfig(),
    seed: int | np.random.SeedSequence = 0,
    executor: str = "local",
    on_generation: Callable[[dict], None] | None = None,
    deadline: float | None = None,
    workers: int | None = None,
    address: str | None = None,
    stop: Callable[[], bool] | None = None,
) -> ArchipelagoResult:
    """Run the island model on ``points`` and return the best tetrahedralization found (verified).

    ``executor``: "local" (in-process) or "ray" (one actor per island; uses the
    running Ray, or starts and afterwards stops a local one with 2 CPUs).
    ``on_generation`` gets every row of ``history``, in its order: generation 0
    of each island, then per epoch island by island.  Everything but timings
    is the same under both executors for the same seed.
    ``deadline`` (a time.monotonic() value) ends the run at the first generation
    after it (every island finishes that generation and emigrates): an anytime
    budget, so the result then depends on speed.  ``stop()``, asked at the
    same points, ends the run the same way once it is true.
    ``workers``: the CPUs of the local Ray started for executor "ray" (default 2);
    ``address``: the Ray cluster to join instead (:func:`mintet.raysession.ray_session`).
    """
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor {executor!r}; choose from: {', '.join(EXECUTORS)}")
    t0 = time.perf_counter()
    problem = prepare(points)
    n, k = problem.n, len(config.islands)
    configs, offsets = island_configs(config, n)
    generations = configs[0].generations
    links = topology(config.topology, k)
    seeds = [island_seed(seed, i) for i in range(k)]
    # The topology's draws (a random one's) come from child k of the run's seed (islands use 0..k-1).
    topology_rng = np.random.default_rng(island_seed(seed, k))
    target = config.target
    history: list[dict] = []
    best_seen = [None] * k

    def record(rows: list[dict]) -> None:
        for row in rows:
            history.append(row)
            i = row["island"]
            if best_seen[i] is None or row["best"] < best_seen[i]:
                best_seen[i] = row["best"]
            if on_generation is not None:
                on_generation(dict(row))

    def reached() -> bool:
        # Islands stop themselves at the target; a row shows when any did.
        return target is not None and any(b <= target for b in best_seen)

    policies = _policies(config, configs)
    if executor == "ray":
        pool = _Ray(problem.points, configs, seeds, offsets, policies, workers, address)
    else:
        pool = _Local(problem.points, configs, seeds, offsets, policies)
    try:
        record(pool.call("initial", [()] * k))
        gen = epoch = 0
        out: list[list] = [[] for _ in range(k)]  # each island's emigrants from the last epoch

        def over() -> bool:
            return (deadline is not None and time.monotonic() >= deadline) or (stop is not None and stop())

        while gen < generations and not reached():
            if over():
                break
            step = min(config.interval, generations - gen)
            inbound = sources(links.edges(epoch, topology_rng), k)
            incoming = [[t for s in inbound[i] for t in out[s]] for i in range(k)]
            if deadline is None and stop is None:
                results = pool.call("epoch", [(incoming[i], step) for i in range(k)])
            else:
                results = _epoch_until(pool, incoming, step, over)
            for rows, _ in results:
                record(rows)
            out = [emigrants for _, emigrants in results]
            gen += step
            epoch += 1
            if not any(rows for rows, _ in results):
                break  # every island has stopped (target, budget or convergence)
        reports = pool.call("report", [()] * k)
    finally:
        pool.close()

    return gather(problem, reports, history, t0)


def _epoch_until(pool, incoming: list, step: int, over: Callable[[], bool]) -> list[tuple[list[dict], list]]:
    """An epoch as ``Island.epoch`` runs it, ``over()`` (the deadline, a stop) asked after every generation.

    The same calls in the same order (immigrate, one generation at a time,
    emigrants), so before the deadline the islands go exactly as in one call;
    a generation, not an epoch of them, is what the budget can overrun.
    """
    k = len(incoming)
    pool.call("immigrate", [(incoming[i],) for i in range(k)])
    rows: list[list[dict]] = [[] for _ in range(k)]
    for _ in range(step):
        got = pool.call("evolve", [(1,)] * k)
        for i in range(k):
            rows[i].extend(got[i])
        if not any(got) or over():
            break
    return list(zip(rows, pool.call("emigrants", [()] * k)))


def gather(problem, reports: list[dict], history: list[dict], t0: float) -> ArchipelagoResult:
    """The run's result from the islands' final reports: every island's best verified, the best island's kept."""
    for r in reports:
        v = verify(problem, np.asarray(r["tets"], dtype=np.int64))
        if not v:
            raise AssertionError(f"island {r['island']} returned an invalid tetrahedralization: {v.reason}")
    top = min(reports, key=lambda r: (r["best"], r["best_generation"], r["island"]))
    best = chromosome(problem, top["tets"])
    return ArchipelagoResult(
        best=best,
        internal_edges=best.internal_edges,
        tetrahedra=best.tetrahedra,
        best_generation=top["best_generation"],
        best_island=top["island"],
        generations=max(r["generation"] for r in reports),
        initial_best=min(row["best"] for row in history if row["generation"] == 0),
        seconds=time.perf_counter() - t0,
        history=history,
        per_island_best=[r["best"] for r in reports],
        per_island_tets=[r["tets"] for r in reports],
        migrants_in=[r["migrants_in"] for r in reports],
    )
