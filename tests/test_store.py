"""The store: commit order, what resume trusts, what the readers show; each promise pinned.

A job is committed by its runs part; the generations part is written first,
so a crash between the two leaves a job that is simply not stored (its
generations part ignored by every reader, the job rerun), never a runs row
without its generation rows.  Store.scan counts a job as stored only when both
parts read back as rows of their schema for that job; each way a part can be
unsound has its reason text pinned here, and so has what move_aside moves.
tests/test_runner.py runs the same through `mintet run`; this file calls the
store directly, on the parts of one tiny suite run (its own: two baselines and a GA per set).
"""

from __future__ import annotations

import dataclasses
import errno
import os
import shutil
import textwrap
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mintet.islands import store as S
from mintet.islands.jobs import execute_job, failed_row
from mintet.islands.runner import run_suite
from mintet.islands.store import GENERATIONS_SCHEMA, RUNS_SCHEMA, Damage, Store, part_name
from mintet.islands.suite import load_suite
from mintet.errors import InputError

# Two baselines (no generation rows) and a GA (four generation rows) on each of two sets.
TINY = textwrap.dedent("""
    name = "tiny"
    seed = 5
    [ga]
    generations = 3
    population = 4
    [[instances]]
    kind = "sphere"
    n = [8]
    sets = 2
    [methods.pulling]
    kind = "baseline"
    baseline = "pulling"
    report = "one"
    [methods.ga]
    kind = "ga"
    [methods.rp]
    kind = "baseline"
    baseline = "rp"
""")
GA0, GA1 = "sphere-n8-s0/ga", "sphere-n8-s1/ga"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """(suite path, a folder holding the whole suite run in-process)."""
    d = tmp_path_factory.mktemp("tiny")
    toml = d / "tiny.toml"
    toml.write_text(TINY)
    out = d / "out"
    assert run_suite(str(toml), out, executor="local", progress=False).ran == 6
    return toml, out


