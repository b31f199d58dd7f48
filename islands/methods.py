"""The method registry: one entry per method kind a suite can name.

Each :class:`MethodKind` declares, in one place, the keys a suite's
``[methods.NAME]`` table may give for it (:attr:`~MethodKind.fields`), the
structural checks made when the suite is parsed (:attr:`~MethodKind.check`:
nested tables, island lists), how its parameters are made explicit for n
points (:attr:`~MethodKind.resolve`: the dict stored in the runs table is the
dict the job runs) and how a job of it runs (:attr:`~MethodKind.run`).  The
suite parser (:mod:`mintet.islands.suite`) and the job executor
(:mod:`mintet.islands.jobs`) read nothing else about a kind.

Kinds: ``ga`` (the paper's GA), ``islands`` (the GA as an island model),
``memetic`` (memetic islands, the search ``mintet solve`` runs below 500 points), ``baseline``
(rp / op / pulling / delaunay), ``local_search`` (descent with kicks) and
``exact`` (the proven minimum by integer programming).  Adding a kind is one
entry in :data:`KINDS`.

A run returns an :class:`Outcome`: the best tetrahedralization, the runs
fields of its kind and its history rows (island, init, seconds and the
search's statistics per generation).  ``verified`` says whether the run
returns only results that :func:`mintet.reference.verify.verify` accepted (the searches
verify their best themselves); for the others the job verifies, so every
stored result is verified exactly once.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from mintet.errors import InputError
from mintet.ga import GAConfig, evolve, initial_population
from mintet.initializers import BASELINES, baseline
from mintet.rngs import Stream

if TYPE_CHECKING:
    from mintet.problem import Problem

    from .suite import Job

__all__ = ["MethodKind", "Outcome", "KINDS", "KIND_NAMES", "GA_FIELDS", "MEMETIC_ISLANDS", "method_kind",
           "one_baseline"]

GA_FIELDS = tuple(f.name for f in dataclasses.fields(GAConfig))
# The keys of one island of an islands/memetic method.
_ISLAND_FIELDS = ("init", "mutation", "population")
# MemeticConfig's settings a suite may give (init, mutation and target come from the islands).
_MEMETIC_FIELDS = ("population", "generations", "improve", "t_hot", "t_cold", "crossover_rate", "restart",
                   "restart_hot", "patience")
# The default memetic islands: the max-degree pulling is in the first one's initial
# population, so a memetic run never ends worse than that pulling.
MEMETIC_ISLANDS = [{"init": "pulling"}, {"init": "rp"}, {"init": "op"}]
_GA_ISLANDS = [{"init": "rp"}, {"init": "op"}, {"init": "pulling"}]


@dataclass
class Outcome:
    """What a method run gives the job: the best tetrahedralization, its runs fields, its history rows.

    ``history``: one dict per (island, generation): ``island``, ``init``,
    ``seconds`` (that row's duration, or None) and the search's statistics
    (``generation``, ``best``, ``mean``, ...).
    """

    best: Any  # .tet_array(), .internal_edges, .tetrahedra
    fields: dict
    history: list[dict] = field(default_factory=list)


@dataclass(frozen=True)
class MethodKind:
    """One method kind: its suite keys, their checks and resolution for n, and how it runs."""

    name: str
    fields: frozenset[str]
    resolve: Callable[[dict, dict, int, "int | None"], dict]  # (suite [ga], raw params, n, optimum) -> params
    run: Callable[["Job", "Problem"], Outcome]
    check: Callable[[str, dict], None] = lambda where, params: None
    verified: bool = True  # run() returns only results verify() accepted
    doc: str = ""


# ---------------------------------------------------------------------------
# shared pieces
# ---------------------------------------------------------------------------


def _int(where: str, v: Any, minimum: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(f"{where} must be an integer, got {v!r}")
    if minimum is not None and v < minimum:
        raise InputError(f"{where} must be >= {minimum}, got {v}")
    return v


def _unknown(where: str, keys, allowed) -> None:
    extra = sorted(set(keys) - set(allowed))
    if extra:
        raise InputError(f"{where}: unknown key {extra[0]!r}; allowed: {', '.join(sorted(allowed))}")


def _table(where: str, params: dict, key: str, allowed, what: str) -> None:
    if key in params:
        if not isinstance(params[key], dict):
            raise InputError(f"{where}: {key} must be a table of {what}")
        _unknown(f"{where}: {key}", params[key], allowed)


def _check_islands(where: str, params: dict) -> None:
    if "islands" in params:
        isl = params["islands"]
        if not isinstance(isl, list) or not isl or not all(isinstance(s, dict) for s in isl):
            raise InputError(f"{where}: islands must be a non-empty list of tables like {{init = \"rp\"}}")
        for s in isl:
            _unknown(f"{where}: an island", s, _ISLAND_FIELDS)


def _target(p: dict, suite_ga: dict, optimum: int | None) -> int | None:
    """A search's stopping target: its own, else the suite's [ga] one, else the known optimum, else 0."""
    return p.get("target", suite_ga.get("target", optimum if optimum is not None else 0))


def _ga_base(suite_ga: dict, overrides: dict, n: int) -> GAConfig:
    return GAConfig(**{**suite_ga, **overrides}).resolved(n)


def _island_specs(p: dict, default: list[dict]) -> list[dict]:
    return [{"init": s.get("init"), "mutation": s.get("mutation", "random"), "population": s.get("population")}
            for s in p.get("islands", default)]


def _archipelago_common(kind: str, p: dict, islands: list[dict], interval: int, generations: int, target) -> dict:
    out = {"islands": islands, "topology": p.get("topology", "ring"), "interval": p.get("interval", interval),
           "migrants": p.get("migrants", 1), "generations": p.get("generations", generations), "target": target}
    _int(f"{kind}: interval", out["interval"], 1)
    _int(f"{kind}: migrants", out["migrants"], 0)
    _int(f"{kind}: generations", out["generations"], 0)
    return out


def one_baseline(problem: "Problem", method: str, seed: int):
    """One draw of a baseline (RP seeded, x-ordered OP, max-degree pulling) as a compiled chromosome."""
    return baseline(problem, method, seed)


def _search_fields(res, baseline_one: int) -> dict:
    """The runs fields of a search (GA, islands, memetic, local search) result."""
    return dict(best_from="search", best_generation=res.best_generation, generations=res.generations,
                initial_best=res.initial_best, baseline_one=baseline_one, baseline_best=res.initial_best)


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


def _timed_history(history: list[dict], clock: _Clock, init: str) -> list[dict]:
    return [{**r, "island": 0, "init": init, "seconds": clock.at(i)} for i, r in enumerate(history)]


# ---------------------------------------------------------------------------
# ga
# ---------------------------------------------------------------------------


def _resolve_ga(suite_ga: dict, p: dict, n: int, optimum: int | None) -> dict:
    over = dict(p)
    if optimum is not None and "target" not in over and "target" not in suite_ga:
        over["target"] = optimum
    return _ga_base(suite_ga, over, n).to_dict()


def _run_ga(job: "Job", problem: "Problem") -> Outcome:
    cfg = GAConfig(**job.params)
    clock = _Clock()
    res = evolve(problem, cfg, seed=job.method_seed, callback=clock)
    one = one_baseline(problem, cfg.init, job.method_seed).internal_edges
    return Outcome(res.best, _search_fields(res, one), _timed_history(res.history, clock, cfg.init))


# ---------------------------------------------------------------------------
# islands and memetic: one archipelago, two algorithms
# ---------------------------------------------------------------------------


def _resolve_islands(suite_ga: dict, p: dict, n: int, optimum: int | None) -> dict:
    ga_over = dict(p.get("ga", {}))
    target = p.get("target", ga_over.get("target", suite_ga.get("target", optimum if optimum is not None else 0)))
    ga_over["target"] = target
    base = _ga_base(suite_ga, ga_over, n)
    islands = _island_specs(p, _GA_ISLANDS)
    for s in islands:
        GAConfig(init=s["init"], mutation=s["mutation"]).validate()
    out = _archipelago_common("islands", p, islands, 10, base.generations, target)
    # The island GA's own generations/population are the archipelago's
    # business (split of the TOTAL); keep them unresolved.
    out["population"] = _int("islands: population", p.get("population", base.population), 1)
    out["ga"] = GAConfig(**{**suite_ga, **ga_over}).to_dict()
    return out


def _resolve_memetic(suite_ga: dict, p: dict, n: int, optimum: int | None) -> dict:
    from mintet.memetic import MemeticConfig

    islands = _island_specs(p, MEMETIC_ISLANDS)
    mem = MemeticConfig(**p.get("memetic", {}))
    for s in islands:
        dataclasses.replace(mem, init=s["init"]).resolved(n)  # validates
    resolved = mem.resolved(n)
    out = _archipelago_common("memetic", p, islands, 2, resolved.generations, _target(p, suite_ga, optimum))
    out["memetic"] = {k: getattr(resolved, k) for k in _MEMETIC_FIELDS}
    return out


def _archipelago_runner(algorithm: str) -> Callable[["Job", "Problem"], Outcome]:
    def run(job: "Job", problem: "Problem") -> Outcome:
        from .archipelago import ArchipelagoConfig, IslandSpec, run_archipelago

        p = job.params
        specs = tuple(IslandSpec(s["init"], s["mutation"], s["population"]) for s in p["islands"])
        common = dict(islands=specs, topology=p["topology"], interval=p["interval"], migrants=p["migrants"],
                      generations=p["generations"], target=p["target"])
        if algorithm == "memetic":
            from mintet.memetic import MemeticConfig

            cfg = ArchipelagoConfig(**common, algorithm="memetic", memetic=MemeticConfig(**p["memetic"]))
        else:
            cfg = ArchipelagoConfig(**common, population=p["population"], ga=GAConfig(**p["ga"]))
        # In-process inside this job: the suite's parallelism is across jobs.
        res = run_archipelago(problem, cfg, seed=job.method_seed, executor="local")
        history = [{**r, "island": int(r["island"]), "init": r.get("init"), "seconds": r.get("seconds")}
                   for r in res.history]
        inits = sorted({s["init"] for s in p["islands"]})
        one = min(one_baseline(problem, init, job.method_seed).internal_edges for init in inits)
        return Outcome(res.best, _search_fields(res, one), history)

    return run


# ---------------------------------------------------------------------------
# baseline
# ---------------------------------------------------------------------------


def _resolve_baseline(suite_ga: dict, p: dict, n: int, optimum: int | None) -> dict:
    name = p.get("baseline")
    if name not in BASELINES:
        raise InputError(f"unknown baseline {name!r}; choose from: {', '.join(BASELINES)}")
    report = p.get("report", "best")
    if report not in ("best", "one"):
        raise InputError(f"report must be 'best' or 'one', got {report!r}")
    population = p.get("population")
    if population is None:
        population = _ga_base(suite_ga, {}, n).population
    population = _int("baseline: population", population, 1)
    if name == "delaunay":
        population = None  # deterministic: one draw is the whole story
    return {"baseline": name, "report": report, "population": population}


def _population_best(problem: "Problem", init: str, size: int, seed: int):
    # The stream is the one the GA with this seed starts from, so member 0 is
    # the one-draw baseline and the best can only be better.
    members = initial_population(problem, init, size, Stream(np.random.default_rng(seed)))
    return min(members, key=lambda T: T.internal_edges)


def _run_baseline(job: "Job", problem: "Problem") -> Outcome:
    p = job.params
    one = one_baseline(problem, p["baseline"], job.method_seed)
    best = one if p["population"] is None else _population_best(problem, p["baseline"], p["population"], job.method_seed)
    if best.internal_edges > one.internal_edges:  # cannot happen (member 0 is `one`); keep the promise anyway
        best = one
    T, source = (best, "baseline_best") if p["report"] == "best" else (one, "baseline_one")
    fields = dict(best_from=source, best_generation=0, generations=0, initial_best=best.internal_edges,
                  baseline_one=one.internal_edges, baseline_best=best.internal_edges)
    return Outcome(T, fields)


# ---------------------------------------------------------------------------
# local search
# ---------------------------------------------------------------------------


def _resolve_local_search(suite_ga: dict, p: dict, n: int, optimum: int | None) -> dict:
    from mintet.localsearch import ga_flip_budget

    init = p.get("init", "rp")
    GAConfig(init=init).validate()
    flips = p.get("flips", "auto")
    if flips == "auto":
        # The flips one GA run spends: each non-elite child mutates with
        # probability mutation_rate, once per generation.
        flips = ga_flip_budget(GAConfig(**suite_ga), n)
    flips = _int("local_search: flips", flips, 0)
    out = {"init": init, "flips": flips, "target": _target(p, suite_ga, optimum)}
    for key in ("kick", "restart", "block"):
        if key in p:
            out[key] = _int(f"local_search: {key}", p[key], 1)
    return out


def _run_local_search(job: "Job", problem: "Problem") -> Outcome:
    from mintet.localsearch import local_search

    p = dict(job.params)
    flips, init = p.pop("flips"), p.pop("init")
    clock = _Clock()
    res = local_search(problem, flips, init=init, seed=job.method_seed, callback=clock, **p)
    one = one_baseline(problem, init, job.method_seed).internal_edges
    return Outcome(res.best, _search_fields(res, one), _timed_history(res.history, clock, init))


# ---------------------------------------------------------------------------
# exact
# ---------------------------------------------------------------------------


def _resolve_exact(suite_ga: dict, p: dict, n: int, optimum: int | None) -> dict:
    limit = p.get("time_limit", 60)
    # inf is allowed (no limit), as `mintet exact --time-limit inf` allows it.
    if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not limit >= 0:
        raise InputError(f"exact: time_limit must be a number of seconds >= 0, got {limit!r}")
    return dict(p)


def _run_exact(job: "Job", problem: "Problem") -> Outcome:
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
    return Outcome(res.tetrahedralization, fields)


# ---------------------------------------------------------------------------
# the registry
# ---------------------------------------------------------------------------


def _check_ga_table(where: str, params: dict) -> None:
    _table(where, params, "ga", GA_FIELDS, "GAConfig fields")
    _check_islands(where, params)


def _check_memetic(where: str, params: dict) -> None:
    _table(where, params, "memetic", _MEMETIC_FIELDS, "memetic settings")
    _check_islands(where, params)


KINDS: dict[str, MethodKind] = {k.name: k for k in (
    MethodKind("ga", frozenset(GA_FIELDS), _resolve_ga, _run_ga,
               doc="the paper's GA: GAConfig fields (generations 20 n and population 40 / 50 by default)"),
    MethodKind("islands", frozenset(("islands", "topology", "interval", "migrants", "generations", "population", "ga",
                                     "target")),
               _resolve_islands, _archipelago_runner("ga"), _check_ga_table,
               doc="the GA as an island model: islands = [{init, mutation, population}], topology, interval, "
                   "migrants, generations (per island), population (TOTAL), ga = {...}, target"),
    MethodKind("memetic", frozenset(("islands", "topology", "interval", "migrants", "generations", "memetic",
                                     "target")),
               _resolve_memetic, _archipelago_runner("memetic"), _check_memetic,
               doc="memetic islands: islands (default pulling, rp, op), topology, interval (default 2), migrants, "
                   "generations, target, memetic = {population, improve, t_hot, t_cold, crossover_rate, restart, "
                   "restart_hot, patience}"),
    MethodKind("baseline", frozenset(("baseline", "report", "population")), _resolve_baseline, _run_baseline,
               verified=False,
               doc="baseline = rp | op | pulling | delaunay, report = best | one, population (default the GA's)"),
    MethodKind("local_search", frozenset(("init", "flips", "target", "kick", "restart", "block")),
               _resolve_local_search, _run_local_search,
               doc="init, flips (an integer or \"auto\": a GA run's flip budget), target, kick, restart, block"),
    MethodKind("exact", frozenset(("time_limit",)), _resolve_exact, _run_exact,
               doc="the proven minimum by integer programming: time_limit (seconds, default 60)"),
)}
KIND_NAMES = tuple(KINDS)


def method_kind(name: str) -> MethodKind:
    """The registry entry of ``name`` (InputError naming the kinds if there is none)."""
    kind = KINDS.get(name)
    if kind is None:
        raise InputError(f"unknown method kind {name!r}")
    return kind
