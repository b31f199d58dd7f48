"""The LP master: the model's equality rows over a set of columns, solved by HiGHS.

A master holds the rows its columns touch plus every facet and cell row
(row ids: :func:`build`).  The
master is solved by HiGHS's first-order PDLP through ``highspy`` (HiGHS's
IPX, HiPO and simplex were far slower on these degenerate LPs); ``linprog``'s
interior point is the fallback when highspy is unavailable.  Before the solve,
the columns a one-sided triangle row forces to 0 are set aside
(:func:`implied_zero`: more than half of a column-generation master, whose new
tets often lack a neighbour across a triangle) and after it the dual is
completed on those rows so that they price >= 0 (a presolve and its dual
postsolve, done here because HiGHS's presolve leaves PDLP no dual at a limit).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import OptimizeWarning, linprog

from .model import Model
from .pricing import Dual

__all__ = ["FULL_COLUMNS", "PDLP_TOLERANCE", "LPResult", "Start", "build", "implied_zero", "solve_master", "dual_of",
           "start_of"]

# Columns above which "auto" runs column generation instead of one master with
# every column: stabilised column generation wins from n ~ 30 on (n = 50: 6 s vs
# 25 s; n = 80: 28 s vs 180 s), the single master is simpler for tiny sets.
FULL_COLUMNS = 20_000
PDLP_TOLERANCE = 1e-4


@dataclass
class LPResult:
    status: str  # "optimal", "time limit" or "failed"
    x: np.ndarray | None  # primal values of the master's columns
    y: np.ndarray | None  # dual per master row
    rows: np.ndarray  # global row ids of the master's rows (see build)
    objective: float
    iterations: int = 0  # PDLP's iterations (0 for linprog)
    solved_columns: int = 0  # columns the LP solver saw (see solve_master's reduce)


@dataclass
class Start:
    """A starting point for PDLP in global ids: primal values of columns ``cols``, duals of rows ``rows``
    (column and row ids as :func:`build` numbers them; the others start at 0)."""

    cols: np.ndarray
    x: np.ndarray
    rows: np.ndarray
    y: np.ndarray


def start_of(g: np.ndarray, lp: LPResult) -> Start | None:
    """The master's solution (columns ``g``) as the next master's :class:`Start`; None without one."""
    if lp.x is None or lp.y is None:
        return None
    return Start(np.asarray(g), np.asarray(lp.x), np.asarray(lp.rows), np.asarray(lp.y))


def _placed(ids: np.ndarray, at: np.ndarray, values: np.ndarray) -> np.ndarray:
    """values (on sorted ``at``) placed on the sorted ``ids``; 0 where an id is not in ``at``."""
    out = np.zeros(len(ids))
    if len(at):
        j = np.minimum(np.searchsorted(at, ids), len(at) - 1)
        hit = at[j] == ids
        out[hit] = values[j[hit]]
    return out


def build(M: Model, g: np.ndarray):
    """The equality rows of the model restricted to columns g, in CSC arrays.

    Rows are numbered globally (1 + the rank of a triangle, 1 + C(n, 3) + the
    index of a polygon edge's cell row; see :class:`~mintet.exact.model.Model`)
    and compressed to the rows the columns touch plus every facet and cell
    row.  A tet on a polygon triangle counts once in each of that triangle's
    polygon-edge cell rows instead.  Returns (column ids, indptr, indices,
    data, rhs, global row ids).
    """
    g = np.asarray(g, dtype=np.int64)
    Q = M.quads(g)
    k = len(g)
    col = np.arange(k, dtype=np.int64)
    s = M.signs(g).astype(np.float64)
    T = M.T
    R, C, V = [], [], []
    for tri, val in ((Q[:, [0, 1, 2]], s), (Q[:, [0, 1, 3]], -s), (Q[:, [0, 2, 3]], s), (Q[:, [1, 2, 3]], -s)):
        ti = M.triangle_rank(tri)
        at = np.searchsorted(M.ptri_rank, ti)
        pm = (at < len(M.ptri_rank)) & (M.ptri_rank[np.minimum(at, len(M.ptri_rank) - 1)] == ti) \
            if len(M.ptri_rank) else np.zeros(k, dtype=bool)
        R.append(1 + ti[~pm])
        C.append(col[~pm])
        V.append(val[~pm])
        for j in range(3):
            cr = M.ptri_cells[at[pm], j]
            m = cr < M.n_cells
            R.append(1 + T + cr[m])
            C.append(col[pm][m])
            V.append(np.ones(int(m.sum())))
    R_, C_, V_ = np.concatenate(R), np.concatenate(C), np.concatenate(V)
    hull_rows = 1 + M.hull_rank
    cell_rows = 1 + T + np.arange(M.n_cells, dtype=np.int64)
    rows = np.unique(np.concatenate([R_, hull_rows, cell_rows]))
    rhs = np.zeros(len(rows))
    rhs[np.searchsorted(rows, hull_rows)] = M.hull_sign
    rhs[np.searchsorted(rows, cell_rows)] = 1.0
    A = sp.csc_matrix((V_, (np.searchsorted(rows, R_), C_)), shape=(len(rows), k))
    A.sort_indices()
    return g, A.indptr.astype(np.int32), A.indices.astype(np.int32), A.data.astype(np.float64), rhs, rows


def implied_zero(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray,
                 rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Columns every feasible x >= 0 sets to 0: those on a row with right-hand side 0 whose other
    columns all have the same sign, repeated until no row is left one-sided.

    Returns (pass per column, pass per row): the pass (from 0) in which a column was found zero, or
    in which a row was found one-sided; -1 for the others.  A master holds many tets on a triangle
    whose other side has no tet in it yet: PDLP gains nothing from them.

    >>> implied_zero(np.array([0, 1, 2]), np.array([0, 0]), np.array([1.0, 1.0]), np.array([0.0]))
    (array([0, 0]), array([0]))
    """
    k = len(indptr) - 1
    col = np.repeat(np.arange(k), np.diff(indptr))
    row = np.asarray(indices, dtype=np.int64)
    m = len(rhs)
    free = (rhs[row] == 0) & (data != 0)  # (a zero entry, of a coplanar 4-subset, is no side)
    col, row, pos = col[free], row[free], data[free] > 0
    cpass = np.full(k, -1, dtype=np.int64)
    rpass = np.full(m, -1, dtype=np.int64)
    for p in range(k + 1):
        on = cpass[col] < 0
        npos = np.bincount(row[on & pos], minlength=m)
        nneg = np.bincount(row[on & ~pos], minlength=m)
        bad = ((npos == 0) | (nneg == 0)) & (npos + nneg > 0)
        hit = on & bad[row]
        if not hit.any():
            break
        rpass[bad] = p
        cpass[col[hit]] = p
    return cpass, rpass


def _dual_postsolve(indptr, indices, data, y: np.ndarray, cpass: np.ndarray, rpass: np.ndarray) -> np.ndarray:
    """y (the duals of every master row) with the one-sided rows' duals moved, last pass first, just
    far enough that the columns :func:`implied_zero` removed have reduced cost >= 0 -- a dual of the
    reduced master becomes one of the whole master (the removed rows' values in ``y`` are the start)."""
    y = np.array(y, dtype=np.float64)
    col = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
    row = np.asarray(indices, dtype=np.int64)
    for p in range(int(cpass.max()), -1, -1):
        on = cpass[col] == p
        cols = col[on]
        dc = 1.0 - np.bincount(cols, weights=data[on] * y[row[on]], minlength=len(indptr) - 1)
        sel = on & (rpass[row] == p) & (data != 0)
        # Each one-sided row moves by its columns' largest deficit, in the direction that raises them.
        need = np.zeros(len(y))
        np.maximum.at(need, row[sel], np.maximum(0.0, -dc[col[sel]]))
        sign = np.zeros(len(y))
        sign[row[sel]] = np.sign(data[sel])
        y -= sign * need
    return y


def _highs_pdlp(indptr, indices, data, rhs, time_left: float | None, tol: float, start=None,
                iterations: int | None = None):
    """PDLP through HiGHS's own Python binding (highspy); None if highspy is unavailable or refuses the model.

    ``scipy.optimize.linprog`` offers HiGHS's simplex and interior point but not
    its first-order PDLP solver, which is by far the fastest on these
    degenerate LPs (n = 50: all 230k columns in seconds; dual simplex > 5 min).
    ``start`` (x, y) is PDLP's first iterate (HiGHS takes it through
    ``setSolution``): column generation's next master starts from the last
    one's solution and needs a fraction of the iterations.  ``iterations``
    caps PDLP's iterations (status "iteration limit"; the iterate's dual is
    returned like any other).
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
    # No HiGHS presolve: it costs seconds and at a time limit leaves no dual (the
    # un-presolved PDLP iterate's dual is usable); the reduction that pays here,
    # the implied-zero columns, is done before the call, with its dual postsolve.
    H.setOptionValue("presolve", "off")
    for opt in ("pdlp_optimality_tolerance", "primal_feasibility_tolerance", "dual_feasibility_tolerance"):
        H.setOptionValue(opt, float(tol))
    if time_left is not None:
        H.setOptionValue("time_limit", max(float(time_left), 1e-3))
    if iterations is not None:
        H.setOptionValue("pdlp_iteration_limit", int(iterations))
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
    if start is not None:
        sol0 = h.HighsSolution()
        sol0.col_value, sol0.row_dual = start
        sol0.col_dual = np.zeros(k)
        sol0.row_value = np.zeros(m)
        sol0.value_valid = sol0.dual_valid = True
        H.setSolution(sol0)  # a refused start only costs the cold start
    H.run()
    st = H.getModelStatus()
    sol = H.getSolution()
    status = {h.HighsModelStatus.kOptimal: "optimal", h.HighsModelStatus.kTimeLimit: "time limit",
              h.HighsModelStatus.kIterationLimit: "iteration limit"}.get(st, H.modelStatusToString(st))
    # Any dual is usable: the bound is recomputed exactly from it, whatever its quality.
    y = np.asarray(sol.row_dual) if sol.dual_valid else None
    x = np.asarray(sol.col_value) if sol.value_valid else None
    obj = float(H.getObjectiveValue()) if x is not None else float("nan")
    return status, x, y, obj, int(H.getInfo().pdlp_iteration_count)


def _without(indptr, indices, data, rhs, rows, dead):
    """The CSC arrays without the ``dead`` columns and the rows left empty; (arrays..., kept columns)."""
    keep = np.flatnonzero(~dead)
    lens = np.diff(indptr)[keep]
    take = np.repeat(indptr[keep] - np.cumsum(np.r_[0, lens[:-1]]), lens) + np.arange(int(lens.sum()))
    idx = indices[take]
    used = np.zeros(len(rhs), dtype=bool)
    used[idx] = True
    used |= rhs != 0
    renum = np.cumsum(used) - 1
    ip = np.r_[0, np.cumsum(lens)].astype(np.int32)
    return ip, renum[idx].astype(np.int32), data[take], rhs[used], rows[used], keep


def solve_master(M: Model, g: np.ndarray, deadline: float | None,
                 tol: float = PDLP_TOLERANCE, start: Start | None = None,
                 reduce: bool = True, outside: tuple[np.ndarray, np.ndarray] | None = None,
                 iterations: int | None = None) -> tuple[np.ndarray, LPResult]:
    """min sum x over the columns g, x in [0, 1], the model's equalities; PDLP (to ``tol``, from ``start``
    when given, for at most ``iterations`` iterations when given) or linprog.

    ``reduce``: PDLP sees only the columns :func:`implied_zero` leaves (the others get x = 0) and the
    rows they touch; the one-sided rows' duals start from ``outside`` ((global row ids, duals); 0 for
    rows it lacks) and are moved until the removed columns price >= 0, so the dual is one of the
    whole master."""
    g, indptr, indices, data, rhs, rows = build(M, g)
    if reduce:
        cpass, rpass = implied_zero(indptr, indices, data, rhs)
        dead = cpass >= 0
        if dead.any():
            r_ip, r_idx, r_data, r_rhs, r_rows, keep = _without(indptr, indices, data, rhs, rows, dead)
            _, lp = _solve_built(g[keep], r_ip, r_idx, r_data, r_rhs, r_rows, deadline, tol, start, iterations)
            if lp.x is not None:
                x = np.zeros(len(g))
                x[keep] = lp.x
                lp.x = x
            if lp.y is not None:
                y = _placed(rows, *outside) if outside is not None else np.zeros(len(rows))
                y[np.searchsorted(rows, r_rows)] = lp.y
                lp.y = _dual_postsolve(indptr, indices, data, y, cpass, rpass)
            lp.rows = rows
            return g, lp
    return _solve_built(g, indptr, indices, data, rhs, rows, deadline, tol, start, iterations)


def _solve_built(g, indptr, indices, data, rhs, rows, deadline, tol, start, iterations=None):
    time_left = None if deadline is None else deadline - time.perf_counter()
    x0 = None if start is None else (_placed(g, start.cols, start.x), _placed(rows, start.rows, start.y))
    res = _highs_pdlp(indptr, indices, data, rhs, time_left, tol, x0, iterations)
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
        res = (status, r.x, y, float(r.fun) if r.x is not None else float("nan"), 0)
    status, x, y, obj, its = res
    return g, LPResult(status, x, y, rows, obj, its, len(g))


def dual_of(M: Model, lp: LPResult, base: Dual | None = None) -> Dual:
    """The master's dual as a :class:`~mintet.exact.pricing.Dual`; rows outside the master keep ``base``'s values."""
    T = M.T
    rows, yv = lp.rows, np.asarray(lp.y)
    tm = (rows >= 1) & (rows <= T)
    r, y = rows[tm] - 1, yv[tm]
    if base is not None and len(base.rows):
        out = ~np.isin(base.rows, r)
        r = np.concatenate([r, base.rows[out]])
        y = np.concatenate([y, base.y[out]])
        order = np.argsort(r, kind="stable")
        r, y = r[order], y[order]
    z = np.zeros(M.n_cells)
    cm = rows > T
    z[rows[cm] - 1 - T] = yv[cm]
    return Dual(r, y, z)
