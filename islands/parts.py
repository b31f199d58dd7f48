"""A part pair of a suite run folder: the two schemas, how a batch's rows become a part, how a part is read.

A part is two Parquet files of one name, ``runs/<name>`` (one row per job,
RUNS_SCHEMA) and ``generations/<name>`` (those jobs' per-(island, generation)
rows, GENERATIONS_SCHEMA).  Files are written whole or not at all
(:func:`write_atomic`); :func:`read_part` says whether a pair is sound and
which jobs it holds, reading only the footers and the key columns.  The
folder, its index and compaction are :mod:`mintet.islands.store`'s.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from mintet.atomic import replacing
from mintet.errors import InputError

__all__ = ["RUNS_SCHEMA", "GENERATIONS_SCHEMA", "TIMING_COLUMNS", "Part", "Damage", "runs_table", "generations_table",
           "write_atomic", "fsync_dir", "stat_of", "conformed", "list_parts", "supersedes_of", "read_part", "read_files",
           "new_name", "sorted_runs", "sorted_generations", "first_line", "corrupt", "step", "checkpoint"]

_str = pa.string()
_i32 = pa.int32()
_i64 = pa.int64()
_f64 = pa.float64()

RUNS_SCHEMA = pa.schema(
    [
        pa.field("suite", _str, nullable=False),
        pa.field("job_index", _i32, nullable=False),  # position in the suite's job order
        pa.field("job_id", _str, nullable=False),
        pa.field("instance_id", _str, nullable=False),
        pa.field("kind", _str, nullable=False),  # point generator, or "file"
        pa.field("n", _i32, nullable=False),
        pa.field("set", _i32, nullable=False),
        pa.field("optimum", _i32),  # known optimum (internal edges), if the suite gives one
        pa.field("method", _str, nullable=False),
        pa.field("method_kind", _str, nullable=False),  # ga | islands | memetic | baseline | local_search | exact
        pa.field("params", _str, nullable=False),  # JSON of the resolved parameters
        pa.field("seed", _str, nullable=False),  # the derived SeedSequence entropy
        pa.field("method_seed", _i64, nullable=False),  # the integer seed the method was given
        pa.field("status", _str, nullable=False),  # ok | failed
        pa.field("error", _str),
        pa.field("best", _i32),  # internal edges
        pa.field("tetrahedra", _i32),
        pa.field("best_from", _str),  # search | baseline_best | baseline_one | optimal | time limit (exact)
        pa.field("best_generation", _i32),
        pa.field("generations", _i32),
        pa.field("initial_best", _i32),
        pa.field("baseline_one", _i32),
        pa.field("baseline_best", _i32),
        pa.field("seconds", _f64),
        pa.field("lower_bound", _i32),  # exact jobs: the best proven lower bound (internal edges)
        pa.field("points", pa.list_(pa.list_(_f64))),
        pa.field("tets", pa.list_(pa.list_(_i32))),
    ]
)

GENERATIONS_SCHEMA = pa.schema(
    [
        pa.field("suite", _str, nullable=False),
        pa.field("job_id", _str, nullable=False),
        pa.field("instance_id", _str, nullable=False),
        pa.field("n", _i32, nullable=False),
        pa.field("method", _str, nullable=False),
        pa.field("island", _i32, nullable=False),
        pa.field("init", _str),
        pa.field("generation", _i32, nullable=False),
        pa.field("best", _i32),
        pa.field("mean", _f64),
        pa.field("worst", _i32),
        pa.field("distinct", _i32),
        pa.field("flips_23", _i64),
        pa.field("flips_32", _i64),
        pa.field("crossovers", _i64),
        pa.field("migrants_in", _i64),
        pa.field("seconds", _f64),  # this row's generation (generation 0: building the population)
    ]
)

TIMING_COLUMNS = ("seconds",)
_SUPERSEDES = b"mintet.supersedes"

#: Called with a label after every durable step of the store (a file written, renamed, deleted,
#: moved or synced): the tests inject a SIGKILL at each one.  None in normal use.
checkpoint: Callable[[str], None] | None = None


def step(label: str) -> None:
    """Report one durable step to :data:`checkpoint` (the tests' kill points)."""
    if checkpoint is not None:
        checkpoint(label)


# ---------------------------------------------------------------------------
# rows -> tables, tables -> files
# ---------------------------------------------------------------------------


def _nested(values: list, inner: pa.DataType, width: int) -> pa.Array:
    """A list<list<inner>> column from per-row (k, width) arrays (or nested lists), without Python loops per value."""
    try:
        arrays = [np.asarray(v, dtype=inner.to_pandas_dtype()).reshape(-1, width) for v in values]
    except (ValueError, TypeError):  # ragged or odd rows: let Arrow say what is wrong
        return pa.array(values, type=pa.list_(pa.list_(inner)))
    rows = np.fromiter((len(a) for a in arrays), dtype=np.int32, count=len(arrays))
    outer = np.concatenate([[0], np.cumsum(rows, dtype=np.int32)]).astype(np.int32)
    flat = np.concatenate([a.reshape(-1) for a in arrays]) if arrays else np.zeros(0, inner.to_pandas_dtype())
    inner_offsets = np.arange(0, len(flat) + 1, width, dtype=np.int32)
    return pa.ListArray.from_arrays(pa.array(outer), pa.ListArray.from_arrays(pa.array(inner_offsets), pa.array(flat, inner)))


_NESTED = {"points": 3, "tets": 4}  # list<list<...>> columns and their row width


def _table(rows: list[dict], schema: pa.Schema) -> pa.Table:
    # Arrow converts a list of dicts in C++ (a generations table has a row per
    # generation of every job); only the nested point and tet arrays need help.
    flat = pa.Table.from_pylist(rows, schema=pa.schema([f for f in schema if f.name not in _NESTED]))
    cols = {f.name: _nested([r.get(f.name) for r in rows], f.type.value_type.value_type, _NESTED[f.name])
            for f in schema if f.name in _NESTED}
    return pa.Table.from_arrays([cols[f.name] if f.name in cols else flat.column(f.name) for f in schema],
                                schema=schema)


def runs_table(rows: list[dict]) -> pa.Table:
    """Runs rows (dicts; ``points``/``tets`` as arrays or nested lists) as a RUNS_SCHEMA table."""
    return _table(rows, RUNS_SCHEMA)


def generations_table(rows: list[dict]) -> pa.Table:
    """Generation rows (dicts) as a GENERATIONS_SCHEMA table."""
    return _table(rows, GENERATIONS_SCHEMA)


def write_atomic(table: pa.Table, path: Path, supersedes: list[str] | None = None) -> None:
    """``table`` at ``path``, whole or not at all: a temp file, fsync, rename."""
    if supersedes:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), _SUPERSEDES: json.dumps(supersedes)})
    with replacing(path, sync=True, before_rename=lambda: step(f"written {path.parent.name}/{path.name}")) as fh:
        _write_parquet(table, fh)
    step(f"renamed {path.parent.name}/{path.name}")


