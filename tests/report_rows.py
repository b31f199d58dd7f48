"""Runs frames and folders for the report tests: synthetic rows, real pulling results, the CLI entry.

``synthetic()`` is a small paper-table frame whose means, win/tie/loss counts
and optimum counts the table tests work out by hand; ``real_rows()`` holds
real pulling tetrahedralizations of sphere sets, so re-verification has
something true to accept; ``store()`` writes rows with the real store.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mintet.cli.main import main
from mintet.islands.store import Store
from mintet.initializers import pulling
from mintet.points import sphere
from mintet.problem import prepare

_KIND = {"rp": "baseline", "op": "baseline", "pulling": "baseline", "islands": "islands",
         "local_search": "local_search", "exact": "exact"}


def row(n, s, method, best, one=None, pop=None, best_from=None, status="ok", suite="paper-table", kind="sphere",
        optimum=None, points=None, tets=None, params=None, index=0):
    """One runs row of set s at n for ``method`` (its kind from the name); ``one``/``pop``: the baseline figures."""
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


def synthetic() -> pd.DataFrame:
    """Paper-table runs at n = 10 (two sets, some failures, an exact optimum on set 0) and n = 15 (one set)."""
    rows = []
    # n = 10, two sets.  (best, one, pop) for baselines; rp reports its population best, op/pulling one draw.
    for s, (rp, op, pull) in enumerate([((6, 8, 6), (9, 9, 5), (3, 3, 3)), ((4, 10, 4), (13, 13, 7), (4, 4, 4))]):
        rows.append(row(10, s, "rp", rp[0], rp[1], rp[2], "baseline_best"))
        rows.append(row(10, s, "op", op[0], op[1], op[2], "baseline_one"))
        rows.append(row(10, s, "pulling", pull[0], pull[1], pull[2], "baseline_one"))
    ga = {"ga_rp_random": (2, 4), "ga_rp_ranking": (3, 5), "ga_op_random": (2, 3), "ga_pulling_random": (3, None),
          "islands": (2, 3), "local_search": (4, 4)}
    for m, (a, b) in ga.items():
        rows.append(row(10, 0, m, a))
        rows.append(row(10, 1, m, b) if b is not None else row(10, 1, m, 0, status="failed"))
    rows.append(row(10, 0, "exact", 2))  # proven optimum 2 on set 0
    rows.append(row(10, 1, "exact", 0, status="failed"))  # e.g. out of time: no optimum for set 1
    # n = 15, one set.
    rows.append(row(15, 0, "rp", 10, 14, 10, "baseline_best"))
    rows.append(row(15, 0, "op", 20, 20, 12, "baseline_one"))
    rows.append(row(15, 0, "pulling", 8, 8, 8, "baseline_one"))
    for m, v in {"ga_rp_random": 6, "ga_rp_ranking": 5, "ga_op_random": 7, "ga_pulling_random": 8,
                 "islands": 5, "local_search": 9, "exact": 5}.items():
        rows.append(row(15, 0, m, v))
    for i, r in enumerate(rows):
        r["job_index"] = i
    return pd.DataFrame(rows)


def real_rows(sets=2) -> list[dict]:
    """Pulling results of sets sphere(10, s) as paper-table runs rows."""
    rows = []
    for s in range(sets):
        problem = prepare(sphere(10, s))
        T = pulling(problem)
        r = row(10, s, "pulling", T.internal_edges, T.internal_edges, T.internal_edges, "baseline_one",
                 points=problem.points.tolist(), tets=T.tet_array().tolist(), index=s)
        rows.append(r)
    return rows


def store(folder: Path, rows: list[dict], gens: dict[str, list[dict]] | None = None) -> Path:
    """A suite run folder holding ``rows`` (and their generation rows) as the runner writes them."""
    st = Store(folder)
    st.prepare()
    for r in rows:
        st.write_job(r, (gens or {}).get(r["job_id"], []))
    return folder


def run_main(argv) -> int:
    """``mintet ARGV`` in this process; its exit status."""
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def gen_rows(job: dict, bests: list[int], island: int = 0) -> list[dict]:
    """Generation rows of ``job``'s island with these bests (population mean = best + 1.5)."""
    return [{"suite": job["suite"], "job_id": job["job_id"], "instance_id": job["instance_id"], "n": job["n"],
             "method": job["method"], "island": island, "init": "rp", "generation": g, "best": b, "mean": b + 1.5,
             "worst": b + 3, "distinct": 5, "flips_23": 0, "flips_32": 0, "crossovers": 0, "migrants_in": 0,
             "seconds": 0.0} for g, b in enumerate(bests)]
