"""``mintet solve``'s one function: the strongest search by default, any method by name, an anytime budget.

:func:`solve` runs one method on one point set and says how good the result
is: the max-degree pulling beside it, and, where the exact solver is cheap
(``prove``), whether the count is proven optimal.

- ``memetic`` (default): memetic islands (:mod:`mintet.memetic`), sharing
  TOTAL_POPULATION members, all started from pullings (island 0 from the
  max-degree one, so the result is never worse than it).
- ``islands``: the paper's GA as an island model (rp, op, pulling islands).
- ``ga``: the paper's genetic algorithm (Chen, Hsieh and Wang), its settings.
- ``local-search``: descent with tabu kicks, the GA's flip budget.

``seconds`` makes the memetic and island searches anytime: they run until
the deadline (checked between generations) instead of stopping on convergence, so
their result then depends on the machine's speed; the memetic anneals then
take at most ANYTIME_STEPS_PER_SECOND steps per second of budget, so that the
initial population and each generation take a small share of it at any n
(on COUNTED_MIN_N points or more up to CHAIN_STEPS_PER_POINT steps a point,
as the measured rate and the members each core anneals allow:
:func:`_anytime_improve`; so on Ray the result depends on the number of workers too).
Where that leaves the population's anneals under MIN_STEPS_PER_POINT steps
per point on a set of at least CHAIN_MIN_N points (:func:`one_chain`: sphere
n = 500 under 9 s, n = 2000 under 36 s, n = 10,000 under 3 minutes at the
rate STEPS_PER_SECOND), ``memetic`` runs one anneal cooling over the whole
budget instead (:func:`mintet.anytime.timed_anneal`, from the max-degree
pulling; ``details["anneal"]`` says so): one long chain beats many short ones there.
Without a budget, on a set of at least COUNTED_MIN_N points, ``memetic`` runs
DEFAULT_ISLANDS counted chains instead (:func:`mintet.anytime.counted_anneal`,
CHAIN_STEPS_PER_POINT steps a point each, chain i seeded [seed, i]) and keeps
the first best: a function of the seed, in-process or spread over Ray workers.
Measured, they matched or beat the memetic islands there, 3.8-7.3 times
faster (results/anytime/counted-chains.md).  Both choices are made only when
the number of islands is left to it (``islands=None``): an explicit count
always runs that many islands.

Before any search, hull vertices of degree 3 are cut off
(:func:`mintet.initializers.ear_tets`): when that leaves no internal edge
(stacked polytopes) the result is the minimum, t = n - 3, returned at once.  ``workers`` > 1 runs the
islands as Ray actors on a private local Ray.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

from mintet import _core
from mintet.anytime import CHAIN_STEPS_PER_POINT, STEPS_PER_SECOND, counted_anneal, timed_anneal, wall_clock
from mintet.chromosome import chromosome
from mintet.errors import InputError
from mintet.ga import GAConfig, Result, evolve, verified
from mintet.initializers import ear_tets, pulling
from mintet.localsearch import ga_flip_budget, local_search
from mintet.memetic import MemeticConfig
from mintet.problem import prepare

from .archipelago import ArchipelagoConfig, IslandSpec, run_archipelago

__all__ = ["solve", "Solved", "METHODS", "PROVE_MAX_N", "COUNTED_MIN_N", "one_chain"]

METHODS = ("memetic", "islands", "ga", "local-search")
# "auto" proves results up to this n, where the exact solver is quick (its times are in results/).
PROVE_MAX_N = 40
_INITS = ("pulling",)  # the islands' initializer: pulling from different apexes (the cycle continues)
# Memetic islands share this many members in all (at least one each): K islands
# then do about the work of one island with K times the population, spread over
# min(K, cores) cores, so more islands never cost more CPU per generation.
TOTAL_POPULATION = 12
# Under a time budget each anneal takes at most this many steps per second of it:
# a tenth or less of the compiled anneal's rate, so 12 initial anneals take about a
# third of the budget and a generation (2 children, 3 restarts) a few percent.
ANYTIME_STEPS_PER_SECOND = 5000
# Below this many annealing steps per point and member (in a third of the budget, at the
# compiled anneal's rate), a time-budgeted memetic search is one anneal instead (mintet.anytime):
# measured at 1 M steps a second, the population beat one chain at n = 500 and 1000 in 30 s, one
# chain beat it at n = 2000 in 30 s (results/anytime/timed-default-twentieth.txt).
MIN_STEPS_PER_POINT = 500
# ... on sets of at least this many points: below, the population's short anneals still win
# (sphere n = 60 ... 200 at 1 and 3 s budgets).
CHAIN_MIN_N = 400
# Without a budget, sets of at least this many points run counted chains, not islands: from
# sphere n = 500 on they matched or beat the islands on every set measured, at n = 400 the
# islands were one edge better on 3 sets of 5 (results/anytime/counted-chains.md).
COUNTED_MIN_N = 500
# Islands when the caller names no number (and counted chains, where they run instead).
DEFAULT_ISLANDS = 3
# A counted chain's pieces: between them Ctrl-C is heard and a new best reported.
COUNTED_PIECES = 20
# The probe anneal that measures this machine's rate for the islands' anneals under a budget
# (about 50 ms at n = 1000).
_PROBE_STEPS = 50_000


@dataclass
class Solved:
    """What :func:`solve` found, and what is known about it."""

    best: _core.Tetra  # or the exact solver's result, when the proof found a better one
    method: str
    seconds: float
    initial_best: int
    pulling: int  # internal edges of the max-degree pulling
    generations: int
    proven: bool | None = None  # None: no proof attempted (a result without internal edges is proven: Euler)
    lower_bound: int | None = None  # tetrahedra, when a proof was attempted or is Euler's n - 3
    details: dict = field(default_factory=dict)


def _archipelago(problem, cfg, seed, executor, watch, deadline, workers, asynchronous, address, stop):
    if asynchronous:
        from .asynchronous import run_async

        return run_async(problem, cfg, seed, on_generation=watch, deadline=deadline, workers=workers, address=address,
                         stop=stop)
    return run_archipelago(problem, cfg, seed, executor=executor, on_generation=watch, deadline=deadline,
                           workers=workers, address=address, stop=stop)


def _euler(out: Solved, n: int) -> None:
    """No internal edge: t = e + n - 3 is the least possible (n - 3), proven by the count alone."""
    out.proven, out.lower_bound = True, n - 3
    out.details["proof"] = "euler"


def _no_internal_edge(problem) -> _core.Tetra | None:
    """The degree-3 cuts' tetrahedralization if it has no internal edge (then t = n - 3, the minimum), verified."""
    from mintet.chromosome import chromosome
    from mintet.reference.verify import verify

    tets = ear_tets(problem)
    if tets is None or len(tets) != problem.n - 3 or not verify(problem, tets):
        return None
    best = chromosome(problem, tets)
    return best if best.internal_edges == 0 else None


