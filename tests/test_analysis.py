"""islands.analysis and the table / plot / show commands.

The paper table is checked on a small synthetic runs frame whose means,
win/tie/loss counts and optimum counts are worked out by hand below; the
re-verification on real pulling tetrahedralizations of sphere sets, one of
them then corrupted; the commands on folders written with the real store.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from cli.main import main
from islands import analysis
from islands.store import Store
from mintet.errors import InputError
from mintet.initializers import pulling
from mintet.points import sphere
from mintet.problem import prepare
from mintet.results import result_dict, write_json

BIN = Path(sys.executable).parent / "mintet"


# ---------------------------------------------------------------------------
# synthetic runs
# ---------------------------------------------------------------------------

_KIND = {"rp": "baseline", "op": "baseline", "pulling": "baseline", "islands": "islands",
         "local_search": "local_search", "exact": "exact"}


def _row(n, s, method, best, one=None, pop=None, best_from=None, status="ok", suite="paper-table", kind="sphere",
         optimum=None, points=None, tets=None, params=None, index=0):
    mk = _KIND.get(method, "ga")
    return {
        "suite": suite, "job_index": index, "job_id": f"{kind}-n{n}-s{s}/{method}", "instance_id": f"{kind}-n{n}-s{s}",
        "kind": kind, "n": n, "set": s, "optimum": optimum, "method": method, "method_kind": mk,
        "params": json.dumps(params or {}), "seed": "1", "method_seed": 1, "status": status,
        "error": None if status == "ok" else "boom", "best": None if status != "ok" else best,
        "tetrahedra": None if status != "ok" else best + n - 3,
        "best_from": best_from or ("search" if mk != "baseline" else "baseline_one"),
        "best_generation": 0, "generations": 0, "initial_best": best, "baseline_one": one, "baseline_best": pop,
        "seconds": 0.1, "points": points or [], "tets": tets or [],
    }


def _synthetic() -> pd.DataFrame:
    rows = []
    # n = 10, two sets.  (best, one, pop) for baselines; rp reports its population best, op/pulling one draw.
    for s, (rp, op, pull) in enumerate([((6, 8, 6), (9, 9, 5), (3, 3, 3)), ((4, 10, 4), (13, 13, 7), (4, 4, 4))]):
        rows.append(_row(10, s, "rp", rp[0], rp[1], rp[2], "baseline_best"))
        rows.append(_row(10, s, "op", op[0], op[1], op[2], "baseline_one"))
        rows.append(_row(10, s, "pulling", pull[0], pull[1], pull[2], "baseline_one"))
    ga = {"ga_rp_random": (2, 4), "ga_rp_ranking": (3, 5), "ga_op_random": (2, 3), "ga_pulling_random": (3, None),
          "islands": (2, 3), "local_search": (4, 4)}
    for m, (a, b) in ga.items():
        rows.append(_row(10, 0, m, a))
        rows.append(_row(10, 1, m, b) if b is not None else _row(10, 1, m, 0, status="failed"))
    rows.append(_row(10, 0, "exact", 2))  # proven optimum 2 on set 0
    rows.append(_row(10, 1, "exact", 0, status="failed"))  # e.g. out of time: no optimum for set 1
    # n = 15, one set.
    rows.append(_row(15, 0, "rp", 10, 14, 10, "baseline_best"))
    rows.append(_row(15, 0, "op", 20, 20, 12, "baseline_one"))
    rows.append(_row(15, 0, "pulling", 8, 8, 8, "baseline_one"))
    for m, v in {"ga_rp_random": 6, "ga_rp_ranking": 5, "ga_op_random": 7, "ga_pulling_random": 8,
                 "islands": 5, "local_search": 9, "exact": 5}.items():
        rows.append(_row(15, 0, m, v))
    for i, r in enumerate(rows):
        r["job_index"] = i
    return pd.DataFrame(rows)


def test_paper_table_means_counts_and_paper_values():
    t = analysis.paper_table(_synthetic(), baseline="best")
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
    runs = _synthetic()
    e, t = analysis.paper_table(runs, "edges", baseline="best"), analysis.paper_table(runs, unit="tets", baseline="best")
    for n in (10, 15):
        for col in ("RP", "GA_RP random", "pulling", "islands"):
            assert t.loc[(n, "ours"), col] == e.loc[(n, "ours"), col] + n - 3
        assert math.isclose(t.loc[(n, "paper"), "OP"], e.loc[(n, "paper"), "OP"] + n - 3)
    assert t.loc[(15, "ours"), "optimum"] == 5 + 12
    assert t.loc[(10, "W/T/L vs pulling"), "GA_RP random"] == "1/1/0"  # counts do not change
    one = analysis.paper_table(runs, baseline="one")
    assert (one.loc[(10, "ours"), "RP"], one.loc[(10, "ours"), "OP"]) == (9, 11)
    assert one.loc[(10, "best of population"), "OP"] == 6
    suite = analysis.paper_table(runs, baseline="suite")  # rp: population best, op: one draw
    assert (suite.loc[(10, "ours"), "RP"], suite.loc[(10, "ours"), "OP"]) == (5, 11)
    text = analysis.render(t)
    assert text.splitlines()[0] == "paper-table: Chen-Hsieh-Wang table vs ours, in tetrahedra (t = e + n - 3); baselines: best of population"
    assert "baseline_best" in text and "one draw" in text
    csv = analysis.render(e, "csv")
    back = pd.read_csv(__import__("io").StringIO(csv), comment="#")
    assert list(back.columns[:4]) == ["n", "row", "sets", "RP"] and back.iloc[0]["RP"] == "5"
    with pytest.raises(InputError):
        analysis.paper_table(runs, unit="faces")


def test_generic_table_and_mixed_suites():
    rows = [_row(10, 0, "ga_rp_random", 0, suite="known-optimum", kind="stacked", optimum=0),
            _row(10, 1, "ga_rp_random", 1, suite="known-optimum", kind="stacked", optimum=0),
            _row(8, 0, "islands", 1, suite="known-optimum", kind="bi-umbrella", optimum=1)]
    runs = pd.DataFrame(rows)
    t = analysis.table(runs)
    assert t.attrs["layout"] == "methods"
    assert t.loc[("stacked", 10, "mean"), "ga_rp_random"] == 0.5
    assert t.loc[("stacked", 10, "= optimum"), "ga_rp_random"] == "1/2"
    assert t.loc[("bi-umbrella", 8, "mean"), "optimum"] == 1
    assert analysis.render(t).startswith("known-optimum: mean best per method, in internal edges (e)")
    runs.loc[0, "suite"] = "smoke"
    with pytest.raises(InputError, match="mix several suites"):
        analysis.table(runs)


# ---------------------------------------------------------------------------
# real tetrahedralizations
# ---------------------------------------------------------------------------


def _real_rows(sets=2) -> list[dict]:
    rows = []
    for s in range(sets):
        problem = prepare(sphere(10, s))
        T = pulling(problem)
        r = _row(10, s, "pulling", T.internal_edges, T.internal_edges, T.internal_edges, "baseline_one",
                 points=problem.points.tolist(), tets=T.tet_array().tolist(), index=s)
        rows.append(r)
    return rows


def test_verify_runs_catches_a_corrupted_tetrahedralization():
    rows = _real_rows()
    assert analysis.verify_runs(pd.DataFrame(rows)) == []
    bad = [dict(r) for r in rows]
    tets = [list(t) for t in bad[1]["tets"]]
    a, b, c, d = tets[0]
    tets[0] = [a, b, c, next(v for v in range(10) if v not in (a, b, c, d))]  # one tet moved to another apex
    bad[1]["tets"] = tets
    bad[0]["tetrahedra"] += 1  # a count that no longer matches its tets
    problems = analysis.verify_runs(pd.DataFrame(bad))
    assert len(problems) == 2
    assert problems[0].startswith("sphere-n10-s0/pulling: stored tetrahedra = 11")
    assert problems[1].startswith("sphere-n10-s1/pulling: stored tetrahedralization is invalid")


def _store(folder: Path, rows: list[dict], gens: dict[str, list[dict]] | None = None) -> Path:
    st = Store(folder)
    st.prepare()
    for r in rows:
        st.write_job(r, (gens or {}).get(r["job_id"], []))
    return folder


def _run_main(argv) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def test_table_command_and_its_errors(tmp_path, capsys):
    good = _store(tmp_path / "good", _real_rows())
    assert _run_main(["table", str(good), "--verify", "--format", "csv"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("# paper-table:") and "verified: 2" in err
    # --verify on a corrupted folder: exit 1, one line per problem.
    rows = _real_rows()
    rows[0]["tets"] = rows[0]["tets"][1:]
    bad = _store(tmp_path / "bad", rows)
    assert _run_main(["table", str(bad), "--verify"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and err.startswith("invalid: sphere-n10-s0/pulling")
    # No runs; a corrupt part; runs of another layout: one line, exit 2.
    (tmp_path / "empty").mkdir()
    broken = _store(tmp_path / "broken", _real_rows(1))
    (broken / "runs" / "zzz.parquet").write_bytes(b"PAR1 not a parquet file")
    other = tmp_path / "other"
    (other / "runs").mkdir(parents=True)
    pq.write_table(pa.table({"a": [1], "b": ["x"]}), other / "runs" / "x.parquet")
    for folder, msg in ((tmp_path / "empty", "no runs"), (broken, "corrupt part file"), (other, "expected columns")):
        assert _run_main(["table", str(folder)]) == 2
        out, err = capsys.readouterr()
        assert out == "" and len(err.strip().splitlines()) == 1 and msg in err, err
    done = subprocess.run([str(BIN), "table", str(broken)], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "corrupt part file" in done.stderr


def _gen_rows(job: dict, bests: list[int], island: int = 0) -> list[dict]:
    return [{"suite": job["suite"], "job_id": job["job_id"], "instance_id": job["instance_id"], "n": job["n"],
             "method": job["method"], "island": island, "init": "rp", "generation": g, "best": b, "mean": b + 1.5,
             "worst": b + 3, "distinct": 5, "flips_23": 0, "flips_32": 0, "crossovers": 0, "migrants_in": 0,
             "seconds": 0.0} for g, b in enumerate(bests)]


def test_plot_writes_convergence_and_fig2(tmp_path, capsys):
    rows = [_row(10, 0, "ga_rp_random", 2, index=0), _row(10, 1, "ga_rp_random", 1, index=1),
            _row(10, 0, "islands", 2, index=2)]
    gens = {rows[0]["job_id"]: _gen_rows(rows[0], [5, 4, 2]), rows[1]["job_id"]: _gen_rows(rows[1], [4, 1]),
            rows[2]["job_id"]: _gen_rows(rows[2], [6, 3, 2]) + _gen_rows(rows[2], [5, 5], island=1)}
    conv = _store(tmp_path / "conv", rows, gens)
    png = tmp_path / "conv.png"
    assert _run_main(["plot", str(conv), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert "convergence" in capsys.readouterr().out
    fig2 = [_row(n, s, f"ga_rp_p{p}", (p // 10 + s) % 4, suite="paper-fig2",
                 params={"population": p, "init": "rp", "mutation": "random"})
            for n in (10, 15) for s in range(2) for p in (10, 20, 30)]
    for i, r in enumerate(fig2):
        r["job_index"] = i
    f2 = _store(tmp_path / "fig2", fig2)
    png2 = tmp_path / "fig2.png"
    assert _run_main(["plot", str(f2), "-o", str(png2)]) == 0
    assert png2.stat().st_size > 5000 and "vs population" in capsys.readouterr().out


def test_show_writes_png_and_vtu(tmp_path, capsys):
    problem = prepare(sphere(10, 3))
    T = pulling(problem)
    res = tmp_path / "r.json"
    write_json(res, result_dict(T, "pulling"))
    png, vtu = tmp_path / "t.png", tmp_path / "t.vtu"
    assert _run_main(["show", str(res), "-o", str(png), "--vtu", str(vtu)]) == 0
    out = capsys.readouterr().out
    assert f"tetrahedra={T.tetrahedra}" in out and f"internal_edges={T.internal_edges}" in out and "verified" in out
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 5000
    root = ET.parse(vtu).getroot()
    assert root.get("type") == "UnstructuredGrid"
    piece = root.find("UnstructuredGrid/Piece")
    assert int(piece.get("NumberOfPoints")) == 10 and int(piece.get("NumberOfCells")) == T.tetrahedra
    arrays = {a.get("Name"): a.text.split() for a in piece.iter("DataArray")}
    assert len(arrays["Points"]) == 30
    assert len(arrays["connectivity"]) == 4 * T.tetrahedra and set(arrays["types"]) == {"10"}
    assert arrays["offsets"][-1] == str(4 * T.tetrahedra)
    # A result without points cannot be drawn: one line, exit 2.
    (tmp_path / "np.json").write_text(json.dumps({"tets": [[0, 1, 2, 3]]}))
    assert _run_main(["show", str(tmp_path / "np.json"), "-o", str(png)]) == 2
    assert "no 'points'" in capsys.readouterr().err
