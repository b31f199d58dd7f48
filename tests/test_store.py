"""The store: batched atomic parts, what resume trusts, the index, compaction, the readers.

A batch is committed by its runs part; its generations part is written first,
so a crash between the two leaves a batch that is simply not stored (its
generations part moved aside on resume, its jobs rerun), never a runs row
without its generation rows.  Store.scan counts a job as stored only when its
part pair reads back sound (or the index says so of files it has seen as they
are); what repair moves, what compaction replaces and the index after every
kind of damage are pinned here, each way a part can be unsound in
tests/test_parts.py.  tests/test_runner.py kills whole runs at every durable step;
this file calls the store directly, on the parts of one tiny suite run (its
own: two baselines and a GA per set).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mintet import atomic as A
from mintet.errors import InputError
from mintet.islands import parts as P
from mintet.islands import store as S
from mintet.islands.jobs import execute_job, failed_row
from mintet.islands.store import GENERATIONS_SCHEMA, RUNS_SCHEMA, Store
from mintet.islands.suite import load_suite
from suite_runs import (GA0, GA1, content_of, damage_of, folder, gens_of, index_agrees_of, jobs_of,  # noqa: F401
                        runs_of, split_parts, store_tiny)


class _Crash(BaseException):
    """A crash between two writes (not an Exception: nothing may catch it)."""


def test_a_crash_between_the_two_writes_leaves_no_half_committed_batch(store_tiny, folder, monkeypatch):
    jobs = [j for j in load_suite(str(store_tiny[0])).jobs() if j.job_id in (GA0, GA1)]
    results = [execute_job(j) for j in jobs]
    store = Store(folder)
    scan = store.scan(jobs_of(store_tiny))
    (name,) = scan.parts
    store._delete(name)  # an empty folder again
    store.scan()
    steps: list[str] = []

    def crash_after_the_generations_part(label):
        steps.append(label)
        if label == "synced generations/":
            raise _Crash

    monkeypatch.setattr(P, "checkpoint", crash_after_the_generations_part)
    rows = [r for r, _ in results]
    gens = [g for _, gs in results for g in gs]
    with pytest.raises(_Crash):
        store.commit(S.runs_table(rows), S.generations_table(gens))
    monkeypatch.setattr(P, "checkpoint", None)
    # The generations part was written whole, the runs part (the commit) never started.
    assert [s.split()[0] for s in steps] == ["written", "renamed", "synced"]
    assert len(list(store.generations.glob("*.parquet"))) == 1 and not list(store.runs.glob("*.parquet"))
    # So no job is stored; resume moves the uncommitted part aside, and no reader shows its rows.
    scan = store.scan(jobs_of(store_tiny))
    assert scan.status == {} and [(d.kind, d.jobs, d.reason) for d in scan.damaged] == [
        ("generations", (), "no runs part (a commit that did not finish)")]
    with pytest.raises(InputError, match="no runs in"):
        S.read_generations_table(folder)
    aside = store.repair(scan, "STAMP")
    assert [p.relative_to(aside).as_posix() for p in aside.rglob("*.parquet")] == [f"generations/{scan.damaged[0].path.name}"]
    # Written in full, the batch is stored, with its rows.
    store.commit(S.runs_table(rows), S.generations_table(gens))
    assert store.scan(jobs_of(store_tiny)).status == {GA0: "ok", GA1: "ok"} and gens_of(folder).count(GA0) == 4


def test_a_commit_is_two_atomic_writes_each_synced(folder, monkeypatch):
    store = Store(folder)
    store.scan()
    steps: list[str] = []
    monkeypatch.setattr(P, "checkpoint", steps.append)
    part = store.commit(pa.Table.from_pylist([], RUNS_SCHEMA), pa.Table.from_pylist([], GENERATIONS_SCHEMA))
    assert steps == [f"written generations/{part.name}", f"renamed generations/{part.name}", "synced generations/",
                     f"written runs/{part.name}", f"renamed runs/{part.name}", "synced runs/"]
    assert store.parts[part.name] == part and part.jobs == () and part.runs == P.stat_of(store.runs / part.name)


def test_generations_parts_without_their_runs_part_are_never_read(store_tiny, folder):
    names = split_parts(folder)
    store = Store(folder)
    ga1 = names[jobs_of(store_tiny).index(GA1)]
    (store.runs / ga1).unlink()
    shutil.copyfile(store.generations / names[jobs_of(store_tiny).index(GA0)], store.generations / "zzz.parquet")
    assert gens_of(folder).count(GA0) == 4 and GA1 not in gens_of(folder) and len(gens_of(folder)) == 4
    # The pandas reader says the same.
    assert set(S.read_generations(folder).job_id) == {GA0}
    # Resume: both are uncommitted generations parts, moved aside; GA1 is rerun.
    scan = store.scan(jobs_of(store_tiny))
    assert GA1 not in scan.status and len(scan.status) == 5
    assert sorted((d.kind, d.path.name, d.reason) for d in scan.damaged) == sorted(
        [("generations", n, "no runs part (a commit that did not finish)") for n in (ga1, "zzz.parquet")])


def test_a_sound_folder_scans_as_stored_with_each_jobs_status(store_tiny, folder):
    store = Store(folder)
    jobs = jobs_of(store_tiny)
    scan = store.scan(jobs)
    assert scan.status == {j: "ok" for j in jobs} and scan.damaged == [] and scan.read == 0 and scan.fresh
    # A failed row is a stored result: its status is read back.
    job = load_suite(str(store_tiny[0])).jobs()[0]
    shutil.rmtree(folder / "runs")
    shutil.rmtree(folder / "generations")
    store.prepare()
    store.parts = {}
    store.write_job(failed_row(job, "ValueError: no"), [])
    scan = store.scan(jobs)
    assert scan.status == {job.job_id: "failed"} and scan.read == 1 and not scan.fresh
    # Temp files of interrupted writes are not parts; a fresh folder has nothing.
    (store.runs / ".a.parquet.abc.tmp").write_bytes(b"half")
    (store.runs / ".b.parquet").write_bytes(b"half")
    assert store.scan(jobs).damaged == []
    fresh = Store(folder / "nothing").scan(jobs)
    assert fresh.status == {} and fresh.damaged == [] and fresh.parts == {}


def test_jobs_of_another_suite_and_jobs_stored_twice(store_tiny, folder):
    store = Store(folder)
    jobs = jobs_of(store_tiny)
    (name,) = store.scan(jobs).parts
    # Jobs not asked about: their part is damaged (all its jobs rerun).
    scan = store.scan(jobs[:1])
    assert scan.status == {} and damage_of(scan) == {f"runs/{name}": (tuple(jobs), f"holds rows of {jobs[1]}, not a job of this suite")}
    # The same part under a second, later name (a copy, a second run without the lock): the copy is damaged.
    later = name.replace("Z-", "Z-~", 1)
    for d in (store.runs, store.generations):
        shutil.copyfile(d / name, d / later)
    scan = store.scan(jobs)
    assert scan.status == {j: "ok" for j in jobs} and list(scan.parts) == [name]
    assert damage_of(scan) == {f"runs/{later}": (tuple(jobs), f"holds {jobs[0]}, already stored in {name}")}
    with pytest.raises(InputError, match=f"^job {jobs[0]} is stored twice in .*: run the suite again"):
        S.read_runs_table(folder)
    store.repair(scan)
    assert runs_of(folder) == jobs
    index_agrees_of(folder)


def test_a_folder_of_per_job_parts_resumes(store_tiny, folder):
    """The layout before batches: one part per job named after it, no index.  Its parts are parts like any."""
    names = split_parts(folder)
    store = Store(folder)
    jobs = jobs_of(store_tiny)
    for job, name in zip(jobs, names):
        legacy = job.replace("/", "__") + ".parquet"
        for d in (store.runs, store.generations):
            os.replace(d / name, d / legacy)
    store.index_path.unlink()
    scan = store.scan(jobs)
    assert scan.status == {j: "ok" for j in jobs} and scan.damaged == [] and scan.read == 6
    store.repair(scan)
    index_agrees_of(folder)
    merged, part = store.compact()
    assert merged == 6 and list(store.parts) == [part.name] and part.jobs == tuple(jobs)
    assert runs_of(folder) == jobs


def test_resume_reads_no_part_while_the_index_is_fresh(store_tiny, folder, monkeypatch):
    split_parts(folder)
    opened = []
    real = P.pq.ParquetFile
    monkeypatch.setattr(P.pq, "ParquetFile", lambda path, *a, **k: opened.append(Path(path).name) or real(path, *a, **k))
    store = Store(folder)
    scan = store.scan(jobs_of(store_tiny))
    assert len(scan.status) == 6 and scan.fresh and scan.read == 0 and opened == []
    # A part rewritten in place (other size or time) is read again; the others are still trusted.
    p = store.runs / next(iter(scan.parts))
    pq.write_table(pq.read_table(p), p)
    os.utime(p, ns=(1, 1))
    scan = store.scan(jobs_of(store_tiny))
    assert scan.read == 1 and opened == [p.name, p.name] and len(scan.status) == 6 and not scan.fresh


DAMAGE = {
    "a truncated runs part": lambda s, n: (s.runs / n[0]).write_bytes((s.runs / n[0]).read_bytes()[:50]),
    "a truncated generations part": lambda s, n: (s.generations / n[1]).write_bytes(b"PAR1"),
    "a runs part deleted": lambda s, n: (s.runs / n[2]).unlink(),
    "a generations part deleted": lambda s, n: (s.generations / n[3]).unlink(),
    "a stray file": lambda s, n: (s.runs / "stray.parquet").write_bytes(b"not parquet"),
    "a copy of a part": lambda s, n: [shutil.copyfile(d / n[4], d / ("~" + n[4])) for d in (s.runs, s.generations)],
    "the index deleted": lambda s, n: s.index_path.unlink(),
    "the index garbled": lambda s, n: s.index_path.write_text("{not json"),
    "the index of another format": lambda s, n: s.index_path.write_text('{"format": "x", "parts": {}}'),
    "an index entry for a part that is gone": lambda s, n: [s._delete(n[5])],
    "a part rewritten": lambda s, n: pq.write_table(pq.read_table(s.runs / n[1]).slice(0, 0), s.runs / n[1]),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_the_index_agrees_with_the_parts_after_every_kind_of_damage(store_tiny, folder, damage):
    names = split_parts(folder)
    store = Store(folder)
    DAMAGE[damage](store, names)
    scan = store.scan(jobs_of(store_tiny))
    store.repair(scan)
    index_agrees_of(folder)
    # And it is what the next scan trusts: nothing read, the same jobs stored.
    again = Store(folder).scan(jobs_of(store_tiny))
    assert again.fresh and again.read == 0 and again.status == scan.status
    assert set(runs_of(folder)) == set(scan.status)


@pytest.mark.parametrize("text", [b"[1, 2]", b"\x93NUMPY garbled", "[1]".encode("utf-16"), b"[" * 100000 + b"]" * 100000])
def test_an_index_that_does_not_read_is_rebuilt_from_the_parts(store_tiny, folder, text):
    """A list, bytes that are not UTF-8, UTF-16, JSON nested past Python's recursion limit: none raises."""
    store = Store(folder)
    store.index_path.write_bytes(text)
    assert store.read_index() is None
    scan = store.scan(jobs_of(store_tiny))
    assert scan.read == 1 and len(scan.status) == 6 and not scan.fresh
    store.repair(scan)
    assert json.loads(store.index_path.read_text())["format"] == S.INDEX_FORMAT
    index_agrees_of(folder)


