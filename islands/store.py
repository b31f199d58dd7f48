"""The Parquet layout of one suite run: batched atomic parts, an index, compaction.

One folder per suite run::

    DIR/manifest.json               the suite as run, versions, start time, sessions
    DIR/index.json                  the parts and the jobs each holds (a cache of the parts' own keys)
    DIR/runs/<part>.parquet         one row per job of a batch (RUNS_SCHEMA)
    DIR/generations/<part>.parquet  those jobs' per-(island, generation) rows (GENERATIONS_SCHEMA)
    DIR/.lock                       held by the one run (or compaction) writing into DIR

A batch of finished jobs is committed as one part pair under a fresh name:
the generations part, then the runs part, each written atomically (a
dot-named temp file in the same folder, fsync, ``os.replace``, then an fsync
of the folder).  The runs part is the commit record: a generations part whose
runs part is missing (a run stopped between the two writes) holds no stored
job, and resume moves it aside.  Compaction (:meth:`Store.compact`, on a
run's finish and by ``mintet compact DIR``) merges the small parts into one
pair whose footers name the parts it replaces (``mintet.supersedes``), written
before those are deleted; a part that a sound part supersedes is garbage
wherever compaction stopped, so compaction is atomic and idempotent.

Resume trusts nothing it has not read: :meth:`Store.scan` takes a part's jobs
from the index only while both files have the size and modification time the
index recorded, and otherwise reads the part's footers and key columns.  A
part counts as sound when both files read as their schema, the runs part
holds each of its jobs once, its generations part only rows of those jobs,
and no job is in an earlier sound part; any other part (and a generations
part without its runs part) is damaged, and :meth:`Store.repair` moves it to
``DIR/damaged/STAMP/`` and rewrites the index, so the runner reruns its jobs.
The lock makes two runs into one folder wait for each other's end (the
second is refused), so no job is ever stored twice.

Units: ``best``, ``initial_best``, ``baseline_one``, ``baseline_best`` (runs)
and ``best``/``mean``/``worst`` (generations) are internal-edge counts;
``tetrahedra`` = best + n - 3.  ``best_from`` says which number ``best`` holds:
``"search"`` (GA, islands, local search, exact), ``"baseline_best"`` (the best
chromosome of a GA-sized initial population) or ``"baseline_one"`` (one draw).
Timing columns (``seconds`` in both tables) are the only ones that may differ
between executors.
"""

from __future__ import annotations

import dataclasses
import errno
import fcntl
import json
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Iterator

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from mintet.atomic import replacing
from mintet.errors import InputError

from .parts import (GENERATIONS_SCHEMA, RUNS_SCHEMA, TIMING_COLUMNS, Damage, Part, corrupt, fsync_dir,
                    generations_table, list_parts, new_name, read_files, read_part, runs_table, sorted_generations,
                    sorted_runs, stat_of, step, supersedes_of, write_atomic)

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "RUNS_SCHEMA",
    "GENERATIONS_SCHEMA",
    "TIMING_COLUMNS",
    "Store",
    "Part",
    "Scan",
    "Damage",
    "BatchWriter",
    "runs_table",
    "generations_table",
    "read_runs",
    "read_generations",
    "read_runs_table",
    "read_generations_table",
    "read_manifest",
    "compact_folder",
]

INDEX_FORMAT = "mintet-index/1"
#: Parts (runs + generations bytes) below this size are merged by compaction.
SMALL_PART_BYTES = 64 << 20


def _pandas_types():
    # Nullable pandas integers, so a column's dtype does not depend on whether
    # a failed row (nulls) happens to be present.  pandas is imported here, not
    # at module load: the runner writes parts without it (1 s of start-up).
    import pandas as pd

    return {pa.int32(): pd.Int32Dtype(), pa.int64(): pd.Int64Dtype()}.get


@dataclass
class Scan:
    """What :meth:`Store.scan` found: the stored jobs' status, the sound parts, the damaged ones, the garbage."""

    status: dict[str, str] = field(default_factory=dict)  # job id -> "ok" | "failed"
    parts: dict[str, Part] = field(default_factory=dict)  # the sound parts, by name
    damaged: list[Damage] = field(default_factory=list)
    superseded: list[str] = field(default_factory=list)  # part names a sound (compacted) part replaces
    read: int = 0  # parts whose files were read (not taken from the index)
    fresh: bool = False  # the index lists exactly the sound parts, as they are on disk


# ---------------------------------------------------------------------------
# the folder
# ---------------------------------------------------------------------------