@pytest.fixture
def folder(tiny, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(tiny[1], out)
    return out


def _jobs(tiny) -> list[str]:
    return [j.job_id for j in load_suite(str(tiny[0])).jobs()]


def _runs(folder) -> list[str]:
    return S.read_runs_table(folder).column("job_id").to_pylist()


def _gens(folder) -> list[str]:
    return S.read_generations_table(folder).column("job_id").to_pylist()


# ---------------------------------------------------------------------------
# the commit order
# ---------------------------------------------------------------------------


class _Crash(BaseException):
    """A crash between two writes (not an Exception: nothing may catch it)."""


def test_a_crash_between_the_two_writes_leaves_no_half_committed_job(tiny, folder, monkeypatch):
    job = next(j for j in load_suite(str(tiny[0])).jobs() if j.job_id == GA0)
    row, gens = execute_job(job)
    assert len(gens) == 4
    store = Store(folder)
    for p in (store.runs / part_name(GA0), store.generations / part_name(GA0)):
        p.unlink()
    real = S._write_atomic
    written: list[str] = []

    def crash_on_the_second(table, path):
        if written:
            raise _Crash
        written.append(path.parent.name)
        real(table, path)

    monkeypatch.setattr(S, "_write_atomic", crash_on_the_second)
    with pytest.raises(_Crash):
        store.write_job(row, gens)
    # The first write was the generations part; the runs part (the commit) never happened.
    assert written == ["generations"]
    assert (store.generations / part_name(GA0)).is_file() and not (store.runs / part_name(GA0)).exists()
    # So the job is not stored, nothing is damaged, and no reader shows its rows.
    scan = store.scan(_jobs(tiny))
    assert GA0 not in scan.status and scan.damaged == [] and len(scan.status) == 5
    assert GA0 not in _runs(folder) and GA0 not in _gens(folder) and _gens(folder).count(GA1) == 4
    # Written in full, it is stored, with its rows.
    monkeypatch.setattr(S, "_write_atomic", real)
    store.write_job(row, gens)
    assert store.scan(_jobs(tiny)).status[GA0] == "ok" and _gens(folder).count(GA0) == 4


def test_an_atomic_write_that_fails_leaves_nothing(folder, monkeypatch):
    store = Store(folder)
    target = store.runs / "x.parquet"

    def broken(table, fh):
        fh.write(b"PAR1 half")
        raise OSError("disk full")

    monkeypatch.setattr(S.pq, "write_table", broken)
    with pytest.raises(OSError, match="disk full"):
        S._write_atomic(pa.table({"a": [1]}), target)
    assert not target.exists() and not list(store.runs.glob(".*"))
    monkeypatch.undo()
    S._write_atomic(pa.table({"a": [1]}), target)
    assert pq.read_table(target).column("a").to_pylist() == [1] and not list(store.runs.glob(".*"))


def test_generations_parts_without_their_runs_part_are_never_read(tiny, folder):
    store = Store(folder)
    (store.runs / part_name(GA1)).unlink()
    shutil.copyfile(store.generations / part_name(GA0), store.generations / "zzz.parquet")
    assert _gens(folder).count(GA0) == 4 and GA1 not in _gens(folder) and len(_gens(folder)) == 4
    # The pandas reader says the same.
    assert set(S.read_generations(folder).job_id) == {GA0}
    # Resume: the orphan is no damage (its job is rerun and overwrites it); the stray one is.
    scan = store.scan(_jobs(tiny))
    assert GA1 not in scan.status
    assert [(d.kind, d.path.name, d.job_id, d.reason) for d in scan.damaged] == [
        ("generations", "zzz.parquet", None, "not a part of any job of this suite")]


# ---------------------------------------------------------------------------
# scan: every way a part can be unsound
# ---------------------------------------------------------------------------


def _damage(scan) -> dict[str, tuple[str | None, str]]:
    return {f"{d.kind}/{d.path.name}": (d.job_id, d.reason) for d in scan.damaged}


def test_a_sound_folder_scans_as_stored_with_each_jobs_status(tiny, folder):
    store = Store(folder)
    jobs = _jobs(tiny)
    scan = store.scan(jobs)
    assert scan.status == {j: "ok" for j in jobs} and scan.damaged == []
    # A failed row is a stored result: its status is read back.
    job = load_suite(str(tiny[0])).jobs()[0]
    store.write_job(failed_row(job, "ValueError: no"), [])
    assert store.scan(jobs).status[job.job_id] == "failed"
    # Jobs not asked about: their parts are strays.
    scan = store.scan(jobs[:1])
    assert list(scan.status) == jobs[:1] and len(scan.damaged) == 2 * len(jobs) - 2
    assert {d.reason for d in scan.damaged} == {"not a part of any job of this suite"}
    # Temp files of interrupted writes are not parts; a fresh folder has nothing.
    (store.runs / f".{part_name(jobs[0])}.abc.tmp").write_bytes(b"half")
    (store.runs / f".{part_name(jobs[1])}").write_bytes(b"half")
    assert store.scan(jobs).damaged == []
    fresh = Store(folder / "nothing").scan(jobs)
    assert fresh.status == {} and fresh.damaged == []


def test_each_unsound_part_is_named_with_its_reason(tiny, folder):
    store = Store(folder)
    jobs = _jobs(tiny)
    r0 = store.runs / part_name(jobs[0])
    # runs: two rows in one part.
    two = pq.read_table(r0)
    pq.write_table(pa.concat_tables([two, two]), r0)
    # runs: a column of a type that does not cast (a list for an integer).
    r2 = store.runs / part_name(jobs[2])
    t = pq.read_table(r2)
    pq.write_table(t.set_column(t.schema.get_field_index("job_index"), "job_index", pa.array([[1]])), r2)
    # runs: present, but its generations part is gone.
    (store.generations / part_name(jobs[3])).unlink()
    # generations: the rows of another job, and rows of both.
    g1, g4 = store.generations / part_name(jobs[1]), store.generations / part_name(jobs[4])
    t1, t4 = pq.read_table(g1), pq.read_table(g4)
    assert t1.num_rows == t4.num_rows == 4
    pq.write_table(t4, g1)
    pq.write_table(pa.concat_tables([t4, t1]), g4)
    # generations: cut off.
    g5 = store.generations / part_name(jobs[5])
    g5.write_bytes(g5.read_bytes()[:40])
    scan = store.scan(jobs)
    got = _damage(scan)
    assert got.pop(f"runs/{part_name(jobs[0])}") == (jobs[0], "2 rows, not one")
    job_r2, reason = got.pop(f"runs/{part_name(jobs[2])}")
    assert job_r2 == jobs[2] and reason.startswith("wrong schema (") and "list" in reason
    assert got.pop(f"runs/{part_name(jobs[3])}") == (jobs[3], "its generations part is missing")
    assert got.pop(f"generations/{part_name(jobs[1])}") == (jobs[1], f"holds rows of {jobs[4]}, not of {jobs[1]}")
    assert got.pop(f"generations/{part_name(jobs[4])}") == (jobs[4], f"holds rows of {jobs[1]}, not of {jobs[4]}")
    job_g5, reason = got.pop(f"generations/{part_name(jobs[5])}")
    assert job_g5 == jobs[5] and reason.startswith("unreadable (")
    assert got == {} and scan.status == {}
    assert scan.damaged[0].text() == f"{scan.damaged[0].kind}/{scan.damaged[0].path.name}: {scan.damaged[0].reason}"


def test_parts_of_another_layout(tiny, folder):
    """A nullable column missing (an older layout) reads as nulls; a required one missing is damage;
    extra columns and another column order are read as the schema."""
    store = Store(folder)
    jobs = _jobs(tiny)
    r0, r1, r2 = (store.runs / part_name(j) for j in jobs[:3])
    pq.write_table(pq.read_table(r0).drop_columns(["lower_bound", "optimum"]), r0)
    pq.write_table(pq.read_table(r1).drop_columns(["status", "suite"]), r1)
    t = pq.read_table(r2)
    pq.write_table(t.select(list(reversed(t.column_names))).append_column("extra", pa.array([1])), r2)
    scan = store.scan(jobs)
    assert _damage(scan) == {f"runs/{part_name(jobs[1])}": (jobs[1], "wrong schema (lacks suite, status)")}
    assert scan.status[jobs[0]] == scan.status[jobs[2]] == "ok"
    (store.runs / part_name(jobs[1])).unlink()
    runs = S.read_runs_table(folder)
    assert runs.schema.equals(RUNS_SCHEMA, check_metadata=False)
    assert runs.column("job_id").to_pylist() == [jobs[0]] + jobs[2:]
    assert runs.column("lower_bound").null_count == runs.num_rows
    with pytest.raises(ValueError, match="^lacks suite, instance_id, n, method, island, generation$"):
        S._conformed(pa.table({"job_id": ["x"]}), GENERATIONS_SCHEMA)


def test_move_aside_takes_both_parts_of_a_damaged_job_and_only_the_stray_itself(tiny, folder):
    store = Store(folder)
    jobs = _jobs(tiny)
    stray = store.runs / "stray.parquet"
    shutil.copyfile(store.runs / part_name(jobs[0]), stray)
    damaged = [Damage("runs", store.runs / part_name(jobs[1]), jobs[1], "x"),
               Damage("generations", store.generations / part_name(jobs[1]), jobs[1], "y"),  # the same job again
               Damage("runs", stray, None, "z")]
    dest = store.move_aside(damaged, "STAMP")
    assert dest == folder / "damaged" / "STAMP"
    assert sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*.parquet")) == [
        f"generations/{part_name(jobs[1])}", f"runs/{part_name(jobs[1])}", "runs/stray.parquet"]
    assert not (store.runs / part_name(jobs[1])).exists() and not (store.generations / part_name(jobs[1])).exists()
    assert not stray.exists()
    # Everything else stays.
    assert store.scan(jobs).status == {j: "ok" for j in jobs if j != jobs[1]}