def test_compaction_merges_the_small_parts_into_one_and_is_idempotent(store_tiny, folder, capsys):
    before = content_of(folder)
    names = split_parts(folder)
    store = Store(folder)
    store.scan(jobs_of(store_tiny))
    merged, part = store.compact()
    assert merged == 6 and list(store.parts) == [part.name] and part.supersedes == tuple(sorted(names))
    assert part.jobs == tuple(jobs_of(store_tiny))  # job order
    assert sorted(p.name for p in store.runs.iterdir()) == sorted(p.name for p in store.generations.iterdir()) == [part.name]
    assert content_of(folder) == before
    index_agrees_of(folder)
    assert store.compact() == (0, None)
    # The command: the same, under the lock, with a one-line account.
    assert S.compact_folder(folder) == f"{folder}: nothing to compact (1 part, 6 jobs)"
    split_parts(folder)
    assert S.compact_folder(folder) == f"{folder}: 6 parts merged into 1; 1 part now holds 6 jobs"
    assert content_of(folder) == before
    # A big part is left as it is; only the small ones are merged.
    store.scan(jobs_of(store_tiny))
    assert store.compact(small=1) == (0, None)
    with pytest.raises(InputError, match="not a suite run folder"):
        S.compact_folder(folder / "runs")
    # Damaged parts are left for `mintet run` to deal with; the sound ones are merged.
    names = split_parts(folder)
    (folder / "runs" / names[0]).write_bytes(b"PAR1")
    assert S.compact_folder(folder) == (f"{folder}: 5 parts merged into 1; 1 part now holds 5 jobs; 1 damaged part left "
                                        "as found (mintet run moves them aside and reruns their jobs)")