class Store:
    """One suite run's folder: the lock, the scan and repair, batch commits, compaction, the manifest."""

    def __init__(self, out_dir) -> None:
        self.root = Path(out_dir)
        self.runs = self.root / "runs"
        self.generations = self.root / "generations"
        self.manifest_path = self.root / "manifest.json"
        self.index_path = self.root / "index.json"
        self.parts: dict[str, Part] = {}  # the sound parts as of the last scan, repair, commit or compaction

    def prepare(self) -> None:
        """Create the folder layout (idempotent)."""
        try:
            self.runs.mkdir(parents=True, exist_ok=True)
            self.generations.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create output folder {str(self.root)!r}: {exc.strerror or exc}") from None

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold ``DIR/.lock`` for the block (InputError if another run or compaction holds it)."""
        self.prepare()
        fd = os.open(self.root / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                raise InputError(f"{str(self.root)!r} is in use by another mintet run or compact (pid {holder}); "
                                 "wait for it to end, or use another --out") from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            yield
        finally:
            os.close(fd)  # closing the descriptor releases the lock

    def clear(self) -> None:
        """Remove every part file, the index and the manifest (a ``--no-resume`` rerun starts clean)."""
        for d in (self.runs, self.generations):
            if d.is_dir():
                for p in d.iterdir():
                    if p.name.endswith(".parquet") or p.name.endswith(".tmp"):
                        p.unlink(missing_ok=True)
        self.index_path.unlink(missing_ok=True)
        self.manifest_path.unlink(missing_ok=True)
        self.parts = {}

    # -- the index --------------------------------------------------------------

    def read_index(self) -> dict[str, Part] | None:
        """The parts the index lists (None when there is none or it does not read as an index)."""
        try:
            data = json.loads(self.index_path.read_text())
            if data.get("format") != INDEX_FORMAT:
                return None
            return {name: Part.from_json(name, d) for name, d in data["parts"].items()}
        except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):  # ValueError: JSON, UTF-8
            return None

    def write_index(self) -> None:
        """Write index.json atomically from :attr:`parts`."""
        data = {"format": INDEX_FORMAT, "parts": {name: p.to_json() for name, p in sorted(self.parts.items())}}
        _write_text_atomic(self.index_path, json.dumps(data, separators=(",", ":")) + "\n")
        step("written index.json")

    # -- resume -----------------------------------------------------------------

    def scan(self, job_ids: Iterable[str] | None = None, use_index: bool = True) -> Scan:
        """Which jobs are stored soundly, and every part that is not sound (read-only).

        ``job_ids``: the suite's jobs; a part holding another job is damaged
        (None: any job id is welcome).  ``use_index`` False reads every part.
        Sets :attr:`parts` to the sound parts.
        """
        wanted = None if job_ids is None else set(job_ids)
        listed = self.read_index() if use_index else None
        index = listed or {}
        scan = Scan()
        runs, gens = list_parts(self.runs), list_parts(self.generations)
        found: dict[str, Part | Damage] = {}
        for name, path in runs.items():
            known = index.get(name)
            if known is not None and known.runs == stat_of(path) and known.generations == stat_of(self.generations / name):
                found[name] = known
            else:
                found[name] = read_part(path, self.generations / name)
                scan.read += 1
        # A part a sound part supersedes is garbage, however far its deletion got.
        superseded = {s for p in found.values() if isinstance(p, Part) for s in p.supersedes}
        scan.superseded = sorted(superseded & (set(runs) | set(gens)))
        seen: dict[str, str] = {}

        def damaged(d: Damage) -> None:
            # The jobs a damaged part held: its own key column's, and the index's when it listed the part.
            listed = index[d.path.name].jobs if d.path.name in index else ()
            scan.damaged.append(dataclasses.replace(d, jobs=tuple(dict.fromkeys(d.jobs + listed))))

        for name, p in found.items():
            if name in superseded:
                continue
            if isinstance(p, Damage):
                damaged(p)
                continue
            foreign = [j for j in p.jobs if wanted is not None and j not in wanted]
            twice = [j for j in p.jobs if j in seen]
            if foreign:
                damaged(Damage("runs", runs[name], p.jobs, f"holds rows of {foreign[0]}, not a job of this suite"))
            elif twice:
                damaged(Damage("runs", runs[name], p.jobs, f"holds {twice[0]}, already stored in {seen[twice[0]]}"))
            else:
                scan.parts[name] = p
                for j in p.jobs:
                    seen[j] = name
                    scan.status[j] = "failed" if j in p.failed else "ok"
        for name, path in gens.items():
            if name not in runs and name not in superseded:
                scan.damaged.append(Damage("generations", path, (), "no runs part (a commit that did not finish)"))
        scan.fresh = listed is not None and listed == scan.parts and not scan.damaged and not scan.superseded
        self.parts = dict(scan.parts)
        return scan

    def repair(self, scan: Scan, stamp: str | None = None) -> Path | None:
        """Move the damaged parts (both files of each) to ``damaged/STAMP/``, delete superseded ones, write the index.

        Returns the folder the damaged parts went to (None if there were none).
        """
        dest = None
        if scan.damaged:
            dest = self.root / "damaged" / (stamp or datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ"))
            for d in scan.damaged:
                for p in (self.runs / d.path.name, self.generations / d.path.name):
                    if p.is_file():
                        target = dest / p.parent.name / p.name
                        target.parent.mkdir(parents=True, exist_ok=True)
                        os.replace(p, target)
                        step(f"moved aside {p.parent.name}/{p.name}")
        for name in scan.superseded:
            self._delete(name)
        self.parts = dict(scan.parts)
        if not scan.fresh:
            self.write_index()
        return dest

    def _delete(self, name: str) -> None:
        for folder in (self.runs, self.generations):
            p = folder / name
            if p.exists():
                p.unlink()
                step(f"deleted {folder.name}/{name}")

    # -- writing ----------------------------------------------------------------

    def commit(self, runs: pa.Table, generations: pa.Table, supersedes: list[str] | None = None) -> Part:
        """Store a batch: its generations part, then its runs part (the commit), each atomic and synced."""
        name = new_name()
        write_atomic(generations, self.generations / name, supersedes)
        fsync_dir(self.generations)
        write_atomic(runs, self.runs / name, supersedes)
        fsync_dir(self.runs)
        jobs = tuple(runs.column("job_id").to_pylist())
        failed = frozenset(j for j, s in zip(jobs, runs.column("status").to_pylist()) if s != "ok")
        part = Part(name, stat_of(self.runs / name), stat_of(self.generations / name), jobs, failed,
                    tuple(supersedes or ()))
        self.parts[name] = part
        return part

    def write_job(self, run_row: dict, generation_rows: list[dict]) -> Part:
        """Commit one job as its own part (a batch of one)."""
        return self.commit(runs_table([run_row]), generations_table(generation_rows))

    def compact(self, small: int = SMALL_PART_BYTES) -> tuple[int, Part | None]:
        """Merge the sound parts smaller than ``small`` bytes into one; (parts merged, the new part or None).

        Run after :meth:`scan` (or a commit), under :meth:`lock`.  The merged part
        lists the parts it replaces; they are deleted only after it is committed.
        """
        todo = [p for name, p in sorted(self.parts.items()) if p.bytes < small]
        if len(todo) < 2:
            return 0, None
        runs = sorted_runs(read_files([self.runs / p.name for p in todo], RUNS_SCHEMA, None))
        order = dict(zip(runs.column("job_id").to_pylist(), runs.column("job_index").to_pylist()))
        gens = sorted_generations(read_files([self.generations / p.name for p in todo], GENERATIONS_SCHEMA, None),
                                   order)
        new = self.commit(runs, gens, supersedes=[p.name for p in todo])
        for p in todo:
            self._delete(p.name)
            del self.parts[p.name]
        self.write_index()
        return len(todo), new

    def drop(self, job_ids: Iterable[str]) -> int:
        """Remove these jobs' rows from the parts that hold them (to run them again); how many parts changed.

        The parts' other rows are committed as one new part that supersedes
        them, so a crash at any step leaves each job stored once or not at all.
        """
        gone = set(job_ids)
        todo = [p for name, p in sorted(self.parts.items()) if gone & set(p.jobs)]
        if not todo:
            return 0
        runs = read_files([self.runs / p.name for p in todo], RUNS_SCHEMA, None)
        gens = read_files([self.generations / p.name for p in todo], GENERATIONS_SCHEMA, None)
        keep = pa.array(sorted(set(runs.column("job_id").to_pylist()) - gone), pa.string())
        runs = sorted_runs(runs.filter(pc.is_in(runs.column("job_id"), keep)))
        order = dict(zip(runs.column("job_id").to_pylist(), runs.column("job_index").to_pylist()))
        gens = sorted_generations(gens.filter(pc.is_in(gens.column("job_id"), keep)), order)
        if runs.num_rows:
            self.commit(runs, gens, supersedes=[p.name for p in todo])
        for p in todo:
            self._delete(p.name)
            del self.parts[p.name]
        self.write_index()
        return len(todo)

    # -- the manifest -----------------------------------------------------------

    def write_manifest(self, manifest: dict) -> None:
        """Write manifest.json atomically."""
        _write_text_atomic(self.manifest_path, json.dumps(manifest, indent=1, sort_keys=False, default=str) + "\n")
        step("written manifest.json")

    def read_manifest(self) -> dict | None:
        """The manifest, or None if there is none yet."""
        if not self.manifest_path.is_file():
            return None
        return read_manifest(self.root)


def _write_text_atomic(path: Path, text: str) -> None:
    with replacing(path, "w") as fh:
        fh.write(text)


class BatchWriter:
    """Finished jobs gathered into batches: a batch is committed once it is ``seconds`` old, ``rows`` jobs long
    or about ``max_bytes`` big.

    ``add`` takes one job's rows (dicts), ``add_tables`` a batch already built
    as tables (from a Ray task); ``flush`` commits what is pending (on a run's
    end, and on Ctrl-C, so only the jobs in flight are lost).  At most one
    index write per ``index_seconds`` keeps a resume after a kill from reading
    more than the last few parts.
    """

    def __init__(self, store: Store, seconds: float = 2.0, rows: int = 20000, max_bytes: int = 256 << 20,
                 index_seconds: float = 30.0) -> None:
        self.store, self.seconds, self.max_rows, self.max_bytes = store, seconds, rows, max_bytes
        self.index_seconds = index_seconds
        self.rows: list[dict] = []
        self.gens: list[dict] = []
        self.tables: list[tuple[pa.Table, pa.Table]] = []
        self.count = 0
        self.bytes = 0
        self.since: float | None = None
        self.indexed = time.monotonic()
        self.commits = 0

    def _added(self, jobs: int, size: int) -> None:
        self.count += jobs
        self.bytes += size
        if self.since is None:
            self.since = time.monotonic()

    def add(self, row: dict, gens: list[dict]) -> None:
        """One job's runs row and generation rows."""
        self.rows.append(row)
        self.gens.extend(gens)
        size = sum(w * len(row[k]) for k, w in (("points", 24), ("tets", 16)) if row.get(k) is not None)
        self._added(1, size + 200 * (1 + len(gens)))

    def _seal(self) -> None:
        # Rows added one by one become a piece of their own, so a part keeps the order jobs arrived in.
        if self.rows:
            self.tables.append((runs_table(self.rows), generations_table(self.gens)))
            self.rows, self.gens = [], []

    def add_tables(self, runs: pa.Table, gens: pa.Table) -> None:
        """A batch of jobs' rows as tables of the two schemas."""
        self._seal()
        self.tables.append((runs, gens))
        self._added(runs.num_rows, runs.nbytes + gens.nbytes)

    def due(self) -> bool:
        """Whether the pending batch is old or long enough to commit."""
        return self.count > 0 and (self.count >= self.max_rows or self.bytes >= self.max_bytes
                                   or time.monotonic() - self.since >= self.seconds)

    def flush(self) -> Part | None:
        """Commit the pending batch (None if nothing is pending)."""
        if not self.count:
            return None
        self._seal()
        runs = pa.concat_tables([r for r, _ in self.tables])
        gens = pa.concat_tables([g for _, g in self.tables])
        # Pending no more before the commit: an interrupted commit loses these jobs (they are rerun),
        # a repeated one would store them twice.
        self.tables, self.count, self.bytes, self.since = [], 0, 0, None
        part = self.store.commit(runs, gens)
        self.commits += 1
        if time.monotonic() - self.indexed >= self.index_seconds:
            self.store.write_index()
            self.indexed = time.monotonic()
        return part