# ---------------------------------------------------------------------------
# the folder: layout, clear, manifest, names
# ---------------------------------------------------------------------------


def test_prepare_clear_and_the_manifest(folder, tmp_path):
    store = Store(folder)
    (store.runs / ".x.parquet.abc.tmp").write_bytes(b"half")
    (store.runs / "notes.txt").write_text("mine")
    (folder / "damaged").mkdir()
    assert store.read_manifest()["suite"] == "tiny"
    store.clear()
    assert sorted(p.name for p in store.runs.iterdir()) == ["notes.txt"]
    assert list(store.generations.iterdir()) == [] and (folder / "damaged").is_dir()
    assert store.read_manifest() is None
    with pytest.raises(InputError, match="no manifest.json in"):
        S.read_manifest(folder)
    store.write_manifest({"suite": "x", "when": tmp_path})
    assert S.read_manifest(folder) == {"suite": "x", "when": str(tmp_path)}
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []
    store.manifest_path.write_text("{not json")
    with pytest.raises(InputError, match="cannot read .*manifest.json"):
        S.read_manifest(folder)
    store.prepare()
    store.prepare()  # idempotent
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(InputError, match="cannot create output folder"):
        Store(blocker / "sub").prepare()
    Store(tmp_path / "never").clear()  # nothing there: nothing to do


