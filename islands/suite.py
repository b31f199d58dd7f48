"""Suites: a TOML file naming instances and methods, expanded into jobs with derived seeds.

A suite (built-in name such as ``paper-table``, or a path to a TOML file)::

    name = "my-suite"          # default: the file's stem
    description = "..."
    seed = 2002                # root seed of every derived seed

    [ga]                       # shared GAConfig fields: defaults for ga and islands
    crossover_rate = 0.05      # methods, the baselines' population size and the
    mutation_rate = 0.7        # local-search flip budget

    [[instances]]
    kind = "sphere"            # a mintet.points generator
    n = [10, 20]               # sizes (or k = [...] for bi-umbrella: n = k + 2)
    sets = 10                  # point sets per size: set 0 .. sets-1
    # seed = 7                 # optional root seed for this instance group
    # optimum = 0              # optional known optimum (internal edges): also the
    #                          # methods' stopping target unless they set one

    [methods.ga_rp_random]     # name -> kind + parameters; table order = job order
    kind = "ga"                # ga | islands | memetic | baseline | local_search | exact
    init = "rp"

Kinds and their keys are those of the method registry
(:mod:`mintet.islands.methods`): ``ga`` (GAConfig fields; generations and
population default to the paper's 20 n and 40 for n <= 15, else 50),
``islands`` (the GA as an island model), ``memetic`` (memetic islands),
``baseline`` (rp, op, pulling, delaunay; ``report`` = best | one),
``local_search`` and ``exact`` (the proven minimum, ``time_limit``).
A baseline's one draw is RP with the job's seed, the x-ordered OP, the
max-degree pulling; its ``best`` is the best chromosome of a GA-sized
initial population (``report = "best"``) or that one draw.

Every method also takes ``max_n``: no jobs for larger instances (e.g. the
exact method where it would not finish).

Jobs are ordered instance group, size, set, method; ids are
``<kind>-n<n>-s<set>/<method>``.  Seeds come from :func:`mintet.seeds.derive`
with the keys (instance id) for the points and (instance id, method) for the
method, so a job's result never depends on which other jobs run or where.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from mintet.errors import InputError
from mintet.points import GENERATORS
from mintet.solids import SOLIDS, solid
from mintet.seeds import derive

from .methods import GA_FIELDS, KIND_NAMES, KINDS, _int, _unknown

__all__ = [
    "Suite",
    "Instance",
    "Method",
    "Job",
    "METHOD_KINDS",
    "builtin_suites",
    "load_suite",
    "parse_suite",
    "expand",
    "resolve_params",
    "instance_id",
]

METHOD_KINDS = KIND_NAMES

_TOP_KEYS = {"name", "description", "seed", "ga", "instances", "methods"}
_INSTANCE_KEYS = {"kind", "n", "k", "sets", "seed", "optimum"}
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")


@dataclass(frozen=True)
class Instance:
    """One group of point sets: a generator kind, sizes, number of sets, root seed."""

    kind: str
    sizes: tuple[int, ...]
    sets: int
    seed: int
    optimum: int | None = None


@dataclass(frozen=True)
class Method:
    """A named method: its kind and its raw (unresolved) parameters."""

    name: str
    kind: str
    params: dict


@dataclass
class Suite:
    """A parsed suite: what it is called, where it came from, and what it runs."""

    name: str
    description: str
    seed: int
    ga: dict
    instances: list[Instance]
    methods: list[Method]
    source: str  # "builtin:<name>" or the TOML path
    definition: dict = field(repr=False)  # the parsed TOML, as run
    text: str = field(default="", repr=False)  # the TOML text itself

    def jobs(self) -> list["Job"]:
        """The suite's jobs in order (see :func:`expand`)."""
        return expand(self)[0]