def _count(k: int, noun: str) -> str:
    return f"{k} {noun}{'s' if k != 1 else ''}"


def compact_folder(out_dir) -> str:
    """``mintet compact DIR``: merge the folder's small sound parts into one; a one-line account.

    Under the folder's lock (InputError if a run holds it).  Damaged parts are
    left where they are (``mintet run`` moves them aside and reruns their
    jobs); the leftovers of an interrupted compaction are removed.
    """
    root = Path(out_dir)
    if not (root / "runs").is_dir():
        raise InputError(f"no runs in {str(out_dir)!r}: not a suite run folder")
    store = Store(root)
    with store.lock():
        manifest = store.read_manifest()
        scan = store.scan(None if manifest is None else manifest.get("job_ids"))
        for name in scan.superseded:
            store._delete(name)
        before = len(store.parts)
        merged, part = store.compact()
        if not merged and not scan.fresh:
            store.write_index()
    jobs = sum(len(p.jobs) for p in store.parts.values())
    left = len(store.parts)
    if merged:
        text = f"{out_dir}: {merged} parts merged into 1; {_count(left, 'part')} now hold{'s' if left == 1 else ''} {jobs} jobs"
    else:
        text = f"{out_dir}: nothing to compact ({_count(before, 'part')}, {jobs} jobs)"
    if scan.damaged:
        text += (f"; {_count(len(scan.damaged), 'damaged part')} left as found "
                 "(mintet run moves them aside and reruns their jobs)")
    return text