def _compaction_stopped(monkeypatch, folder, jobs, stop) -> None:
    """Compact ``folder``, crashing at the first durable step for which ``stop(label)`` is true."""

    def crash(label):
        if stop(label):
            raise _Crash

    monkeypatch.setattr(P, "checkpoint", crash)
    store = Store(folder)
    store.scan(jobs)
    with pytest.raises(_Crash):
        store.compact()
    monkeypatch.setattr(P, "checkpoint", None)


def test_a_compaction_stopped_at_any_step_leaves_the_same_tables(store_tiny, folder, monkeypatch):
    """Kill points at every durable step of a compaction: wherever it stops, the readers see every job once,
    a scan finds the same stored jobs and no damage but the uncommitted part, and compacting again finishes it."""
    before = content_of(folder)
    names = split_parts(folder)
    pristine = folder.parent / "pristine"
    shutil.copytree(folder, pristine)
    steps: list[str] = []
    monkeypatch.setattr(P, "checkpoint", steps.append)
    store = Store(folder)
    store.scan(jobs_of(store_tiny))
    store.compact()
    monkeypatch.setattr(P, "checkpoint", None)
    assert len(steps) == 6 + 2 * len(names) + 1  # two atomic writes, each synced; the deletions; the index
    for k in range(1, len(steps) + 1):
        shutil.rmtree(folder)
        shutil.copytree(pristine, folder)
        seen: list[str] = []
        _compaction_stopped(monkeypatch, folder, jobs_of(store_tiny), lambda label: seen.append(label) or len(seen) == k)
        where = steps[k - 1]
        assert content_of(folder) == before, where
        scan = Store(folder).scan(jobs_of(store_tiny))
        assert scan.status == {j: "ok" for j in jobs_of(store_tiny)}, where
        # Steps 2-4: the merged generations part is there, its runs part (the commit) not yet.
        assert [d.reason for d in scan.damaged] == ["no runs part (a commit that did not finish)"] * (2 <= k <= 4), where
        # From step 5 on the merged part is committed: the parts it replaces are garbage until the last is deleted.
        assert bool(scan.superseded) == (5 <= k < len(steps) - 1), where
        assert len(scan.parts) == (len(names) if k < 5 else 1), where
        S.compact_folder(folder)
        assert content_of(folder) == before, steps[k - 1]
        assert len(Store(folder).scan(jobs_of(store_tiny)).parts) == 1, steps[k - 1]


