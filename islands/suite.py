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

    [[instances]]              # or point sets read from files:
    files = "pieces/*.stl"     # a path, a glob or a list of them, relative to the suite file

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

A file instance (kind ``file``) is read with :func:`mintet.points.read_points`
when the suite is expanded; its id is its path relative to the suite file
(``pieces/a.stl``, jobs ``pieces/a.stl/<method>``), its n its number of
points, and the job carries the points themselves (workers on other machines
need not see the file).  A file that does not read is a failed job with the
reader's one-line reason; points not in convex position fail their jobs with
the point named.  Suites take a file's points as they are -- there is no
``--hull`` for suites: a run stores and re-verifies exactly the points of each
file, and quietly dropping some would tabulate another polyhedron than the
file's -- so write the hull's corners of a piece before naming it in a suite.
The manifest keeps each file's SHA-256, and resume refuses a file that changed.
"""

from __future__ import annotations

import glob
import hashlib
import json
import re
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from mintet.errors import InputError
from mintet.points import GENERATORS, MAX_GENERATED, read_points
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
_INSTANCE_KEYS = {"kind", "n", "k", "sets", "seed", "optimum", "files"}
FILE_KIND = "file"  # the kind of an instance read from a file
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")


@dataclass(frozen=True)
class Instance:
    """One group of point sets: a generator kind, sizes, number of sets, root seed; or (kind "file")
    the files it names, as (instance id, path) in order."""

    kind: str
    sizes: tuple[int, ...]
    sets: int
    seed: int
    optimum: int | None = None
    files: tuple[tuple[str, str], ...] = ()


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
    """One (instance, method) pair with everything a worker needs; picklable.

    Its seeds are derived on first use (in the worker, not while a suite of
    10^5 jobs is expanded): ``points_entropy`` from (root, "points", instance
    id), ``seed`` and ``method_seed`` from (root, instance id, method).
    """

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
    params: dict  # resolved for n (or the raw parameters if they do not resolve); shared, never mutated
    root: int  # the instance group's root seed
    error: str | None = None  # set when the parameters do not resolve (or the file does not read): the job fails
    points: np.ndarray | None = None  # a file instance's points (None: generated from the seed)
    digest: str | None = None  # a file instance's SHA-256 (of the file's bytes)

    @cached_property
    def points_entropy(self) -> list[int]:
        return list(derive(self.root, "points", self.instance_id).entropy)

    @cached_property
    def _method_seq(self) -> np.random.SeedSequence:
        return derive(self.root, self.instance_id, self.method)

    @property
    def seed(self) -> str:
        """The method's derived SeedSequence entropy, as text."""
        return json.dumps(list(self._method_seq.entropy))

    @cached_property
    def method_seed(self) -> int:
        """The integer seed handed to the method: 32 bits, what `mintet solve --seed` and every method API accept."""
        return int(self._method_seq.generate_state(1, np.uint32)[0])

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
        except UnicodeDecodeError:
            raise InputError(f"cannot read suite {text_name!r}: not a UTF-8 text file") from None
        except OSError as exc:
            raise InputError(f"cannot read suite {text_name!r}: {exc.strerror or exc}") from None
        return parse_suite(text, source=text_name, default_name=path.stem, base=path.parent)
    names = builtin_suites()
    if text_name not in names:
        raise InputError(f"unknown suite {text_name!r}: not a file; built-in suites: {', '.join(names)}")
    text = (resources.files("mintet.islands") / "suites" / f"{text_name}.toml").read_text(encoding="utf-8")
    return parse_suite(text, source=f"builtin:{text_name}", default_name=text_name)


