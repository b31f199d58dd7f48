"""The MIP: HiGHS (through ``scipy.optimize.milp``) over a chosen set of columns, with a cut on the count."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, milp

from .lp import build
from .model import Model

__all__ = ["solve_mip"]


def solve_mip(M: Model, g: np.ndarray, U: int, deadline: float | None):
    """HiGHS MIP over columns g with the cut sum x <= U: (status, tets or None, dual bound).

    status is "optimal", "limit", "infeasible" (no tetrahedralization with at
    most U tets uses only these columns) or "status K"; the tets are sorted
    quads, unverified (the caller verifies them exactly).
    """
    g, indptr, indices, data, rhs, _ = build(M, g)
    time_left = None if deadline is None else deadline - time.perf_counter()
    A = sp.csc_matrix((data, indices, indptr), shape=(len(rhs), len(g)))
    opts: dict = {"mip_rel_gap": 1e-9, "presolve": True}
    if time_left is not None:
        opts["time_limit"] = max(float(time_left), 1e-3)
    k = len(g)
    cons = [LinearConstraint(A, rhs, rhs), LinearConstraint(np.ones((1, k)), -np.inf, U)]
    res = milp(np.ones(k), constraints=cons, integrality=np.ones(k), bounds=Bounds(0, 1), options=opts)
    status = {0: "optimal", 1: "limit", 2: "infeasible"}.get(res.status, f"status {res.status}")
    tets = None if res.x is None else M.quads(g[res.x > 0.5])
    dual = getattr(res, "mip_dual_bound", None)
    return status, tets, (float(dual) if dual is not None else float("nan"))