# ---------------------------------------------------------------------------
# readers
# ---------------------------------------------------------------------------


def read_manifest(out_dir) -> dict:
    """manifest.json of a suite run folder (InputError if missing or not JSON)."""
    path = Path(out_dir) / "manifest.json"
    try:
        with open(path) as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise InputError(f"no manifest.json in {str(out_dir)!r}") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read {str(path)!r}: {getattr(exc, 'msg', None) or exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"cannot read {str(path)!r}: not a UTF-8 text file") from None
    except RecursionError:
        raise InputError(f"cannot read {str(path)!r}: JSON nested too deeply") from None
    if not isinstance(data, dict):
        raise InputError(f"cannot read {str(path)!r}: not a JSON object")
    return data


def _committed(out_dir) -> list[str]:
    """The names of the folder's committed runs parts that no other part supersedes (InputError if none)."""
    root = Path(out_dir)
    if not root.is_dir():
        raise InputError(f"no such results folder {str(out_dir)!r}")
    parts = list_parts(root / "runs")
    if not parts:
        raise InputError(f"no runs in {str(out_dir)!r} (expected {str(root / 'runs' / '*.parquet')!r})")
    superseded: set[str] = set()
    for path in parts.values():
        try:
            with pq.ParquetFile(path) as f:
                superseded.update(supersedes_of(f))
        except (pa.ArrowException, OSError) as exc:
            raise corrupt(path, exc) from None
    return [name for name in parts if name not in superseded]


