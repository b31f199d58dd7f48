"""The LP master: the model's equality rows over a set of columns, solved by HiGHS.

Rows are numbered globally (0 = the volume row, 1 + the lexicographic index
of a triangle, 1 + #triangles + the index of a polygon edge's cell row) and a
master holds the rows its columns touch plus every facet and cell row.  The
master is solved by HiGHS's first-order PDLP through ``highspy`` (HiGHS's
IPX, HiPO and simplex were far slower on these degenerate LPs); ``linprog``'s
interior point is the fallback when highspy is unavailable.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import OptimizeWarning, linprog

from .model import Space

__all__ = ["FULL_COLUMNS", "PDLP_TOLERANCE", "LPResult", "build", "solve_master", "dense_dual"]

# Columns above which "auto" runs column generation instead of one master with
# every column: stabilised column generation wins from n ~ 30 on (n = 50: 6 s vs
# 25 s; n = 80: 28 s vs 180 s), the single master is simpler for tiny sets.
FULL_COLUMNS = 20_000
PDLP_TOLERANCE = 1e-4


@dataclass
class LPResult:
    status: str  # "optimal", "time limit" or "failed"
    x: np.ndarray | None  # primal values of the master's columns
    y: np.ndarray | None  # dual per used row (row 0 = volume)
    rows: np.ndarray  # global row ids of the master's rows (0 = volume, 1 + lexicographic triangle index)
    objective: float


def build(S: Space, P: np.ndarray, g: np.ndarray):
    """The equality rows of the model restricted to columns g, in CSC arrays.

    Rows are numbered globally (0 = volume row, 1 + lexicographic index of a
    triangle, 1 + #triangles + index of a polygon edge's cell row) and
    compressed to the rows the columns touch plus every facet and cell row.
    Returns (column ids, indptr, indices, data, rhs, global row ids).
    """
    if S.n_cells:
        return _build_polygonal(S, g)
    n = S.n
    Q = S.quads(g)
    a, b, c, d = Q[:, 0], Q[:, 1], Q[:, 2], Q[:, 3]
    R = np.empty((len(g), 5), dtype=np.int64)
    R[:, 0] = 0
    R[:, 1] = 1 + S.tri_index[(a * n + b) * n + c]
    R[:, 2] = 1 + S.tri_index[(a * n + b) * n + d]
    R[:, 3] = 1 + S.tri_index[(a * n + c) * n + d]
    R[:, 4] = 1 + S.tri_index[(b * n + c) * n + d]
    s = S.signs[g].astype(np.float64)
    V = np.empty((len(g), 5))
    V[:, 0] = _volumes(P, Q, S.volume)
    V[:, 1], V[:, 2], V[:, 3], V[:, 4] = s, -s, s, -s
    m_all = 1 + len(S.tri)
    rhs_all = np.zeros(m_all)
    rhs_all[0] = 1.0
    hull_rows = 1 + S.tri_index[S.hull_codes]
    rhs_all[hull_rows] = S.hull_sign
    used = np.zeros(m_all, dtype=bool)
    used[R.ravel()] = True
    used[hull_rows] = True
    used[0] = True
    new_id = np.cumsum(used) - 1
    indices = new_id[R].ravel().astype(np.int32)
    indptr = (5 * np.arange(len(g) + 1)).astype(np.int32)
    return g, indptr, indices, V.ravel(), rhs_all[used], np.flatnonzero(used)


def _build_polygonal(S: Space, g: np.ndarray):
    """:func:`build` for hulls with polygonal facets: no volume row, cell rows instead of their triangles."""
    n = S.n
    T = len(S.tri)
    Q = S.quads(g)
    a, b, c, d = Q[:, 0], Q[:, 1], Q[:, 2], Q[:, 3]
    k = len(g)
    col = np.arange(k, dtype=np.int64)
    s = S.signs[g].astype(np.float64)
    R, C, V = [], [], []
    for ti, val in ((S.tri_index[(a * n + b) * n + c], s), (S.tri_index[(a * n + b) * n + d], -s),
                    (S.tri_index[(a * n + c) * n + d], s), (S.tri_index[(b * n + c) * n + d], -s)):
        pm = S.ptri[ti]
        R.append(1 + ti[~pm])
        C.append(col[~pm])
        V.append(val[~pm])
        for j in range(3):  # a tet on a polygon triangle counts once in each of its edges' cell rows
            cr = S.tri_cells[ti[pm], j]
            m = cr >= 0
            R.append(1 + T + cr[m])
            C.append(col[pm][m])
            V.append(np.ones(int(m.sum())))
    R_, C_, V_ = np.concatenate(R), np.concatenate(C), np.concatenate(V)
    m_all = 1 + T + S.n_cells
    rhs_all = np.zeros(m_all)
    hull_rows = 1 + S.tri_index[S.hull_codes]
    rhs_all[hull_rows] = S.hull_sign
    cell_rows = 1 + T + np.arange(S.n_cells)
    rhs_all[cell_rows] = 1.0
    used = np.zeros(m_all, dtype=bool)
    used[R_] = True
    used[hull_rows] = True
    used[cell_rows] = True
    new_id = np.cumsum(used) - 1
    A = sp.csc_matrix((V_, (new_id[R_], C_)), shape=(int(used.sum()), k))
    A.sort_indices()
    return (g, A.indptr.astype(np.int32), A.indices.astype(np.int32), A.data.astype(np.float64),
            rhs_all[used], np.flatnonzero(used))


def _highs_pdlp(indptr, indices, data, rhs, time_left: float | None, tol: float):
    """PDLP through HiGHS's own Python binding (highspy); None if highspy is unavailable or refuses the model.

    ``scipy.optimize.linprog`` offers HiGHS's simplex and interior point but not
    its first-order PDLP solver, which is by far the fastest on these
    degenerate LPs (n = 50: all 230k columns in seconds; dual simplex > 5 min).
    """
    try:
        import highspy as h
    except ImportError:  # linprog's interior point is the fallback
        return None
    k = len(indptr) - 1
    m = len(rhs)
    H = h.Highs()
    H.setOptionValue("output_flag", False)
    H.setOptionValue("solver", "pdlp")
    # No presolve: it finds nothing to remove here, costs seconds, and at a time
    # limit it leaves no dual (the un-presolved PDLP iterate's dual is usable).
    H.setOptionValue("presolve", "off")
    for opt in ("pdlp_optimality_tolerance", "primal_feasibility_tolerance", "dual_feasibility_tolerance"):
        H.setOptionValue(opt, float(tol))
    if time_left is not None:
        H.setOptionValue("time_limit", max(float(time_left), 1e-3))
    lp = h.HighsLp()
    lp.num_col_ = k
    lp.num_row_ = m
    lp.col_cost_ = np.ones(k)
    lp.col_lower_ = np.zeros(k)
    lp.col_upper_ = np.ones(k)  # valid for tetrahedralizations; keeps the LP bounded
    lp.row_lower_ = rhs
    lp.row_upper_ = rhs
    lp.a_matrix_.format_ = h.MatrixFormat.kColwise
    lp.a_matrix_.start_ = indptr
    lp.a_matrix_.index_ = indices
    lp.a_matrix_.value_ = data
    lp.a_matrix_.num_col_ = k
    lp.a_matrix_.num_row_ = m
    if H.passModel(lp) == h.HighsStatus.kError:
        return None
    H.run()
    st = H.getModelStatus()
    sol = H.getSolution()
    status = {h.HighsModelStatus.kOptimal: "optimal", h.HighsModelStatus.kTimeLimit: "time limit"}.get(
        st, H.modelStatusToString(st))
    # Any dual is usable: the bound is recomputed exactly from it, whatever its quality.
    y = np.asarray(sol.row_dual) if sol.dual_valid else None
    x = np.asarray(sol.col_value) if sol.value_valid else None
    obj = float(H.getObjectiveValue()) if x is not None else float("nan")
    return status, x, y, obj


def solve_master(S: Space, P: np.ndarray, g: np.ndarray, deadline: float | None) -> tuple[np.ndarray, LPResult]:
    """min sum x over the columns g, x in [0, 1], the model's equalities; PDLP or linprog."""
    g, indptr, indices, data, rhs, rows = build(S, P, g)
    time_left = None if deadline is None else deadline - time.perf_counter()
    res = _highs_pdlp(indptr, indices, data, rhs, time_left, PDLP_TOLERANCE)
    if res is None:
        # Public fallback: linprog's interior point without crossover (central duals;
        # run_crossover is a HiGHS option linprog hands over verbatim, with a warning).
        A = sp.csc_matrix((data, indices, indptr), shape=(len(rhs), len(g)))
        opts: dict = {"run_crossover": "off"}
        if time_left is not None:
            opts["time_limit"] = max(float(time_left), 1e-3)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)
            r = linprog(np.ones(len(g)), A_eq=A, b_eq=rhs, bounds=(0, 1), method="highs-ipm", options=opts)
        status = "optimal" if r.status == 0 else ("time limit" if r.status == 1 else "failed")
        y = None if r.x is None else np.asarray(r.eqlin.marginals)
        res = (status, r.x, y, float(r.fun) if r.x is not None else float("nan"))
    status, x, y, obj = res
    return g, LPResult(status, x, y, rows, obj)


def dense_dual(S: Space, lp: LPResult, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The master's dual: a dense vector over triangle codes (volume dual folded in) and the cell duals.

    Triangle rows outside the master keep ``base`` (their dual is free there).
    """
    y = base.copy()
    T = len(S.tri)
    rows, yv = lp.rows, np.asarray(lp.y)
    tm = (rows >= 1) & (rows <= T)
    y[S.tcode[rows[tm] - 1]] = yv[tm]
    if S.volume_row and len(rows) and rows[0] == 0:
        y = y + yv[0] * S.mu
    z = np.zeros(S.n_cells)
    cm = rows > T
    z[rows[cm] - 1 - T] = yv[cm]
    return y, z


def _volumes(P: np.ndarray, Q: np.ndarray, V: float) -> np.ndarray:
    """Float tet volumes divided by the hull's (the volume row's coefficients)."""
    A = P[Q[:, 0]]
    det = np.einsum("ij,ij->i", np.cross(P[Q[:, 1]] - A, P[Q[:, 2]] - A), P[Q[:, 3]] - A)
    return np.abs(det) / 6.0 / V