def test_readers_skip_the_parts_a_committed_compaction_replaces(store_tiny, folder, monkeypatch):
    before = content_of(folder)
    names = split_parts(folder)

    # The merged part is committed, nothing deleted yet.
    _compaction_stopped(monkeypatch, folder, jobs_of(store_tiny), lambda label: label == "synced runs/")
    assert len(list((folder / "runs").glob("*.parquet"))) == len(names) + 1
    assert content_of(folder) == before
    scan = Store(folder).scan(jobs_of(store_tiny))
    assert scan.superseded == sorted(names) and scan.damaged == [] and len(scan.parts) == 1
    Store(folder).repair(scan)
    assert len(list((folder / "runs").glob("*.parquet"))) == 1
    index_agrees_of(folder)


def test_the_batch_writer_commits_when_old_long_or_big_enough(store_tiny, folder, monkeypatch):
    store = Store(folder)
    store.scan()
    rows = S.read_runs_table(folder).to_pylist()
    now = [100.0]
    monkeypatch.setattr(S, "time", type("T", (), {"monotonic": staticmethod(lambda: now[0])}))
    w = S.BatchWriter(store, seconds=2.0, rows=3, max_bytes=10**9)
    assert not w.due() and w.flush() is None
    w.add(rows[0], [])
    now[0] = 101.9
    assert not w.due()
    now[0] = 102.0
    assert w.due()  # two seconds old
    w.add(rows[1], [])
    w.add_tables(S.runs_table(rows[2:4]), S.generations_table([]))
    assert w.count == 4 and w.due()
    part = w.flush()
    assert part.jobs == tuple(r["job_id"] for r in rows[:4]) and w.count == 0 and not w.due() and w.commits == 1
    size = 24 * 8 + 16 * len(rows[0]["tets"]) + 200  # its points, its tets, a row
    w = S.BatchWriter(store, seconds=99, rows=99, max_bytes=size + 1)
    w.add(rows[0], [])
    assert w.bytes == size and not w.due()
    w.add(rows[1], [])
    assert w.due()