def test_part_names():
    assert part_name("sphere-n30-s3/ga_rp_random") == "sphere-n30-s3__ga_rp_random.parquet"
    assert part_name("a b/c:d.e") == "a_b__c_d.e.parquet"


# ---------------------------------------------------------------------------
# the readers
# ---------------------------------------------------------------------------


def test_readers_give_job_order_then_island_then_generation(tiny, folder):
    jobs = _jobs(tiny)
    assert _runs(folder) == jobs  # job order, not the part files' alphabetical order
    assert sorted(jobs) != jobs
    store = Store(folder)
    g = store.generations / part_name(GA0)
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


def test_readers_without_generations_and_with_failed_rows(tiny, folder):
    store = Store(folder)
    for j in (GA0, GA1):
        (store.runs / part_name(j)).unlink()
    gens = S.read_generations_table(folder)
    assert gens.num_rows == 0 and gens.schema.equals(GENERATIONS_SCHEMA)
    job = load_suite(str(tiny[0])).jobs()[0]
    store.write_job(failed_row(job, "ValueError: no"), [])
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
    with pytest.raises(InputError, match="corrupt part file .*zzz.parquet"):
        S.read_runs(folder)


# ---------------------------------------------------------------------------
# second mutation run: required columns, durability, error texts
# ---------------------------------------------------------------------------

RUNS_REQUIRED = ["suite", "job_index", "job_id", "instance_id", "kind", "n", "set", "method", "method_kind",
                 "params", "seed", "method_seed"]


@pytest.mark.parametrize("column", RUNS_REQUIRED)
def test_a_runs_part_without_a_key_column_is_not_trusted(tiny, folder, column):
    """Only columns added after the first release may be missing (they read as nulls); a part that lacks
    one of the columns every runs row has is damaged, and its job is rerun."""
    store = Store(folder)
    p = store.runs / part_name(GA0)
    t = pq.read_table(p)
    pq.write_table(t.drop_columns([column]), p)
    scan = store.scan(_jobs(tiny))
    assert GA0 not in scan.status
    assert [d.text() for d in scan.damaged] == [f"runs/{p.name}: wrong schema (lacks {column})"]


