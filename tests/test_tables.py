"""islands.tables and ``mintet table``: the paper's table, the per-method table, their text forms.

The paper table is checked on a small synthetic runs frame whose means,
win/tie/loss counts and optimum counts are worked out by hand
(:func:`report_rows.synthetic`); the command on folders written with the real store.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from mintet.islands import tables
from mintet.errors import InputError
from report_rows import real_rows, row, run_main, store, synthetic

BIN = Path(sys.executable).parent / "mintet"


def test_paper_table_means_counts_and_paper_values():
    t = tables.paper_table(synthetic(), baseline="best")
    ours = t.xs("ours", level="row")
    # n = 10: means over the ok sets; baselines show the population best (rp 6, 4 -> 5; op 5, 7 -> 6).
    assert ours.loc[10, "sets"] == 2
    assert [ours.loc[10, c] for c in ("RP", "GA_RP random", "GA_RP ranking", "OP", "GA_OP random", "pulling",
                                      "GA_pulling random", "islands", "local search")] == [5, 3, 4, 6, 2.5, 3.5, 3, 2.5, 4]
    assert ours.loc[10, "optimum"] is None  # known for one of the two sets only
    assert [ours.loc[15, c] for c in ("RP", "GA_RP ranking", "OP", "pulling", "optimum")] == [10, 5, 12, 8, 5]
    # The other baseline figure (one draw) on its own row.
    one = t.loc[(10, "one draw")]
    assert (one["RP"], one["OP"], one["pulling"]) == (9, 11, 3.5) and one["GA_RP random"] is None
    # The paper's published values (internal edges) beside ours.
    assert t.loc[(10, "paper"), "RP"] == 4.1 and t.loc[(15, "paper"), "GA_RP ranking"] == 6.7
    assert t.loc[(10, "paper"), "islands"] is None
    # W/T/L against pulling on the same set (n = 10: pulling 3, 4).
    wtl = t.xs("W/T/L vs pulling", level="row")
    assert wtl.loc[10, "GA_RP random"] == "1/1/0"  # 2 < 3, 4 = 4
    assert wtl.loc[10, "GA_RP ranking"] == "0/1/1"  # 3 = 3, 5 > 4
    assert wtl.loc[10, "GA_pulling random"] == "0/1/0"  # set 1 failed: not paired
    assert wtl.loc[10, "RP"] is None and wtl.loc[10, "pulling"] is None
    assert wtl.loc["all", "GA_RP random"] == "2/1/0" and wtl.loc["all", "local search"] == "0/1/2"
    assert wtl.loc["all", "GA_OP random"] == "3/0/0"
    # Sets equal to the proven optimum (n = 10: set 0 only, optimum 2; n = 15: optimum 5).
    opt = t.xs("= optimum", level="row")
    assert opt.loc[10, "GA_RP random"] == "1/1" and opt.loc[10, "RP"] == "0/1" and opt.loc[10, "optimum"] == "1/2"
    assert opt.loc[15, "GA_RP ranking"] == "1/1" and opt.loc[15, "GA_RP random"] == "0/1"
    assert opt.loc["all", "islands"] == "2/2" and opt.loc["all", "GA_RP random"] == "1/2"
    assert opt.loc["all", "optimum"] == "2/3"  # sets with a known optimum / sets


def test_unit_and_baseline_conventions():
    runs = synthetic()
    e, t = tables.paper_table(runs, "edges", baseline="best"), tables.paper_table(runs, unit="tets", baseline="best")
    for n in (10, 15):
        for col in ("RP", "GA_RP random", "pulling", "islands"):
            assert t.loc[(n, "ours"), col] == e.loc[(n, "ours"), col] + n - 3
        assert math.isclose(t.loc[(n, "paper"), "OP"], e.loc[(n, "paper"), "OP"] + n - 3)
    assert t.loc[(15, "ours"), "optimum"] == 5 + 12
    assert t.loc[(10, "W/T/L vs pulling"), "GA_RP random"] == "1/1/0"  # counts do not change
    one = tables.paper_table(runs, baseline="one")
    assert (one.loc[(10, "ours"), "RP"], one.loc[(10, "ours"), "OP"]) == (9, 11)
    assert one.loc[(10, "best of population"), "OP"] == 6
    suite = tables.paper_table(runs, baseline="suite")  # rp: population best, op: one draw
    assert (suite.loc[(10, "ours"), "RP"], suite.loc[(10, "ours"), "OP"]) == (5, 11)
    text = tables.render(t)
    assert text.splitlines()[0] == "paper-table: Chen-Hsieh-Wang table vs ours, in tetrahedra (t = e + n - 3); baselines: best of population"
    assert "baseline_best" in text and "one draw" in text
    csv = tables.render(e, "csv")
    back = pd.read_csv(__import__("io").StringIO(csv), comment="#")
    assert list(back.columns[:4]) == ["n", "row", "sets", "RP"] and back.iloc[0]["RP"] == "5"
    with pytest.raises(InputError):
        tables.paper_table(runs, unit="faces")


def test_generic_table_and_mixed_suites():
    rows = [row(10, 0, "ga_rp_random", 0, suite="known-optimum", kind="stacked", optimum=0),
            row(10, 1, "ga_rp_random", 1, suite="known-optimum", kind="stacked", optimum=0),
            row(8, 0, "islands", 1, suite="known-optimum", kind="bi-umbrella", optimum=1)]
    runs = pd.DataFrame(rows)
    t = tables.table(runs)
    assert t.attrs["layout"] == "methods"
    assert t.loc[("stacked", 10, "mean"), "ga_rp_random"] == 0.5
    assert t.loc[("stacked", 10, "= optimum"), "ga_rp_random"] == "1/2"
    assert t.loc[("bi-umbrella", 8, "mean"), "optimum"] == 1
    assert tables.render(t).startswith("known-optimum: mean best per method, in internal edges (e)")
    runs.loc[0, "suite"] = "smoke"
    with pytest.raises(InputError, match="mix several suites"):
        tables.table(runs)


def test_table_command_and_its_errors(tmp_path, capsys):
    good = store(tmp_path / "good", real_rows())
    assert run_main(["table", str(good), "--verify", "--format", "csv"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("# paper-table:") and "verified: 2" in err
    # --verify on a corrupted folder: exit 1, one line per problem.
    rows = real_rows()
    rows[0]["tets"] = rows[0]["tets"][1:]
    bad = store(tmp_path / "bad", rows)
    assert run_main(["table", str(bad), "--verify"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and err.startswith("invalid: sphere-n10-s0/pulling")
    # No runs; a corrupt part; runs of another layout: one line, exit 2.
    (tmp_path / "empty").mkdir()
    broken = store(tmp_path / "broken", real_rows(1))
    (broken / "runs" / "zzz.parquet").write_bytes(b"PAR1 not a parquet file")
    other = tmp_path / "other"
    (other / "runs").mkdir(parents=True)
    pq.write_table(pa.table({"a": [1], "b": ["x"]}), other / "runs" / "x.parquet")
    for folder, msg in ((tmp_path / "empty", "no runs"), (broken, "corrupt part file"), (other, "expected columns")):
        assert run_main(["table", str(folder)]) == 2
        out, err = capsys.readouterr()
        assert out == "" and len(err.strip().splitlines()) == 1 and msg in err, err
    done = subprocess.run([str(BIN), "table", str(broken)], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "corrupt part file" in done.stderr


def test_the_papers_layout_is_for_the_papers_experiment_only():
    """A suite of sphere sets that names a method `pulling` (but not the paper's seven columns) gets the table
    of the methods it has, not ten columns of blanks."""
    assert tables.is_paper_layout(synthetic())
    rows = [row(10, s, m, b, b, b, index=i) for i, (s, m, b) in enumerate(
        [(0, "pulling", 4), (0, "memetic", 2), (1, "pulling", 5), (1, "memetic", 3)])]
    for r in rows:
        r["suite"], r["method_kind"] = "mine", "baseline" if r["method"] == "pulling" else "memetic"
    runs = pd.DataFrame(rows)
    assert not tables.is_paper_layout(runs)
    t = tables.table(runs)
    assert t.attrs["layout"] == "methods" and list(t.columns) == ["sets", "pulling", "memetic", "optimum"]
    assert (t.loc[("sphere", 10, "mean"), "pulling"], t.loc[("sphere", 10, "mean"), "memetic"]) == (4.5, 2.5)
    assert "–" not in tables.render(t).splitlines()[4].split("|")[4:6]


def test_a_table_of_files_has_their_total():
    rows = [row(n, 0, m, b, kind="file", suite="pieces", index=i) for i, (n, m, b) in enumerate(
        [(8, "pulling", 2), (8, "memetic", 1), (12, "pulling", 5), (12, "memetic", 3)])]
    for r, iid in zip(rows, ["a.off", "a.off", "b.off", "b.off"]):
        r["instance_id"], r["job_id"] = iid, f"{iid}/{r['method']}"
        r["method_kind"] = "baseline" if r["method"] == "pulling" else "memetic"
    runs = pd.DataFrame(rows)
    e, t = tables.table(runs), tables.table(runs, unit="tets")
    assert list(e.index) == [("file", 8, "mean"), ("file", 12, "mean"), ("file", "all", "mean")]
    assert e.loc[("file", "all", "mean"), "sets"] == 2 and e.loc[("file", "all", "mean"), "pulling"] == 3.5
    assert t.loc[("file", "all", "mean"), "memetic"] == ((1 + 5) + (3 + 9)) / 2  # each file's t = e + n - 3
    assert "Row 'file all'" in tables.render(e)
    one = pd.DataFrame(rows[:2])
    assert list(tables.table(one).index) == [("file", 8, "mean")]  # one size: its row is the total