def test_the_batch_writer_writes_the_index_at_most_every_index_seconds(store_tiny, folder, monkeypatch):
    """Defaults: a batch every 2 s, 20000 jobs or 256 MiB; the index rewritten at most every 30 s."""
    import inspect

    defaults = {k: v.default for k, v in inspect.signature(S.BatchWriter).parameters.items() if k != "store"}
    assert defaults == {"seconds": 2.0, "rows": 20000, "max_bytes": 256 * 2**20, "index_seconds": 30.0}
    store = Store(folder)
    store.scan()
    rows = S.read_runs_table(folder).to_pylist()
    store.drop([r["job_id"] for r in rows])
    now = [100.0]
    monkeypatch.setattr(S, "time", type("T", (), {"monotonic": staticmethod(lambda: now[0])}))
    written = []
    monkeypatch.setattr(store, "write_index", lambda: written.append(now[0]))
    w = S.BatchWriter(store, index_seconds=30.0)
    for t, row in zip((110.0, 129.9, 130.0, 140.0), rows):
        now[0] = t
        w.add(row, [])
        w.flush()
    assert w.commits == 4 and written == [130.0]


def test_the_lock_keeps_a_second_writer_out(folder):
    a, b = Store(folder), Store(folder)
    with a.lock():
        assert (folder / ".lock").read_text() == f"{os.getpid()}\n"
        with pytest.raises(InputError, match=f"^{str(folder)!r} is in use by another mintet run or compact \\(pid {os.getpid()}\\)"):
            with b.lock():
                pass
        with pytest.raises(InputError, match="in use by another mintet run"):
            S.compact_folder(folder)
    with b.lock():  # released when the first one ended
        pass