@dataclass
class Job:
    """One (instance, method) pair with everything a worker needs; picklable."""

    index: int
    job_id: str
    suite: str
    instance_id: str
    kind: str
    n: int
    set: int
    optimum: int | None
    method: str
    method_kind: str
    params: dict  # resolved for n (or the raw parameters if they do not resolve)
    points_entropy: list[int]
    seed: str  # the method's derived SeedSequence entropy, as text
    method_seed: int  # the integer seed handed to the method
    error: str | None = None  # set when the parameters do not resolve: the job fails

    def points_seed(self) -> np.random.SeedSequence:
        return np.random.SeedSequence(self.points_entropy)


# ---------------------------------------------------------------------------
# loading and validation
# ---------------------------------------------------------------------------


def builtin_suites() -> list[str]:
    """Names of the built-in suites (the TOML files in islands/suites/)."""
    folder = resources.files("mintet.islands") / "suites"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_suite(name_or_path: str | Path) -> Suite:
    """A built-in suite by name, or a suite TOML file by path (InputError if neither)."""
    text_name = str(name_or_path)
    path = Path(text_name)
    if path.suffix == ".toml" or path.is_file() or "/" in text_name:
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError(f"no such suite file {text_name!r}") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read suite {text_name!r}: {getattr(exc, 'strerror', None) or exc}") from None
        return parse_suite(text, source=text_name, default_name=path.stem)
    names = builtin_suites()
    if text_name not in names:
        raise InputError(f"unknown suite {text_name!r}: not a file; built-in suites: {', '.join(names)}")
    text = (resources.files("mintet.islands") / "suites" / f"{text_name}.toml").read_text(encoding="utf-8")
    return parse_suite(text, source=f"builtin:{text_name}", default_name=text_name)