def one_chain(n: int, seconds: float) -> bool:
    """Whether a memetic search of n points under a budget of ``seconds`` runs as one anneal (see the module)."""
    return n >= CHAIN_MIN_N and STEPS_PER_SECOND * seconds / 3 < TOTAL_POPULATION * MIN_STEPS_PER_POINT * n


def _chain(problem, seconds: float, submitted: float, seed) -> tuple | None:
    """One timed anneal on a Ray worker, for what is left of ``seconds`` after ``submitted`` (time.time())."""
    left = seconds - (time.time() - submitted)
    if left <= 0:
        return None
    a = timed_anneal(problem, left, seed)
    return a.internal_edges, a.best.tet_array(), a.steps, a.completed


def _counted_chain(problem, steps: int, seed) -> tuple:
    """One counted anneal on a Ray worker (:func:`mintet.anytime.counted_anneal`)."""
    a = counted_anneal(problem, steps, seed, pieces=COUNTED_PIECES)
    return a.internal_edges, a.best.tet_array(), a.steps, a.completed


def _chains(problem, start, seconds, seed, workers, address, deadline, watch, asked=None,
            steps: int | None = None) -> list[tuple]:
    """Independent anneals: (internal edges, best, steps, completed) of each that ran, in chain order
    (best: a chromosome from this process, a tets array from a task).

    Timed (``steps`` None): one per worker, to the deadline.  Counted: DEFAULT_ISLANDS
    chains of ``steps`` steps whatever the workers (chain i seeded [seed, i]), so the
    result is the one the same seed gives in-process.  On a private Ray chain 0 runs
    in this process, from before Ray starts, and the others are Ray tasks; on a
    cluster (an address) all are tasks (timed: one per worker, default the cluster's
    CPUs).  Once ``asked()`` is true, chain 0 ends after its current piece and the
    tasks still running are cancelled (their chains are lost, the others kept).
    """
    import threading

    from mintet.raysession import ray_session

    mine: list = []
    failed: list = []
    stop = threading.Event()
    here = None
    if address is None:
        def run_here() -> None:
            halt = lambda: stop.is_set() or (asked is not None and asked())  # noqa: E731
            heard = lambda t, e: watch({"best": e, "island": 0})  # noqa: E731
            try:
                if steps is None:
                    a = timed_anneal(problem, seconds, seed, start=start, deadline=deadline, stop=halt,
                                     on_improvement=heard)
                else:
                    a = counted_anneal(problem, steps, [seed, 0], start=start, pieces=COUNTED_PIECES, stop=halt,
                                       on_improvement=heard)
                mine.append((a.internal_edges, a.best, a.steps, a.completed))
            except BaseException as exc:  # raised in the caller's thread, after the join
                failed.append(exc)

        here = threading.Thread(target=run_here, name="mintet-chain-0", daemon=True)
        here.start()
    found: list = []
    try:
        with ray_session(address, workers) as ray:
            first = 1 if here is not None else 0
            if steps is None:
                k = workers if workers > 1 or address is None else int(ray.cluster_resources().get("CPU", 1))
                task = ray.remote(num_cpus=1, max_retries=0)(_chain)
                left = deadline - time.monotonic()
                calls = [(problem, left, time.time(), [seed, i]) for i in range(first, k)]
            else:
                task = ray.remote(num_cpus=1, max_retries=0)(_counted_chain)
                calls = [(problem, steps, [seed, i]) for i in range(first, DEFAULT_ISLANDS)]
            refs = [] if asked is not None and asked() else [task.remote(*args) for args in calls]
            pending = list(refs)
            while pending and not (asked is not None and asked()):
                _, pending = ray.wait(pending, num_returns=len(pending), timeout=0.2)
            for ref in pending:
                ray.cancel(ref, force=True)
            ran = [(i, r) for i, r in enumerate(refs, start=first) if r not in pending]
            found = [c for c in ray.get([r for _, r in ran]) if c is not None]
            if steps is not None:  # (a timed task's chain reports nothing: it ran to the deadline anyway)
                for (i, _), c in zip(ran, found):
                    watch({"best": c[0], "island": i})
    except BaseException:
        stop.set()  # Ctrl-C or a failed Ray: chain 0 ends after its current piece
        raise
    finally:
        if here is not None:
            here.join()
    if failed:
        raise failed[0]
    return mine + found