def test_prepare_clear_and_the_manifest(folder, tmp_path):
    store = Store(folder)
    (store.runs / ".x.parquet.abc.tmp").write_bytes(b"half")
    (store.runs / "notes.txt").write_text("mine")
    (folder / "damaged").mkdir()
    assert store.read_manifest()["suite"] == "store_tiny"
    store.clear()
    assert sorted(p.name for p in store.runs.iterdir()) == ["notes.txt"]
    assert list(store.generations.iterdir()) == [] and (folder / "damaged").is_dir()
    assert store.read_manifest() is None and not store.index_path.exists() and store.parts == {}
    with pytest.raises(InputError, match="no manifest.json in"):
        S.read_manifest(folder)
    store.write_manifest({"suite": "x", "when": tmp_path})
    assert S.read_manifest(folder) == {"suite": "x", "when": str(tmp_path)}
    assert [p.name for p in folder.iterdir() if p.name.startswith(".") and p.name != ".lock"] == []
    for text, why in [(b"{not json", "Expecting property name"), (b"\x93NUMPY", "not a UTF-8 text file"),
                      (b"[" * 100000 + b"]" * 100000, "nested too deeply"), (b"[1, 2]", "not a JSON object")]:
        store.manifest_path.write_bytes(text)
        with pytest.raises(InputError, match=f"cannot read .*manifest.json.*{why}"):
            S.read_manifest(folder)
    store.prepare()
    store.prepare()  # idempotent
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(InputError, match="cannot create output folder"):
        Store(blocker / "sub").prepare()
    Store(tmp_path / "never").clear()  # nothing there: nothing to do


def test_readers_give_job_order_then_island_then_generation(store_tiny, folder):
    jobs = jobs_of(store_tiny)
    names = split_parts(folder, reverse=True)  # part names against the job order
    assert names == sorted(names, reverse=True)
    assert runs_of(folder) == jobs  # job order, not the part files' order
    store = Store(folder)
    g = store.generations / names[jobs.index(GA0)]
    t = pq.read_table(g)
    # Rows written in a scrambled order, two islands: read back sorted.
    other = t.set_column(t.schema.get_field_index("island"), "island", pa.array([1] * t.num_rows, pa.int32())).cast(t.schema)
    both = pa.concat_tables([other, t])
    pq.write_table(both.take(pa.array(list(reversed(range(both.num_rows))))), g)
    gens = S.read_generations_table(folder)
    keys = [(jobs.index(j), i, k) for j, i, k in zip(gens.column("job_id").to_pylist(), gens.column("island").to_pylist(),
                                                     gens.column("generation").to_pylist())]
    assert keys == sorted(keys) and len(keys) == 12 and gens.column_names == GENERATIONS_SCHEMA.names
    df = S.read_generations(folder)
    assert str(df.best.dtype) == "Int32" and str(df.flips_23.dtype) == "Int64"


def test_readers_of_chosen_columns(folder):
    t = S.read_runs_table(folder, columns=["best", "method"])
    assert t.column_names == ["job_index", "job_id", "method", "best"]
    df = S.read_runs(folder, columns=["best"])
    assert list(df.columns) == ["job_index", "job_id", "best"] and str(df.best.dtype) == "Int32"


def test_readers_without_generations_and_with_failed_rows(store_tiny, folder):
    store = Store(folder)
    (name,) = store.scan().parts
    store._delete(name)
    job = load_suite(str(store_tiny[0])).jobs()[0]
    store.write_job(failed_row(job, "ValueError: no"), [])
    gens = S.read_generations_table(folder)
    assert gens.num_rows == 0 and gens.schema.equals(GENERATIONS_SCHEMA)
    runs = S.read_runs(folder)
    assert str(runs.best.dtype) == "Int32" and runs.best.isna().sum() == 1 and str(runs.method_seed.dtype) == "Int64"