def read_runs_table(out_dir, columns: list[str] | None = None) -> pa.Table:
    """The runs of a folder as one Arrow table, in job order (``columns``: only these, e.g. no points and tets).

    InputError (one line) for a folder without runs, a corrupt part, or a job stored twice.
    """
    names = _committed(out_dir)
    if columns is not None:
        columns = [c for c in RUNS_SCHEMA.names if c in set(columns) | {"job_id", "job_index"}]
    t = read_files([Path(out_dir) / "runs" / n for n in names], RUNS_SCHEMA, columns)
    ids = t.column("job_id")
    if len(pc.unique(ids)) != len(ids):
        counts = pc.value_counts(ids)
        twice = next(str(v["values"]) for v in counts.to_pylist() if v["counts"] > 1)
        raise InputError(f"job {twice} is stored twice in {str(out_dir)!r}: run the suite again (mintet run) to repair it")
    return sorted_runs(t)


def read_generations_table(out_dir) -> pa.Table:
    """The generation rows of the folder's finished jobs as one Arrow table."""
    names = _committed(out_dir)
    runs = read_files([Path(out_dir) / "runs" / n for n in names], RUNS_SCHEMA, ["job_id", "job_index"])
    job_index = dict(zip(runs.column("job_id").to_pylist(), runs.column("job_index").to_pylist()))
    gens_dir = Path(out_dir) / "generations"
    t = read_files([gens_dir / n for n in names if (gens_dir / n).is_file()], GENERATIONS_SCHEMA, None)
    t = t.filter(pc.is_in(t.column("job_id"), pa.array(list(job_index), pa.string())))
    return sorted_generations(t, job_index)


def read_runs(out_dir, columns: list[str] | None = None) -> "pd.DataFrame":
    """One row per job, in job order (InputError if the folder has no runs or a corrupt part).

    Integer columns are nullable pandas integers; ``points`` and ``tets`` hold
    one array of rows per job (``np.stack(row.points)`` gives the (n, 3) array).
    ``columns``: read only these (and the keys).
    """
    return read_runs_table(out_dir, columns).to_pandas(types_mapper=_pandas_types())


def read_generations(out_dir) -> "pd.DataFrame":
    """One row per (job, island, generation) of the finished jobs, in job order."""
    return read_generations_table(out_dir).to_pandas(types_mapper=_pandas_types())