def _write_parquet(table: pa.Table, fh) -> None:
    """pq.write_table's bytes, with a writer that never outlives a failed write: a Ctrl-C inside its close
    left it open, and when it was collected it wrote to the discarded file, already closed (a traceback
    on stderr, after the run's own line)."""
    writer = pq.ParquetWriter(fh, table.schema)
    try:
        writer.write_table(table)
        writer.close()
    except BaseException:
        writer.is_open = False  # the file is being thrown away: nothing more is to be written to it
        raise


def fsync_dir(path: Path) -> None:
    # A rename is durable once its folder is: after a power cut the part has its name.
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    step(f"synced {path.name}/")


def stat_of(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except FileNotFoundError:
        return None
    return st.st_size, st.st_mtime_ns


def first_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    return msg[0] if msg else type(exc).__name__


def conformed(t: pa.Table, schema: pa.Schema) -> pa.Table:
    """``t`` as ``schema``: its columns in order, cast; a nullable column it lacks reads as nulls.

    (Parts written before a nullable column existed stay readable.)  Raises
    ValueError naming what does not fit: a required column missing, a type
    that does not cast.
    """
    if t.schema.equals(schema, check_metadata=False):
        return t
    missing = [f.name for f in schema if not f.nullable and f.name not in t.schema.names]
    if missing:
        raise ValueError(f"lacks {', '.join(missing)}")
    for f in schema:
        if f.name not in t.schema.names:
            t = t.append_column(f.name, pa.nulls(len(t), f.type))
    try:
        return t.select(schema.names).cast(schema)
    except (pa.ArrowException, KeyError) as exc:
        raise ValueError(first_line(exc)) from None


# ---------------------------------------------------------------------------
# reading parts
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Part:
    """One committed part pair: its name, both files' (bytes, mtime_ns), its jobs in order, which failed."""

    name: str
    runs: tuple[int, int]
    generations: tuple[int, int]
    jobs: tuple[str, ...]
    failed: frozenset[str] = frozenset()
    supersedes: tuple[str, ...] = ()

    @property
    def bytes(self) -> int:
        return self.runs[0] + self.generations[0]

    def to_json(self) -> dict:
        return {"runs": list(self.runs), "generations": list(self.generations), "jobs": list(self.jobs),
                "failed": sorted(self.failed), "supersedes": list(self.supersedes)}

    @classmethod
    def from_json(cls, name: str, d: dict) -> "Part":
        return cls(name, tuple(d["runs"]), tuple(d["generations"]), tuple(d["jobs"]), frozenset(d["failed"]),
                   tuple(d["supersedes"]))


@dataclass(frozen=True)
class Damage:
    """A part that cannot be trusted: which file, where, the jobs it held (its runs part's, or the index's), why."""

    kind: str  # "runs" | "generations"
    path: Path
    jobs: tuple[str, ...]
    reason: str

    def text(self) -> str:
        """One line: the part and what is wrong with it."""
        return f"{self.kind}/{self.path.name}: {self.reason}"


def list_parts(folder: Path) -> dict[str, Path]:
    # Dot-named files are temp files of an interrupted write: never results.
    if not folder.is_dir():
        return {}
    return {p.name: p for p in sorted(folder.glob("*.parquet")) if not p.name.startswith(".")}


def supersedes_of(f: pq.ParquetFile) -> tuple[str, ...]:
    meta = f.schema_arrow.metadata or {}
    try:
        names = json.loads(meta[_SUPERSEDES]) if _SUPERSEDES in meta else []
    except ValueError:
        return ()
    return tuple(str(n) for n in names) if isinstance(names, list) else ()


def _read_keys(path: Path, schema: pa.Schema, keys: list[str]) -> tuple[pa.Table, tuple[str, ...]]:
    """The key columns and the supersedes list of a part file; ValueError with the reason if it is unsound."""
    try:
        with pq.ParquetFile(path) as f:
            try:
                conformed(f.schema_arrow.empty_table(), schema)
            except ValueError as exc:
                raise ValueError(f"wrong schema ({exc})") from None
            return f.read(columns=keys), supersedes_of(f)
    except (pa.ArrowException, OSError) as exc:
        raise ValueError(f"unreadable ({first_line(exc)})") from None


def read_part(runs: Path, gens: Path) -> Part | Damage:
    """A part pair as a Part if both files are sound (see the module docstring), else its Damage."""
    try:
        keys, supersedes = _read_keys(runs, RUNS_SCHEMA, ["job_id", "status"])
    except ValueError as exc:
        return Damage("runs", runs, (), str(exc))
    jobs = tuple(keys.column("job_id").to_pylist())
    if len(set(jobs)) != len(jobs):
        twice = next(j for i, j in enumerate(jobs) if j in jobs[:i])
        return Damage("runs", runs, jobs, f"holds {twice} twice")
    failed = frozenset(j for j, s in zip(jobs, keys.column("status").to_pylist()) if s != "ok")
    rstat, gstat = stat_of(runs), stat_of(gens)
    if gstat is None:
        return Damage("runs", runs, jobs, "its generations part is missing")
    try:
        gkeys, _ = _read_keys(gens, GENERATIONS_SCHEMA, ["job_id"])
    except ValueError as exc:
        return Damage("generations", gens, jobs, str(exc))
    others = sorted(set(gkeys.column("job_id").to_pylist()) - set(jobs))
    if others:
        return Damage("generations", gens, jobs, f"holds generation rows of {others[0]}, a job its runs part lacks")
    return Part(runs.name, rstat, gstat, jobs, failed, supersedes)


def new_name() -> str:
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
    return f"{stamp}-{secrets.token_hex(4)}.parquet"


def corrupt(path: Path, exc: BaseException) -> InputError:
    """The one error line of a part file that does not read as Parquet, and what repairs the folder."""
    return InputError(f"corrupt part file {str(path)!r}: {first_line(exc)} (mintet run with the folder's suite "
                      f"and --out moves it aside and reruns its jobs)")


def read_files(paths: list[Path], schema: pa.Schema, columns: list[str] | None) -> pa.Table:
    tables = []
    for p in paths:
        try:
            t = pq.read_table(p, columns=None if columns is None else [c for c in columns if c in _names(p)])
        except (pa.ArrowException, OSError) as exc:
            raise corrupt(p, exc) from None
        try:
            t = conformed(t, schema if columns is None else pa.schema([schema.field(c) for c in columns]))
        except ValueError as exc:
            raise InputError(f"part file {str(p)!r} does not have the expected columns: {exc}") from None
        tables.append(t.replace_schema_metadata(None))
    if not tables:
        return (schema if columns is None else pa.schema([schema.field(c) for c in columns])).empty_table()
    return pa.concat_tables(tables)


def _names(path: Path) -> list[str]:
    try:
        return pq.read_schema(path).names
    except (pa.ArrowException, OSError) as exc:
        raise corrupt(path, exc) from None


def sorted_runs(t: pa.Table) -> pa.Table:
    return t.sort_by([("job_index", "ascending")])


def sorted_generations(t: pa.Table, job_index: dict[str, int]) -> pa.Table:
    """Rows in job order (``job_index`` of each job id), then island, then generation."""
    # Vectorised: a compaction sorts ~10^6 rows, and a Python list of their job ids cost 0.2 s of it.
    pos = pc.index_in(t.column("job_id"), value_set=pa.array(list(job_index), pa.string()))
    if pos.null_count:
        missing = t.column("job_id").filter(pc.is_null(pos))[0].as_py()
        raise KeyError(missing)
    key = pc.take(pa.array(list(job_index.values()), _i32), pos)
    order = pc.sort_indices(pa.table({"_job": key, "island": t.column("island"), "generation": t.column("generation")}),
                            sort_keys=[("_job", "ascending"), ("island", "ascending"), ("generation", "ascending")])
    # Parts written in job order (any in-process run) are sorted already: the gather of every column is most of the cost.
    if pc.all(pc.equal(order, pa.array(np.arange(len(order), dtype=np.uint64)))).as_py():
        return t
    return t.take(order)