def _anytime_improve(problem, mem: MemeticConfig, seconds: float, per_core: int = TOTAL_POPULATION) -> int:
    """Annealing steps per child of memetic islands under a budget of ``seconds``.

    At most ANYTIME_STEPS_PER_SECOND a second of budget, so that the initial population and a
    generation take a small share of it at any n.  On COUNTED_MIN_N points or more, where an
    anneal needs about CHAIN_STEPS_PER_POINT steps a point to end where a long one would
    (results/anytime/counted-chains.md), the anneals may be longer, up to that length: as long
    as the ``per_core`` initial members that one core anneals one after the other fit in a
    third of the budget, at the rate a short probe anneal measures on this machine.
    """
    n = problem.n
    short = min(mem.resolved(n).improve, max(1000, int(ANYTIME_STEPS_PER_SECOND * seconds)))
    if n < COUNTED_MIN_N:
        return short
    start = pulling(problem)
    t = time.perf_counter()
    probe = counted_anneal(problem, _PROBE_STEPS, 0, start=start)
    rate = probe.steps / max(time.perf_counter() - t, 1e-6)
    return max(short, min(CHAIN_STEPS_PER_POINT * n, int(rate * seconds / (3 * per_core))))


def _members_per_core(population: int, islands: int, workers: int, executor: str) -> int:
    """How many initial members one core anneals one after the other: in-process all of them; on Ray
    the islands are spread over ``workers`` cores (a joined cluster may have more: this is the bound)."""
    return population * (islands if executor == "local" else -(-islands // workers))


def _specs(k: int, mutation: str) -> tuple[IslandSpec, ...]:
    if k < 1:
        raise InputError(f"islands must be at least 1, got {k}")
    return tuple(IslandSpec(_INITS[i % len(_INITS)], mutation) for i in range(k))


def solve(
    points,
    method: str = "memetic",
    seed: int = 0,
    seconds: float | None = None,
    islands: int | None = None,
    workers: int = 1,
    ga: GAConfig = GAConfig(),
    prove: str = "auto",
    on_improvement: Callable[[float, int, int], None] | None = None,
    memetic: MemeticConfig | None = None,
    bound=None,
    asynchronous: bool = False,
    address: str | None = None,
    stop: Callable[[], bool] | None = None,
) -> Solved:
    """Run ``method`` on ``points``; the result is verified, compared with pulling and, if cheap, proven.

    ``islands``: how many islands (memetic, islands); None: DEFAULT_ISLANDS,
    or one anneal where the module says (an explicit count keeps the islands).
    ``ga`` carries the paper GA's settings (init, mutation, population,
    generations, rates) for "ga" and "islands", and the mutation style for
    the islands' specs.  ``prove``: "auto" (n <= PROVE_MAX_N), "yes", "no".
    ``on_improvement(seconds, internal_edges, island)`` sees each new best.
    ``memetic`` overrides the memetic islands' settings (default: MemeticConfig()).
    ``asynchronous``: memetic and islands run as the asynchronous archipelago
    on Ray (:mod:`mintet.islands.asynchronous`: no barrier between islands, so
    the same seed does not give the same result; the result is still verified).
    ``address``: run the islands on the Ray cluster there (HOST:PORT, "auto";
    as :func:`mintet.raysession.ray_session`: without it, $RAY_ADDRESS or a
    private local Ray when ``workers`` > 1).
    ``bound``: a :class:`mintet.exact.bound.Bounder` started beside the search;
    its report (lower bound, gap) lands in ``details["bound"]``.
    ``stop``: asked between anneal pieces and generations of memetic and
    islands; once it is true the search ends as at a deadline, with its best
    so far (verified), no proof is started, and ``details["interrupted"]`` is
    True (``mintet solve`` sets it on the first Ctrl-C).
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose from: {', '.join(METHODS)}")
    if prove not in ("auto", "yes", "no"):
        raise InputError(f"prove must be auto, yes or no, got {prove!r}")
    if workers < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    if address is not None and method not in ("memetic", "islands"):
        raise InputError(f"a Ray address runs the island methods (memetic, islands) on a cluster, not {method}")
    if asynchronous and method not in ("memetic", "islands"):
        raise InputError(f"the asynchronous archipelago runs the island methods (memetic, islands), not {method}")
    # The single-population methods would ignore these silently: a user asking for them meant another method.
    if seconds is not None and method not in ("memetic", "islands"):
        raise InputError(f"a time budget is for the anytime methods (memetic, islands); {method} runs to its own end")
    if islands is not None and method not in ("memetic", "islands"):
        raise InputError(f"a number of islands is for the island methods (memetic, islands), not {method}")
    if workers > 1 and method not in ("memetic", "islands"):
        raise InputError(f"several workers run the island methods (memetic, islands), not {method}")
    if islands is not None and islands < 1:
        raise InputError(f"islands must be at least 1, got {islands}")
    if seconds is not None and not (seconds > 0 and math.isfinite(seconds)):
        raise InputError(f"the time budget must be a positive, finite number of seconds, got {seconds}")
    if seed < 0:  # numpy's SeedSequence refuses it, deep inside a search, with a ValueError
        raise InputError(f"seed must be a non-negative integer, got {seed}")
    problem = prepare(points)
    n = problem.n
    t0 = time.perf_counter()
    deadline = None if seconds is None else time.monotonic() + seconds
    best_seen = [None]

    def watch(row: dict) -> None:
        if best_seen[0] is None or row["best"] < best_seen[0]:
            best_seen[0] = row["best"]
            if on_improvement is not None:
                on_improvement(time.perf_counter() - t0, row["best"], int(row.get("island", 0)))

    executor = "ray" if workers > 1 or address is not None else "local"
    details: dict = {}
    proved = False  # the bound beside the search reached its best: nothing left to find

    def asked() -> bool:
        nonlocal proved
        if stop is not None and stop():
            return True
        if bound is not None and best_seen[0] is not None and bound.proves(best_seen[0] + n - 3):
            proved = True
        return proved

    halt = asked if stop is not None or bound is not None else None
    ears = _no_internal_edge(problem)
    if ears is not None:  # no internal edge: the minimum, nothing to search (nor to prove: t = n - 3 always)
        out = Solved(best=ears, method=method, seconds=time.perf_counter() - t0, initial_best=0,
                     pulling=pulling(problem).internal_edges, generations=0, details={"ears": True})
        _euler(out, n)
        if bound is not None:
            bound.stop()  # nothing to prove: its bound so far, now, not at the budget's end
            out.details["bound"] = bound.finish(out.best)
        return out
    default = method == "memetic" and memetic is None and islands is None and not asynchronous
    chain = default and (one_chain(n, seconds) if seconds is not None else n >= COUNTED_MIN_N)
    steps = None if seconds is not None else CHAIN_STEPS_PER_POINT * n  # counted chains, without a budget
    islands = DEFAULT_ISLANDS if islands is None else islands
    if chain:
        start = pulling(problem)  # every chain's start (the tasks pull it again, from the same problem)
        if workers == 1 and address is None:
            heard = lambda t, e, i=0: watch({"best": e, "island": i})  # noqa: E731
            if steps is None:
                a = timed_anneal(problem, seconds, seed, start=start, deadline=deadline, stop=halt,
                                 on_improvement=heard)
                runs = [a]
            else:  # the chains a Ray run spreads over its workers, one after the other
                runs = []
                for i in range(DEFAULT_ISLANDS):
                    if runs and halt is not None and halt():
                        break
                    runs.append(counted_anneal(problem, steps, [seed, i], start=start, pieces=COUNTED_PIECES,
                                               stop=halt, on_improvement=lambda t, e, i=i: heard(t, e, i)))
            chains = [(a.internal_edges, a.best, a.steps, a.completed) for a in runs]
        else:
            chains = _chains(problem, start, seconds, seed, workers, address, deadline, watch, halt, steps)
        # (No chain at all: joining the cluster took the whole budget; the max-degree pulling stands.)
        # The first of the best in chain order: the same chain wins in-process and on any number of workers.
        e, best, _, completed = min(chains, key=lambda c: c[0]) if chains else (None, start, 0, False)
        best = verified(problem, best if isinstance(best, _core.Tetra) else chromosome(problem, best),
                        "the anneal")  # (a Ray task's are tets)
        e = best.internal_edges
        r = Result(best=best, internal_edges=e, tetrahedra=best.tetrahedra, best_generation=0, generations=0,
                   initial_best=start.internal_edges, initial_distinct=1,
                   seconds=time.perf_counter() - t0, config=None)
        details.update(anneal=dict(steps=int(sum(c[2] for c in chains)), completed=bool(completed),
                                   chains=len(chains), per_chain_best=[int(c[0]) for c in chains],
                                   timed=seconds is not None))
    elif method == "memetic":
        mem = replace(memetic or MemeticConfig(population=max(1, TOTAL_POPULATION // islands)), mutation=ga.mutation)
        if seconds is not None:  # anytime: run to the deadline, restarting instead of stopping
            per_core = _members_per_core(mem.population, islands, workers, executor)
            improve = mem.improve if mem.improve is not None else _anytime_improve(problem, mem, seconds, per_core)
            # The wall clock's deadline stops the anneals too: a generation of long ones (a restart
            # anneals every member) would otherwise overrun the budget by seconds.
            mem = replace(mem, generations=10**9, patience=10**9, improve=improve, deadline=wall_clock(deadline))
        cfg = ArchipelagoConfig(islands=_specs(islands, ga.mutation), topology="ring", interval=2, migrants=1,
                                generations=mem.generations, target=0, algorithm="memetic", memetic=mem)
        r = _archipelago(problem, cfg, seed, executor, watch, deadline, workers, asynchronous, address, halt)
        details.update(islands=islands, per_island_best=r.per_island_best, best_island=r.best_island)
    elif method == "islands":
        gens = ga.resolved(n).generations if seconds is None else 10**9
        cfg = ArchipelagoConfig(islands=_specs(islands, ga.mutation), generations=gens,
                                population=ga.population, ga=ga, target=ga.target)
        r = _archipelago(problem, cfg, seed, executor, watch, deadline, workers, asynchronous, address, halt)
        details.update(islands=islands, per_island_best=r.per_island_best, best_island=r.best_island)
    elif method == "ga":
        r = evolve(problem, ga, seed, callback=watch)
        details.update(config=r.config.to_dict())
    else:
        r = local_search(problem, ga_flip_budget(ga, n), init=ga.init, seed=seed, callback=watch)
    best = r.best
    stopped = stop is not None and method in ("memetic", "islands") and bool(stop())
    if stopped:
        details["interrupted"] = True
    elif proved:
        details["stopped_by_bound"] = True
    out = Solved(best=best, method=method, seconds=time.perf_counter() - t0, initial_best=r.initial_best,
                 pulling=pulling(problem).internal_edges, generations=r.generations, details=details)
    if best.internal_edges == 0:
        _euler(out, n)
    elif not stopped and (prove == "yes" or (prove == "auto" and n <= PROVE_MAX_N)):
        from mintet.exact import solve_exact

        t1 = time.perf_counter()
        ex = solve_exact(problem, time_limit=60, seed_tets=best.tet_array())
        out.details["prove_seconds"] = time.perf_counter() - t1
        out.lower_bound = int(ex.lower_bound)
        if ex.tetrahedra < best.tetrahedra:  # the proof found better: report the better one
            out.best = ex.tetrahedralization
        out.proven = out.lower_bound >= out.best.tetrahedra
    if bound is not None:  # the anytime LP bound that ran beside the search (mintet.exact.bound)
        if stopped or proved or out.proven:
            bound.stop()  # its bound so far, now (it would run to the budget's end)
        out.details["bound"] = report = bound.finish(out.best)
        if bound.tets is not None and len(bound.tets) < out.best.tetrahedra:  # its incumbent beat the search
            out.details.update(best_from="bound", search_tetrahedra=int(out.best.tetrahedra))
            out.best = verified(problem, chromosome(problem, bound.tets), "the bound's incumbent")
        if out.proven is None and report["lower_bound"] >= out.best.tetrahedra:  # exact: the certificate's
            out.proven, out.lower_bound = True, report["lower_bound"]
            out.details["proof"] = "bound"
    return out
