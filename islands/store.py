"""The Parquet layout of one suite run: ``runs/``, ``generations/``, ``manifest.json``.

One folder per suite run::

    DIR/manifest.json             the suite as run, versions, start time, sessions
    DIR/runs/<part>.parquet       one row: the job's result (RUNS_SCHEMA)
    DIR/generations/<part>.parquet  the job's per-(island, generation) rows (GENERATIONS_SCHEMA)

``<part>`` is the job id with ``/`` spelled ``__`` (``sphere-n30-s3__ga_rp_random``).
Every part is written atomically (a dot-named temp file in the same folder,
fsync, ``os.replace``), the generations part before the runs part: a runs part
is the job's commit record, and readers ignore generations parts whose runs
part is missing (a job interrupted between the two writes is simply rerun on
resume).  Resume trusts nothing it has not read: :meth:`Store.scan` counts a
job as stored only when both its parts read back as rows of their schema for
that job id; the runner moves any other part file to ``DIR/damaged/STAMP/``
(with the other part of its job) and reruns the job.

Units: ``best``, ``initial_best``, ``baseline_one``, ``baseline_best`` (runs)
and ``best``/``mean``/``worst`` (generations) are internal-edge counts;
``tetrahedra`` = best + n - 3.  ``best_from`` says which number ``best`` holds:
``"search"`` (GA, islands, local search, exact), ``"baseline_best"`` (the best
chromosome of a GA-sized initial population) or ``"baseline_one"`` (one draw).
Timing columns (``seconds`` in both tables) are the only ones that may differ
between executors.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from mintet.errors import InputError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "RUNS_SCHEMA",
    "GENERATIONS_SCHEMA",
    "TIMING_COLUMNS",
    "Store",
    "Scan",
    "Damage",
    "part_name",
    "read_runs",
    "read_generations",
    "read_runs_table",
    "read_generations_table",
    "read_manifest",
]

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
        pa.field("kind", _str, nullable=False),  # point generator
        pa.field("n", _i32, nullable=False),
        pa.field("set", _i32, nullable=False),
        pa.field("optimum", _i32),  # known optimum (internal edges), if the suite gives one
        pa.field("method", _str, nullable=False),
        pa.field("method_kind", _str, nullable=False),  # ga | islands | baseline | local_search | exact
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



def _pandas_types():
    # Nullable pandas integers, so a column's dtype does not depend on whether
    # a failed row (nulls) happens to be present.  pandas is imported here, not
    # at module load: the runner writes parts without it (1 s of start-up).
    import pandas as pd

    return {_i32: pd.Int32Dtype(), _i64: pd.Int64Dtype()}.get


def part_name(job_id: str) -> str:
    """The part file name of a job id (``/`` -> ``__``; anything unusual -> ``_``)."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in job_id.replace("/", "__"))
    return safe + ".parquet"