def _files(w: str, spec, base: Path) -> tuple[tuple[str, str], ...]:
    """The (instance id, path) of each file a ``files`` key names: a path, a glob or a list of them, relative to ``base``.

    A glob matching nothing is an error (a typo would otherwise be a suite of
    no jobs); a plain path is taken as given, so a missing file is a failed job.
    """
    patterns = spec if isinstance(spec, list) else [spec]
    if not patterns or not all(isinstance(p, str) and p for p in patterns):
        raise InputError(f"{w}: files must be a path, a glob or a list of them (relative to the suite file)")
    out: dict[str, str] = {}
    for pattern in patterns:
        full = Path(pattern) if Path(pattern).is_absolute() else base / pattern
        if glob.has_magic(pattern):
            found = sorted(glob.glob(str(full), recursive=True))
            if not found:
                raise InputError(f"{w}: files {pattern!r} matches no file (relative to {str(base)!r})")
        else:
            found = [str(full)]
        for f in found:
            path = Path(f)
            try:
                iid = path.resolve().relative_to(base.resolve()).as_posix()
            except ValueError:
                iid = path.resolve().as_posix()
            out.setdefault(iid, str(path))
    return tuple(out.items())


def parse_suite(text: str, source: str = "<string>", default_name: str = "suite", base: Path | None = None) -> Suite:
    """Parse and validate suite TOML text (structure and names; values are checked per job).

    ``base``: the folder that ``files`` paths are relative to (the suite file's; default the working folder).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"suite {source!r} is not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"suite {source!r} is not valid TOML: arrays or tables nested too deeply") from None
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
        iseed = _int(f"{w}: seed", inst.get("seed", seed), 0)
        optimum = inst.get("optimum")
        if optimum is not None:
            optimum = _int(f"{w}: optimum", optimum, 0)
        if "files" in inst:
            extra = sorted(set(inst) & {"kind", "n", "k", "sets"})
            if extra:
                raise InputError(f"{w}: files = ... names its point sets itself; drop {extra[0]!r}")
            files = _files(w, inst["files"], Path.cwd() if base is None else base)
            instances.append(Instance(FILE_KIND, (), len(files), iseed, optimum, files))
            continue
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
        if max(sizes) > MAX_GENERATED:  # refused here: a job's row could not even hold the size
            raise InputError(f"{w}: size {max(sizes)} is more than the {MAX_GENERATED:,} points a generator makes")
        if "k" in inst:
            sizes = [k + 2 for k in sizes]
        sets = _int(f"{w}: sets", inst.get("sets", 1), 1)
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
    resolved: dict[tuple, tuple[dict, str | None]] = {}  # (method, n, optimum) -> (params, error): one resolution each

    def add(inst: Instance, iid: str, n: int, s: int, error: str | None = None, points=None, digest=None) -> None:
        if iid in seen:
            raise InputError(f"suite {suite.source!r}: instance {iid} appears twice (the same kind and size, or file, "
                             "in two groups)")
        seen.add(iid)
        for m in methods:
            if n > m.params.get("max_n", n):
                continue
            key = (m.name, n, inst.optimum)
            if key not in resolved:
                try:
                    resolved[key] = (resolve_params(suite, m, n, inst.optimum), None)
                except InputError as exc:
                    resolved[key] = (dict(m.params), str(exc))
            params, bad = resolved[key]
            jobs.append(Job(len(jobs), f"{iid}/{m.name}", suite.name, iid, inst.kind, n, s, inst.optimum, m.name,
                            m.kind, params, inst.seed, error or bad, points, digest))

    for inst in suite.instances:
        for s, (iid, path) in enumerate(inst.files):
            points, digest, error = read_file(path)
            add(inst, iid, 0 if points is None else len(points), s, error, points, digest)
        for n in inst.sizes:
            for s in range(inst.sets):
                add(inst, instance_id(inst.kind, n, s), n, s)
    return jobs, notes


def read_file(path: str) -> tuple[np.ndarray | None, str | None, str | None]:
    """(points, SHA-256 of the file, None), or (None, None or the digest, the one-line reason it does not read)."""
    try:
        digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        return None, None, f"cannot read {path!r}: {exc.strerror or exc}"
    try:
        return read_points(path), digest, None
    except InputError as exc:
        return None, digest, str(exc)
    except Exception as exc:  # a reader's own failure on an odd file is the job's, not the suite's
        return None, digest, f"cannot read {path!r}: {type(exc).__name__}: {exc}".splitlines()[0]