@pytest.mark.parametrize("column", ["suite", "job_id", "instance_id", "n", "method", "island", "generation"])
def test_a_generations_part_without_a_key_column_is_not_trusted(tiny, folder, column):
    store = Store(folder)
    p = store.generations / part_name(GA0)
    pq.write_table(pq.read_table(p).drop_columns([column]), p)
    scan = store.scan(_jobs(tiny))
    assert GA0 not in scan.status
    assert [d.text() for d in scan.damaged][0] == f"generations/{p.name}: wrong schema (lacks {column})"


def test_a_part_is_on_disk_before_it_gets_its_name(folder, monkeypatch):
    """flush, then fsync, then rename: after a power cut a part under its final name is whole."""
    target = Store(folder).runs / "x.parquet"
    synced = []
    real = S.os.fsync

    def spy(fd):
        synced.append(os.fstat(fd).st_size)
        real(fd)

    monkeypatch.setattr(S.os, "fsync", spy)
    S._write_atomic(pa.table({"a": list(range(100))}), target)
    assert synced == [target.stat().st_size] and synced[0] > 0


def test_a_write_that_cannot_open_its_temp_file_raises_that_error(folder, monkeypatch):
    """The clean-up after a failed write must not replace the error: the temp file was never made."""

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(S, "open", full, raising=False)  # the module's open, not the builtin
    store = Store(folder)
    with pytest.raises(OSError, match="No space left") as e:
        S._write_atomic(pa.table({"a": [1]}), store.runs / "x.parquet")
    assert e.value.errno == errno.ENOSPC
    with pytest.raises(OSError, match="No space left") as e:
        store.write_manifest({"suite": "x"})
    assert e.value.errno == errno.ENOSPC


def test_a_manifest_write_that_fails_leaves_the_old_manifest_and_no_temp_file(folder, monkeypatch):
    store = Store(folder)
    before = store.manifest_path.read_text()

    def broken(obj, fh, **kwargs):
        fh.write('{"half": ')
        raise OSError("disk full")

    monkeypatch.setattr(S.json, "dump", broken)
    with pytest.raises(OSError, match="disk full"):
        store.write_manifest({"suite": "x"})
    assert store.manifest_path.read_text() == before
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []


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


def test_first_line_of_an_error():
    assert S._first_line(ValueError("first\nsecond\n")) == "first"
    assert S._first_line(ValueError("  \n")) == "ValueError"
    assert S._first_line(KeyError()) == "KeyError"


def test_a_damage_record_is_a_value():
    d = Damage("runs", Path("runs/x.parquet"), None, "stray")
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.reason = "fine"  # type: ignore[misc]


def test_readers_of_a_folder_whose_generations_were_deleted(tiny, folder):
    shutil.rmtree(folder / "generations")
    gens = S.read_generations_table(folder)
    assert gens.num_rows == 0 and gens.schema.equals(GENERATIONS_SCHEMA)
    assert len(_runs(folder)) == 6


def test_the_manifest_is_written_for_reading(folder):
    """One key per line in the order the runner gives them (suite first), a newline at the end."""
    store = Store(folder)
    store.write_manifest({"suite": "x", "jobs": 2, "a": [1]})
    assert store.manifest_path.read_text() == '{\n "suite": "x",\n "jobs": 2,\n "a": [\n  1\n ]\n}\n'


def test_readers_report_empty_and_corrupt_folders(tiny, tmp_path):
    with pytest.raises(InputError, match="no runs"):
        S.read_runs(tmp_path)
    (tmp_path / "runs").mkdir()
    for p in (tiny[1] / "runs").glob("*.parquet"):
        (tmp_path / "runs" / p.name).write_bytes(p.read_bytes())
        break
    (tmp_path / "runs" / "zzz__broken.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(InputError, match="corrupt part file .*zzz__broken"):
        S.read_runs(tmp_path)
    (tmp_path / "runs" / "zzz__broken.parquet").unlink()
    # A temp file of an interrupted write is not a result.
    (tmp_path / "runs" / ".x.parquet.abc.tmp").write_bytes(b"half")
    assert len(S.read_runs(tmp_path)) == 1