def test_readers_refuse_what_they_cannot_read(folder, tmp_path):
    with pytest.raises(InputError, match="no such results folder"):
        S.read_runs(tmp_path / "absent")
    (tmp_path / "empty" / "runs").mkdir(parents=True)
    with pytest.raises(InputError, match="no runs in"):
        S.read_runs(tmp_path / "empty")
    store = Store(folder)
    bad = store.runs / "zzz.parquet"
    pq.write_table(pa.table({"job_id": ["x"]}), bad)
    with pytest.raises(InputError, match="part file .*zzz.parquet' does not have the expected columns: lacks suite"):
        S.read_runs(folder)
    bad.write_bytes(b"PAR1 not really")
    with pytest.raises(InputError, match=r"corrupt part file .*zzz.parquet': .* \(mintet run with the folder's suite "
                                         r"and --out moves it aside and reruns its jobs\)$"):
        S.read_runs(folder)
    bad.unlink()
    # A temp file of an interrupted write is not a result.
    (store.runs / ".x.parquet.abc.tmp").write_bytes(b"half")
    assert len(S.read_runs(folder)) == 6


def test_readers_of_a_folder_whose_generations_were_deleted(store_tiny, folder):
    shutil.rmtree(folder / "generations")
    gens = S.read_generations_table(folder)
    assert gens.num_rows == 0 and gens.schema.equals(GENERATIONS_SCHEMA)
    assert len(runs_of(folder)) == 6


def test_a_write_that_cannot_open_its_temp_file_raises_that_error(folder, monkeypatch):
    """The clean-up after a failed write must not replace the error: the temp file was never made."""

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    store = Store(folder)
    monkeypatch.setattr(A.os, "open", full)  # where mintet.atomic creates the temp file
    with pytest.raises(OSError, match="No space left") as e:
        P.write_atomic(pa.table({"a": [1]}), store.runs / "x.parquet")
    assert e.value.errno == errno.ENOSPC
    with pytest.raises(OSError, match="No space left") as e:
        store.write_manifest({"suite": "x"})
    assert e.value.errno == errno.ENOSPC


def test_a_manifest_write_that_fails_leaves_the_old_manifest_and_no_temp_file(folder, monkeypatch):
    store = Store(folder)
    before = store.manifest_path.read_text()

    fdopen = os.fdopen

    class Half:  # the temp file mintet.atomic opens: nine characters written, then the disk is full
        def __init__(self, fd, mode, **options):
            self.fh = fdopen(fd, mode, **options)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, text):
            self.fh.write(text[:9])
            raise OSError("disk full")

    monkeypatch.setattr(A.os, "fdopen", Half)
    with pytest.raises(OSError, match="disk full"):
        store.write_manifest({"suite": "x"})
    assert store.manifest_path.read_text() == before
    assert [p.name for p in folder.iterdir() if p.name.startswith(".") and p.name != ".lock"] == []


def test_the_error_lines_name_the_cause_only(folder, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(InputError) as e:
        Store(blocker / "sub").prepare()
    assert str(e.value) == f"cannot create output folder {str(blocker / 'sub')!r}: Not a directory"
    Store(folder).manifest_path.write_text("{not json")
    with pytest.raises(InputError) as e:
        S.read_manifest(folder)
    assert str(e.value) == f"cannot read {str(folder / 'manifest.json')!r}: Expecting property name enclosed in double quotes"


def test_the_manifest_is_written_for_reading(folder):
    """One key per line in the order the runner gives them (suite first), a newline at the end."""
    store = Store(folder)
    store.write_manifest({"suite": "x", "jobs": 2, "a": [1]})
    assert store.manifest_path.read_text() == '{\n "suite": "x",\n "jobs": 2,\n "a": [\n  1\n ]\n}\n'

