"""Re-verification of a suite run from its stored files alone.

Every ok row of ``runs/`` holds the instance's points and the best
tetrahedralization itself; :func:`verify_runs` re-derives each stored figure
from them with the exact certificate (:func:`mintet.reference.verify.verify`), so a
table built from the folder can be trusted without rerunning anything.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mintet.errors import InputError

from .frames import cell_text, checked, num, ok_runs, proven_exact

__all__ = ["verify_runs"]


def _points_array(v) -> np.ndarray | None:
    if v is None or (not isinstance(v, (list, np.ndarray))) or len(v) == 0:
        return None
    return np.array([np.asarray(p, dtype=np.float64) for p in v], dtype=np.float64)


def _tets_array(v) -> np.ndarray | None:
    if v is None or (not isinstance(v, (list, np.ndarray))) or len(v) == 0:
        return None
    return np.array([np.asarray(t, dtype=np.int64) for t in v], dtype=np.int64)


def _edge_count(tets: np.ndarray) -> int:
    edges = {(int(min(a, b)), int(max(a, b))) for t in tets.tolist() for i, a in enumerate(t) for b in t[i + 1:]}
    return len(edges)


def verify_runs(runs: pd.DataFrame) -> list[str]:
    """Re-check every ok run from the stored data alone; the problems found (empty: all good).

    For each ok row: the stored points are a valid point set of ``n`` points;
    the stored tets pass the exact certificate (:func:`mintet.reference.verify.verify`);
    ``tetrahedra`` = len(tets); ``best`` = t - n + 3 and equals the internal
    edges counted directly (tet edges minus hull edges); a baseline's ``best``
    is the figure ``best_from`` names and ``baseline_best`` <= ``baseline_one``;
    no result beats a known optimum, and a declared optimum agrees with a
    proven exact one.  Failed rows carry no result and are not checked.
    """
    from mintet.problem import prepare
    from mintet.reference.verify import verify

    checked(runs, ("job_id", "instance_id", "n", "status", "best", "tetrahedra", "points", "tets"), "runs")
    problems: list[str] = []
    declared: dict[str, int] = {}
    if "optimum" in runs.columns:
        declared = {str(i): int(o) for i, o in zip(runs["instance_id"], runs["optimum"]) if not pd.isna(o)}
    proven = {str(i): int(b.min()) for i, b in proven_exact(runs).groupby("instance_id")["best"]} if "method_kind" in runs.columns else {}
    for iid in sorted(set(declared) & set(proven)):
        if declared[iid] != proven[iid]:
            problems.append(f"{iid}: the suite declares optimum {declared[iid]} but exact proved {proven[iid]}")
    optima = {**proven, **declared}
    cache: dict[bytes, object] = {}  # the methods of one set share its points: prepare them once
    for r in ok_runs(runs).itertuples(index=False):
        d = r._asdict()
        job = str(d["job_id"])
        n = int(d["n"])
        P = _points_array(d["points"])
        if P is None:
            problems.append(f"{job}: no stored points")
            continue
        if P.ndim != 2 or P.shape[1] != 3 or len(P) != n:
            problems.append(f"{job}: stored points have shape {P.shape}, expected ({n}, 3)")
            continue
        key = P.tobytes()
        if key not in cache:
            try:
                cache[key] = prepare(P)
            except InputError as exc:
                cache[key] = exc
        problem = cache[key]
        if isinstance(problem, InputError):
            problems.append(f"{job}: stored points are not a valid point set: {problem}")
            continue
        T = _tets_array(d["tets"])
        if T is None:
            problems.append(f"{job}: no stored tetrahedralization")
            continue
        verdict = verify(problem, T)
        if not verdict:
            problems.append(f"{job}: stored tetrahedralization is invalid: {verdict.reason}")
            continue
        t = len(T)
        e = t - n + 3
        e_direct = _edge_count(T) - problem.hull_edges
        if e_direct != e:  # Euler guarantees equality for a valid one; a mismatch means a bug in verify
            problems.append(f"{job}: {t} tets but {e_direct} internal edges, not t - n + 3 = {e}")
        best, tetra = num(d["best"]), num(d["tetrahedra"])
        if tetra != t:
            problems.append(f"{job}: stored tetrahedra = {cell_text(tetra) or 'null'} but the stored tets number {t}")
        if best != e:
            problems.append(f"{job}: stored best = {cell_text(best) or 'null'} internal edges but the stored tets have {e}")
        if str(d.get("method_kind")) == "baseline":
            one, pop = num(d.get("baseline_one")), num(d.get("baseline_best"))
            src = d.get("best_from")
            if src in ("baseline_one", "baseline_best") and num(d.get(src)) != best:
                problems.append(f"{job}: best_from = {src} but {src} = {cell_text(num(d.get(src))) or 'null'} differs from best = {cell_text(best)}")
            if not (math.isnan(one) or math.isnan(pop)) and pop > one:
                problems.append(f"{job}: baseline_best = {cell_text(pop)} is worse than one draw baseline_one = {cell_text(one)}")
        iid = str(d["instance_id"])
        if iid in optima and e < optima[iid]:
            problems.append(f"{job}: {e} internal edges beats the known optimum {optima[iid]} of {iid}")
    return problems