def _write_atomic(table: pa.Table, path: Path) -> None:
    tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
    try:
        with open(tmp, "wb") as fh:
            pq.write_table(table, fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _table(rows: list[dict], schema: pa.Schema) -> pa.Table:
    cols = {f.name: [r.get(f.name) for r in rows] for f in schema}
    return pa.Table.from_pydict(cols, schema=schema)


class Store:
    """One suite run's folder: part writers, the done set, the manifest."""

    def __init__(self, out_dir) -> None:
        self.root = Path(out_dir)
        self.runs = self.root / "runs"
        self.generations = self.root / "generations"
        self.manifest_path = self.root / "manifest.json"

    def prepare(self) -> None:
        """Create the folder layout (idempotent)."""
        try:
            self.runs.mkdir(parents=True, exist_ok=True)
            self.generations.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create output folder {str(self.root)!r}: {exc.strerror or exc}") from None

    def clear(self) -> None:
        """Remove every part file and the manifest (a ``--no-resume`` rerun starts clean)."""
        for d in (self.runs, self.generations):
            if d.is_dir():
                for p in d.iterdir():
                    if p.name.endswith(".parquet") or p.name.endswith(".tmp"):
                        p.unlink(missing_ok=True)
        self.manifest_path.unlink(missing_ok=True)

    def scan(self, job_ids: Iterable[str]) -> "Scan":
        """Which of ``job_ids`` are stored soundly, and every part in the folder that is not sound.

        A job counts as stored when its runs part reads as one row of
        RUNS_SCHEMA for that very job id and its generations part reads as rows
        of GENERATIONS_SCHEMA of that job only.  A part that fails (a bad
        footer or truncated file, other columns, another job's rows, a name
        that is no job of ``job_ids``) is listed in ``damaged`` with the reason;
        a job whose generations part is damaged or missing is not stored.
        """
        by_name = {part_name(j): j for j in job_ids}
        scan = Scan()
        gens_ok: set[str] = set()
        for kind, folder, schema in (("runs", self.runs, RUNS_SCHEMA), ("generations", self.generations, GENERATIONS_SCHEMA)):
            for path in _parts(folder) if folder.is_dir() else []:
                job = by_name.get(path.name)
                reason, table = _check_part(path, schema, job)
                if reason is not None:
                    scan.damaged.append(Damage(kind, path, job, reason))
                elif kind == "runs":
                    scan.status[job] = table.column("status")[0].as_py()
                else:
                    gens_ok.add(job)
        bad = {d.job_id for d in scan.damaged}
        for job in list(scan.status):
            if job not in bad and job not in gens_ok:
                # The runner writes the generations part first: this one was removed by hand.
                scan.damaged.append(Damage("runs", self.runs / part_name(job), job, "its generations part is missing"))
                bad.add(job)
            if job in bad:
                del scan.status[job]
        return scan

    def move_aside(self, damaged: list["Damage"], stamp: str) -> Path:
        """Move the damaged parts, and the other part of each damaged job, to ``damaged/STAMP/``; that folder."""
        dest = self.root / "damaged" / stamp
        for d in damaged:
            paths = [d.path]
            if d.job_id is not None:  # the job is rerun: its other part goes too, so nothing stale is left
                paths += [self.runs / part_name(d.job_id), self.generations / part_name(d.job_id)]
            for p in paths:
                if not p.is_file():  # moved already (a job's two parts may both be damaged), or absent
                    continue
                target = dest / p.parent.name / p.name
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(p, target)
        return dest

    def write_job(self, run_row: dict, generation_rows: list[dict]) -> None:
        """Write the job's generations part, then its runs part (both atomic)."""
        name = part_name(run_row["job_id"])
        _write_atomic(_table(generation_rows, GENERATIONS_SCHEMA), self.generations / name)
        _write_atomic(_table([run_row], RUNS_SCHEMA), self.runs / name)

    def write_manifest(self, manifest: dict) -> None:
        """Write manifest.json atomically."""
        tmp = self.root / f".manifest.json.{secrets.token_hex(6)}.tmp"
        try:
            with open(tmp, "w") as fh:
                json.dump(manifest, fh, indent=1, sort_keys=False, default=str)
                fh.write("\n")
            os.replace(tmp, self.manifest_path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise

    def read_manifest(self) -> dict | None:
        """The manifest, or None if there is none yet."""
        if not self.manifest_path.is_file():
            return None
        return read_manifest(self.root)


def read_manifest(out_dir) -> dict:
    """manifest.json of a suite run folder (InputError if missing or not JSON)."""
    path = Path(out_dir) / "manifest.json"
    try:
        with open(path) as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise InputError(f"no manifest.json in {str(out_dir)!r}") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read {str(path)!r}: {getattr(exc, 'msg', None) or exc}") from None


def _parts(folder: Path) -> list[Path]:
    # Dot-named files are temp files of an interrupted write: never results.
    return sorted(p for p in folder.glob("*.parquet") if not p.name.startswith("."))


@dataclass(frozen=True)
class Damage:
    """A part file that cannot be trusted: which table, where, whose job (None: no job of the suite), why."""

    kind: str  # "runs" | "generations"
    path: Path
    job_id: str | None
    reason: str

    def text(self) -> str:
        """One line: the part and what is wrong with it."""
        return f"{self.kind}/{self.path.name}: {self.reason}"


@dataclass
class Scan:
    """What :meth:`Store.scan` found: the status of each soundly stored job, and the damaged parts."""

    status: dict[str, str] = field(default_factory=dict)  # job id -> "ok" | "failed"
    damaged: list[Damage] = field(default_factory=list)


def _conformed(t: pa.Table, schema: pa.Schema) -> pa.Table:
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
        raise ValueError(_first_line(exc)) from None


def _check_part(path: Path, schema: pa.Schema, job_id: str | None) -> tuple[str | None, pa.Table | None]:
    """(None, its job_id and status columns) for a sound part of ``job_id``, else (the reason, None).

    Sound: the footer reads, the columns are ``schema`` as the readers take
    them (:func:`_conformed`), the rows are of ``job_id`` only, and a runs part
    has exactly one.  Only the footer and the key columns are read (an eighth
    of a full read: a resume of paper-table scans 800 parts).
    """
    if job_id is None:
        return "not a part of any job of this suite", None
    keys = ["job_id", "status"] if schema is RUNS_SCHEMA else ["job_id"]
    try:
        with pq.ParquetFile(path) as f:
            try:
                _conformed(f.schema_arrow.empty_table(), schema)
            except ValueError as exc:
                return f"wrong schema ({exc})", None
            t = f.read(columns=keys)
    except (pa.ArrowException, OSError) as exc:
        return f"unreadable ({_first_line(exc)})", None
    if schema is RUNS_SCHEMA and t.num_rows != 1:
        return f"{t.num_rows} rows, not one", None
    others = sorted(str(j) for j in set(t.column("job_id").to_pylist()) - {job_id})
    if others:
        return f"holds rows of {', '.join(others)}, not of {job_id}", None
    return None, t


def _first_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    return msg[0] if msg else type(exc).__name__


def _read_parts(paths: list[Path], schema: pa.Schema) -> pa.Table:
    tables = []
    for p in paths:
        try:
            t = pq.read_table(p)
        except (pa.ArrowException, OSError) as exc:
            raise InputError(f"corrupt part file {str(p)!r}: {_first_line(exc)}") from None
        try:
            t = _conformed(t, schema)
        except ValueError as exc:
            raise InputError(f"part file {str(p)!r} does not have the expected columns: {exc}") from None
        tables.append(t)
    if not tables:
        return schema.empty_table()
    return pa.concat_tables(tables)


def _run_parts(out_dir) -> list[Path]:
    root = Path(out_dir)
    if not root.is_dir():
        raise InputError(f"no such results folder {str(out_dir)!r}")
    parts = _parts(root / "runs")
    if not parts:
        raise InputError(f"no runs in {str(out_dir)!r} (expected {str(root / 'runs' / '*.parquet')!r})")
    return parts


def read_runs_table(out_dir) -> pa.Table:
    """The runs of a folder as one Arrow table, in job order."""
    t = _read_parts(_run_parts(out_dir), RUNS_SCHEMA)
    return t.sort_by([("job_index", "ascending")])


def read_generations_table(out_dir) -> pa.Table:
    """The generation rows of the folder's finished jobs as one Arrow table."""
    runs = read_runs_table(out_dir).select(["job_id", "job_index"])
    job_index = dict(zip(runs.column("job_id").to_pylist(), runs.column("job_index").to_pylist()))
    names = {part_name(j) for j in job_index}
    gens = [p for p in _parts(Path(out_dir) / "generations") if p.name in names]
    t = _read_parts(gens, GENERATIONS_SCHEMA)
    # Job order (as the runs), then island, then generation.
    idx = pa.array([job_index[j] for j in t.column("job_id").to_pylist()], type=_i32)
    t = t.append_column("_job", idx)
    t = t.sort_by([("_job", "ascending"), ("island", "ascending"), ("generation", "ascending")])
    return t.drop_columns(["_job"])


def read_runs(out_dir) -> "pd.DataFrame":
    """One row per job, in job order (InputError if the folder has no runs or a corrupt part).

    Integer columns are nullable pandas integers; ``points`` and ``tets`` hold
    one array of rows per job (``np.stack(row.points)`` gives the (n, 3) array).
    """
    return read_runs_table(out_dir).to_pandas(types_mapper=_pandas_types())


def read_generations(out_dir) -> "pd.DataFrame":
    """One row per (job, island, generation) of the finished jobs, in job order."""
    return read_generations_table(out_dir).to_pandas(types_mapper=_pandas_types())