def parse_suite(text: str, source: str = "<string>", default_name: str = "suite") -> Suite:
    """Parse and validate suite TOML text (structure and names; values are checked per job)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"suite {source!r} is not valid TOML: {exc}") from None
    where = f"suite {source!r}"
    _unknown(where, data, _TOP_KEYS)
    name = data.get("name", default_name)
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise InputError(f"{where}: name must be letters, digits, '-' or '_', got {name!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"{where}: description must be a string")
    seed = _int(f"{where}: seed", data.get("seed", 0), 0)
    ga = data.get("ga", {})
    if not isinstance(ga, dict):
        raise InputError(f"{where}: [ga] must be a table of GAConfig fields")
    _unknown(f"{where}: [ga]", ga, GA_FIELDS)

    raw_instances = data.get("instances")
    if not isinstance(raw_instances, list) or not raw_instances:
        raise InputError(f"{where}: needs at least one [[instances]] table")
    instances = []
    for i, inst in enumerate(raw_instances):
        w = f"{where}: instances[{i}]"
        if not isinstance(inst, dict):
            raise InputError(f"{w} must be a table")
        _unknown(w, inst, _INSTANCE_KEYS)
        kind = inst.get("kind")
        if kind not in GENERATORS and kind not in SOLIDS:
            raise InputError(f"{w}: unknown generator kind {kind!r}; choose from: {', '.join([*GENERATORS, *SOLIDS])}")
        if kind in SOLIDS and not SOLIDS[kind][1] and "n" not in inst:
            inst = {**inst, "n": len(solid(kind))}  # a fixed solid: its size is its own
        if ("n" in inst) == ("k" in inst):
            raise InputError(f"{w}: give exactly one of n = [...] or k = [...] (bi-umbrella rim size)")
        if "k" in inst and kind != "bi-umbrella":
            raise InputError(f"{w}: k = [...] is only for bi-umbrella (n = k + 2); use n = [...]")
        sizes = inst.get("n", inst.get("k"))
        sizes = sizes if isinstance(sizes, list) else [sizes]
        if not sizes:
            raise InputError(f"{w}: no sizes")
        sizes = [_int(f"{w}: size", s, 1) for s in sizes]
        if "k" in inst:
            sizes = [k + 2 for k in sizes]
        sets = _int(f"{w}: sets", inst.get("sets", 1), 1)
        iseed = _int(f"{w}: seed", inst.get("seed", seed), 0)
        optimum = inst.get("optimum")
        if optimum is not None:
            optimum = _int(f"{w}: optimum", optimum, 0)
        instances.append(Instance(kind, tuple(sizes), sets, iseed, optimum))

    raw_methods = data.get("methods")
    if not isinstance(raw_methods, dict) or not raw_methods:
        raise InputError(f"{where}: needs at least one [methods.NAME] table")
    methods = []
    for mname, spec in raw_methods.items():
        w = f"{where}: method {mname!r}"
        if not _NAME_RE.match(mname) or "__" in mname:
            raise InputError(f"{w}: names are letters, digits, '-' or '_' (no '__')")
        if not isinstance(spec, dict):
            raise InputError(f"{w} must be a table")
        kind = spec.get("kind")
        if kind not in KIND_NAMES:
            raise InputError(f"{w}: unknown kind {kind!r}; choose from: {', '.join(KIND_NAMES)}")
        params = {k: v for k, v in spec.items() if k != "kind"}
        _unknown(f"{w} ({kind})", params, KINDS[kind].fields | {"max_n"})
        if "max_n" in params:
            _int(f"{w}: max_n", params["max_n"], 4)
        KINDS[kind].check(w, params)
        methods.append(Method(mname, kind, params))

    return Suite(name, description, seed, dict(ga), instances, methods, source, data, text)


# ---------------------------------------------------------------------------
# expansion
# ---------------------------------------------------------------------------


def resolve_params(suite: Suite, method: Method, n: int, optimum: int | None = None) -> dict:
    """The method's parameters made explicit for n points (JSON-able); InputError if invalid.

    What is stored in the runs table and what the worker runs are the same dict
    (the resolution is the method kind's, :mod:`mintet.islands.methods`).
    """
    p = {k: v for k, v in method.params.items() if k != "max_n"}
    kind = KINDS.get(method.kind)
    if kind is None:
        raise InputError(f"unknown method kind {method.kind!r}")
    try:
        return kind.resolve(suite.ga, p, n, optimum)
    except TypeError as exc:  # e.g. a string where GAConfig compares numbers
        raise InputError(f"bad parameter: {exc}") from None


def instance_id(kind: str, n: int, set_index: int) -> str:
    """The stable id of one point set: ``<kind>-n<n>-s<set>``."""
    return f"{kind}-n{n}-s{set_index}"


def expand(suite: Suite) -> tuple[list[Job], list[str]]:
    """All jobs of the suite in order, and notes on the expansion for the user (the manifest keeps them)."""
    notes: list[str] = []
    methods = suite.methods
    jobs: list[Job] = []
    seen: set[str] = set()
    for inst in suite.instances:
        for n in inst.sizes:
            for s in range(inst.sets):
                iid = instance_id(inst.kind, n, s)
                if iid in seen:
                    raise InputError(f"suite {suite.source!r}: instance {iid} appears twice (same kind and size in two groups)")
                seen.add(iid)
                points_entropy = derive(inst.seed, "points", iid).entropy
                for m in methods:
                    if n > m.params.get("max_n", n):
                        continue
                    ss = derive(inst.seed, iid, m.name)
                    error = None
                    try:
                        params = resolve_params(suite, m, n, inst.optimum)
                    except InputError as exc:
                        params, error = dict(m.params), str(exc)
                    jobs.append(
                        Job(
                            index=len(jobs),
                            job_id=f"{iid}/{m.name}",
                            suite=suite.name,
                            instance_id=iid,
                            kind=inst.kind,
                            n=n,
                            set=s,
                            optimum=inst.optimum,
                            method=m.name,
                            method_kind=m.kind,
                            params=params,
                            points_entropy=list(points_entropy),
                            seed=json.dumps(list(ss.entropy)),
                            # 32 bits: what `mintet solve --seed` and every
                            # method API accept, and derive() keeps intact.
                            method_seed=int(ss.generate_state(1, np.uint32)[0]),
                            error=error,
                        )
                    )
    return jobs, notes
