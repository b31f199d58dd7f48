"""The part pair: its schemas, rows -> tables, atomic writes, what makes a part unsound and why.

The folders come from :data:`suite_runs.STORE_TINY` (two baselines and a GA on each of two sets),
split into a part per job where a test needs several.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mintet.islands import parts as P
from mintet.islands import store as S
from mintet.islands.store import GENERATIONS_SCHEMA, RUNS_SCHEMA, Damage, Store
from suite_runs import damage_of, folder, index_agrees_of, jobs_of, runs_of, split_parts, store_tiny  # noqa: F401


def test_an_atomic_write_that_fails_leaves_nothing(folder, monkeypatch):
    store = Store(folder)
    target = store.runs / "x.parquet"

    def broken(table, fh):
        fh.write(b"PAR1 half")
        raise OSError("disk full")

    monkeypatch.setattr(P, "_write_parquet", broken)
    with pytest.raises(OSError, match="disk full"):
        P.write_atomic(pa.table({"a": [1]}), target)
    assert not target.exists() and not list(store.runs.glob(".*"))
    monkeypatch.undo()
    P.write_atomic(pa.table({"a": [1]}), target)
    assert pq.read_table(target).column("a").to_pylist() == [1] and not list(store.runs.glob(".*"))


def test_arrays_and_lists_make_the_same_tables(store_tiny, folder):
    rows = S.read_runs_table(folder).to_pylist()
    as_arrays = [dict(r, points=np.array(r["points"]), tets=np.array(r["tets"], dtype=np.int64)) for r in rows]
    as_arrays[0] = dict(as_arrays[0], points=[], tets=np.zeros((0, 4), dtype=np.int64))
    lists = [dict(r) for r in rows]
    lists[0] = dict(lists[0], points=[], tets=[])
    slow = pa.Table.from_pylist(lists, RUNS_SCHEMA)
    assert S.runs_table(as_arrays).equals(slow) and S.runs_table(lists).equals(slow)
    ragged = [dict(lists[1], points=[[1.0, 2.0, 3.0], [4.0]])]
    assert S.runs_table(ragged).column("points").to_pylist() == [[[1.0, 2.0, 3.0], [4.0]]]
    assert S.runs_table([]).num_rows == 0


def test_part_names_are_fresh_and_ordered_in_time():
    names = [P.new_name() for _ in range(50)]
    stamps = [n.split("-")[0] for n in names]
    assert len(set(names)) == 50 and stamps == sorted(stamps)
    assert all(n.endswith(".parquet") and not n.startswith(".") for n in names)


def test_each_unsound_part_is_named_with_its_reason(store_tiny, folder):
    names = dict(zip(jobs_of(store_tiny), split_parts(folder)))
    store = Store(folder)
    jobs = jobs_of(store_tiny)
    r0 = store.runs / names[jobs[0]]
    # runs: one job twice in a part.
    two = pq.read_table(r0)
    pq.write_table(pa.concat_tables([two, two]), r0)
    # runs: a column of a type that does not cast (a list for an integer).
    r2 = store.runs / names[jobs[2]]
    t = pq.read_table(r2)
    pq.write_table(t.set_column(t.schema.get_field_index("job_index"), "job_index", pa.array([[1]])), r2)
    # runs: present, but its generations part is gone.
    (store.generations / names[jobs[3]]).unlink()
    # generations: the rows of another job (of another part).
    g1, g4 = store.generations / names[jobs[1]], store.generations / names[jobs[4]]
    t1, t4 = pq.read_table(g1), pq.read_table(g4)
    assert t1.num_rows == t4.num_rows == 4
    pq.write_table(t4, g1)
    # generations: cut off.
    g5 = store.generations / names[jobs[5]]
    g5.write_bytes(g5.read_bytes()[:40])
    scan = store.scan(jobs)
    got = damage_of(scan)
    assert got.pop(f"runs/{names[jobs[0]]}") == ((jobs[0],), f"holds {jobs[0]} twice")
    jobs_r2, reason = got.pop(f"runs/{names[jobs[2]]}")
    assert jobs_r2 == (jobs[2],) and reason.startswith("wrong schema (") and "list" in reason  # (the index says)
    assert got.pop(f"runs/{names[jobs[3]]}") == ((jobs[3],), "its generations part is missing")
    assert got.pop(f"generations/{names[jobs[1]]}") == ((jobs[1],), f"holds generation rows of {jobs[4]}, a job its runs part lacks")
    jobs_g5, reason = got.pop(f"generations/{names[jobs[5]]}")
    assert jobs_g5 == (jobs[5],) and reason.startswith("unreadable (")
    assert got == {} and scan.status == {jobs[4]: "ok"}
    assert scan.damaged[0].text() == f"{scan.damaged[0].kind}/{scan.damaged[0].path.name}: {scan.damaged[0].reason}"
    # Repair: both files of each damaged part go aside, the index then agrees with what is left.
    aside = store.repair(scan, "STAMP")
    assert aside == folder / "damaged" / "STAMP"
    moved = sorted(p.relative_to(aside).as_posix() for p in aside.rglob("*.parquet"))
    assert moved == sorted([f"{k}/{names[j]}" for j in (jobs[0], jobs[1], jobs[2], jobs[5]) for k in ("runs", "generations")]
                           + [f"runs/{names[jobs[3]]}"])
    assert runs_of(folder) == [jobs[4]]
    index_agrees_of(folder)


def test_parts_of_another_layout(store_tiny, folder):
    """A nullable column missing (an older layout) reads as nulls; a required one missing is damage;
    extra columns and another column order are read as the schema."""
    names = dict(zip(jobs_of(store_tiny), split_parts(folder)))
    store = Store(folder)
    jobs = jobs_of(store_tiny)
    r0, r1, r2 = (store.runs / names[j] for j in jobs[:3])
    pq.write_table(pq.read_table(r0).drop_columns(["lower_bound", "optimum"]), r0)
    pq.write_table(pq.read_table(r1).drop_columns(["status", "suite"]), r1)
    t = pq.read_table(r2)
    pq.write_table(t.select(list(reversed(t.column_names))).append_column("extra", pa.array([1])), r2)
    scan = store.scan(jobs)
    assert damage_of(scan) == {f"runs/{names[jobs[1]]}": ((jobs[1],), "wrong schema (lacks suite, status)")}
    assert scan.status[jobs[0]] == scan.status[jobs[2]] == "ok"
    store._delete(names[jobs[1]])
    runs = S.read_runs_table(folder)
    assert runs.schema.equals(RUNS_SCHEMA, check_metadata=False)
    assert runs.column("job_id").to_pylist() == [jobs[0]] + jobs[2:]
    assert runs.column("lower_bound").null_count == runs.num_rows
    with pytest.raises(ValueError, match="^lacks suite, instance_id, n, method, island, generation$"):
        P.conformed(pa.table({"job_id": ["x"]}), GENERATIONS_SCHEMA)


RUNS_REQUIRED = ["suite", "job_index", "job_id", "instance_id", "kind", "n", "set", "method", "method_kind",
                 "params", "seed", "method_seed"]


@pytest.mark.parametrize("column", RUNS_REQUIRED)
def test_a_runs_part_without_a_key_column_is_not_trusted(store_tiny, folder, column):
    """Only columns added after the first release may be missing (they read as nulls); a part that lacks
    one of the columns every runs row has is damaged, and its jobs are rerun."""
    store = Store(folder)
    (name,) = store.scan().parts
    p = store.runs / name
    pq.write_table(pq.read_table(p).drop_columns([column]), p)
    scan = store.scan(jobs_of(store_tiny))
    assert scan.status == {}
    assert [d.text() for d in scan.damaged] == [f"runs/{name}: wrong schema (lacks {column})"]


@pytest.mark.parametrize("column", ["suite", "job_id", "instance_id", "n", "method", "island", "generation"])
def test_a_generations_part_without_a_key_column_is_not_trusted(store_tiny, folder, column):
    store = Store(folder)
    (name,) = store.scan().parts
    p = store.generations / name
    pq.write_table(pq.read_table(p).drop_columns([column]), p)
    scan = store.scan(jobs_of(store_tiny))
    assert scan.status == {}
    assert [d.text() for d in scan.damaged] == [f"generations/{name}: wrong schema (lacks {column})"]


def test_a_part_is_on_disk_before_it_gets_its_name(folder, monkeypatch):
    """flush, then fsync, then rename: after a power cut a part under its final name is whole."""
    target = Store(folder).runs / "x.parquet"
    synced = []
    real = P.os.fsync

    def spy(fd):
        synced.append(os.fstat(fd).st_size)
        real(fd)

    monkeypatch.setattr(P.os, "fsync", spy)
    P.write_atomic(pa.table({"a": list(range(100))}), target)
    assert synced == [target.stat().st_size] and synced[0] > 0


def test_first_line_of_an_error():
    assert P.first_line(ValueError("first\nsecond\n")) == "first"
    assert P.first_line(ValueError("  \n")) == "ValueError"
    assert P.first_line(KeyError()) == "KeyError"


def test_a_damage_record_is_a_value():
    d = Damage("runs", Path("runs/x.parquet"), (), "stray")
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.reason = "fine"  # type: ignore[misc]



def _generation_rows(keys: list[tuple[str, int, int]]) -> pa.Table:
    return P.generations_table([{"suite": "s", "job_id": j, "instance_id": "i", "n": 8, "method": "m", "island": isl,
                                 "generation": g, "best": 0, "worst": 0, "mean": 0.0} for j, isl, g in keys])


def test_generation_rows_sort_in_job_order_then_island_then_generation():
    """Job order is the runs' job_index (not the ids' order); rows already in order come back as they are,
    without a gather; a row of a job the runs lack is an error naming the first such job."""
    job_index = {"b": 0, "a": 1, "c": 2}
    want = [("b", 0, 0), ("b", 0, 1), ("b", 1, 0), ("a", 0, 0), ("a", 0, 2), ("a", 1, 1), ("c", 0, 5)]
    rng = np.random.default_rng(3)
    for _ in range(5):
        shuffled = [want[i] for i in rng.permutation(len(want))]
        got = P.sorted_generations(_generation_rows(shuffled), job_index)
        assert list(zip(*(got.column(c).to_pylist() for c in ("job_id", "island", "generation")))) == want
    ordered = _generation_rows(want)
    assert P.sorted_generations(ordered, job_index) is ordered
    empty = _generation_rows([])
    assert P.sorted_generations(empty, job_index).num_rows == 0
    with pytest.raises(KeyError, match="'x'"):
        P.sorted_generations(_generation_rows([("b", 0, 0), ("x", 0, 0), ("y", 0, 0), ("z", 0, 1)]), job_index)


def test_a_write_interrupted_inside_the_parquet_writers_close_leaves_no_writer_to_fail_later(folder, monkeypatch,
                                                                                              capsys):
    """A Ctrl-C inside ParquetWriter.close (seen once in CI, in the interrupted-run test) left the writer open;
    collected later, it wrote to the closed temporary file: 'Exception ignored ... write to closed file'."""
    import gc

    import pyarrow.parquet as pq

    target = Store(folder).runs / "x.parquet"
    close = pq.ParquetWriter.close
    calls = []

    def interrupted(self):
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        close(self)
    monkeypatch.setattr(pq.ParquetWriter, "close", interrupted)
    with pytest.raises(KeyboardInterrupt):
        P.write_atomic(pa.table({"a": list(range(100))}), target)
    gc.collect()
    assert not target.exists() and [p for p in target.parent.iterdir() if p.name.startswith(".")] == []
    assert calls == [1] and "Exception ignored" not in capsys.readouterr().err
