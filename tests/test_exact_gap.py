"""The anytime lower bound of exact runs: stored by the runner, read from old parts, shown as a gap in tables."""

from __future__ import annotations

import pandas as pd

from mintet.islands.store import RUNS_SCHEMA, Store, read_runs
from mintet.islands.tables import ROW_GAP, method_table, paper_table
from report_rows import row, synthetic


def _with_bounds(rows: list[dict], bounds: dict[tuple[int, int], int]) -> pd.DataFrame:
    for r in rows:
        r["lower_bound"] = bounds.get((r["n"], r["set"])) if r["method"] == "exact" and r["status"] == "ok" else None
    return pd.DataFrame(rows)


def test_the_paper_table_shows_the_gap_where_the_optimum_is_not_proven():
    rows = synthetic().to_dict("records")
    # n = 15: the exact run stopped at its time limit with best 5 and a proven bound of 3.
    for r in rows:
        if r["method"] == "exact" and r["n"] == 15:
            r["best_from"] = "time limit"
    t = paper_table(_with_bounds(rows, {(10, 0): 2, (15, 0): 3}))
    assert (15, ROW_GAP) in t.index and (10, ROW_GAP) not in t.index  # n = 10: the only exact result is proven
    assert t.loc[(15, ROW_GAP), "optimum"] == "2 (1 set)"
    assert any(note.startswith("exact gap") for note in t.attrs["notes"])
    # In tetrahedra the gap is the same number.
    assert paper_table(_with_bounds(rows, {(15, 0): 3}), unit="tets").loc[(15, ROW_GAP), "optimum"] == "2 (1 set)"


def test_the_method_table_shows_each_exact_methods_gap():
    rows = [row(40, s, "pulling", 30 + s, suite="x") for s in range(3)]
    rows += [row(40, 0, "exact", 20, best_from="optimal", suite="x"),
             row(40, 1, "exact", 22, best_from="time limit", suite="x"),
             row(40, 2, "exact", 25, best_from="time limit", suite="x")]
    t = method_table(_with_bounds(rows, {(40, 0): 20, (40, 1): 21, (40, 2): 21}))
    assert t.loc[("sphere", 40, ROW_GAP), "exact"] == "2.5 (2 sets)"  # (22 - 21 + 25 - 21) / 2
    assert t.loc[("sphere", 40, ROW_GAP), "pulling"] is None
    # No gap row where every exact result is proven.
    t = method_table(_with_bounds(rows[:4], {(40, 0): 20}))
    assert ("sphere", 40, ROW_GAP) not in t.index


def test_parts_written_before_the_lower_bound_column_still_read(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    st = Store(tmp_path)
    st.prepare()
    r = row(10, 0, "exact", 2, best_from="optimal")
    old = pa.schema([f for f in RUNS_SCHEMA if f.name != "lower_bound"])
    pq.write_table(pa.Table.from_pydict({f.name: [r.get(f.name)] for f in old}, schema=old), st.runs / "old.parquet")
    runs = read_runs(tmp_path)
    assert "lower_bound" in runs.columns and runs["lower_bound"].isna().all() and int(runs["best"].iloc[0]) == 2


def test_the_runner_stores_the_exact_lower_bound():
    from mintet.islands.runner import execute_job
    from mintet.islands.suite import expand, parse_suite

    for limit, proven in ((0, False), (60, True)):
        suite = parse_suite(f'name="gap"\n[[instances]]\nkind="sphere"\nn=[14]\n'
                            f'[methods.exact]\nkind="exact"\ntime_limit={limit}\n')
        jobs, _ = expand(suite)
        r = execute_job(jobs[0])[0]
        assert r["status"] == "ok" and (r["best_from"] == "optimal") == proven
        if proven:
            assert r["lower_bound"] == r["best"]
        else:  # no time at all: Euler's e >= 0 at least, never above the best found
            assert 0 <= r["lower_bound"] <= r["best"]
