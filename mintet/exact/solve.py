"""The exact solver: incumbent, LP relaxation by column generation, exact bound, MIP.

1. Incumbent: the best of all n pullings, a few random peelings and a few
   local searches (or a given ``seed_tets``).  Euler's t >= n - 3 certifies
   it at once when it has no internal edge (stacked polytopes).
2. LP relaxation, over x in [0, 1].  The master is solved by HiGHS's
   first-order PDLP (through highspy, HiGHS's own binding;
   ``linprog``'s interior point is the fallback; HiGHS's IPX, HiPO and
   simplex took over 120 s on a master PDLP solves in 3 s).  Up to
   FULL_COLUMNS columns one master holds every column; above, or with
   ``columns="cg"``, column generation: a master over the seeds' tets and
   every tet with three hull edges, grown by the columns priced most
   negative, with in-out stabilisation -- the dual with the best exact bound
   so far is a stability centre, each round evaluates points between it and
   the master's dual exactly (a pricing scan over all C(n, 4) columns costs
   ~0.1 s at n = 100) and adds the columns most negative at both.  While the
   master still grows fast, PDLP runs to a loose tolerance and at most
   _EARLY_ITERATIONS iterations: such a dual only has to move the centre.  PDLP sees
   only the master's columns that no one-sided triangle row forces to 0
   (:func:`mintet.exact.lp.implied_zero`), the dual completed on the rest.  The
   loop stops as soon as the bound certifies the incumbent.  (Measured on sphere
   sets, load ~6 on 2 cores: n = 80 in 28 s with a master of 4% of the
   columns, where the single master took 180 s and plain column generation
   154 s; n = 100 in ~2 min.)
3. Exact bound.  Every dual y (the volume row's dual folded into the triangle
   rows through the identity vol(s)/V = sum_t A[t, s] det(t, o)/(6V)) is
   rounded to dyadic rationals Y / 2**bits; every column's reduced cost
   d_s = 1 - sum_t A[t, s] Y_t / 2**bits is computed exactly in int64, and as
   0 <= x_s <= 1 in any tetrahedralization,

       #tets = sum_t (Y_t / 2**bits) b_t + sum_s d_s x_s >= y.b + sum_s min(0, d_s),

   an exact rational.  It holds for *any* Y, so a poor dual (a time-limited
   PDLP iterate) only weakens it.  An incumbent with t tets and bound > t - 1
   is optimal: status "certified".
4. MIP, by ``scipy.optimize.milp`` with the cut sum x <= t - 1, on columns
   chosen by exact reduced-cost fixing (a solution with at most U tets uses
   only columns with d_s <= U - bound): first the nearly tight ones (a small
   MIP that usually finds an optimum, certified by step 3), then all that can
   appear in a better solution.  HiGHS proving that MIP infeasible or optimal
   gives status "optimal" (HiGHS's floating-point proof; the tets are still
   verified exactly); otherwise "time limit", with HiGHS's dual bound.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from ..certificate import Certificate
from ..chromosome import chromosome
from ..errors import InputError
from ..problem import prepare
from ..reference.tetra import Tetrahedralization
from ..reference.verify import verify
from . import pricing
from .pricing import Dual, ExactDual, Priced
from .incumbent import ANNEAL_STEPS_PER_POINT, anneal, best_seed
from .lp import FULL_COLUMNS, PDLP_TOLERANCE, Start, dual_of, solve_master
from .mip import solve_mip
from .model import check_supported, model

__all__ = ["ExactResult", "solve_exact", "STATUSES"]

STATUSES = ("certified", "optimal", "time limit")

# Scalings of a master dual tried when bounding (cheap passes; a dual slightly
# off dual-feasibility often bounds better scaled down a little).
_THETAS = (1.0, 0.999, 0.9, 0.75, 0.5)
# Points ybar + lam (y - ybar) between the stability centre and a master's dual tried each round.
_LAMBDAS = (0.7, 0.5, 0.3, 0.15)
# The scalings and points above are priced as exact combinations of two tables (the master's
# dual and the centre, rounded alike), their coefficients rounded to multiples of 2**-_SHIFT:
# one pass reads two tables instead of one per dual (at n = 1000 a table is 1.3 GB, and a
# pass over 4.1e10 subsets held two at a time).
_SHIFT = 10
# Largest MIP handed to HiGHS (columns); beyond it the result is not proven.
_MIP_MAX = 300_000
# A master optimum below t - 1 + this (PDLP's objective is accurate to ~1e-3 here)
# means the incumbent t cannot be certified: search the master for a better one,
# for at most this many seconds, and again after five more rounds if it fails
# (next round if the search had too many columns to start).
_NOT_CERTIFIABLE = 0.02
_INCUMBENT_MIP_SECONDS = 60.0
# PDLP's tolerance in the rounds that add more than _EARLY_GROWTH times the master's
# columns (PDLP_TOLERANCE afterwards, and always before convergence is declared).
_EARLY_TOLERANCE = 1e-3
_EARLY_GROWTH = 0.1
# In those rounds PDLP also stops after this many iterations: such a round's dual only has to
# move the stability centre, which the exact scan of the segment does whatever the dual's
# accuracy (measured: results/exact-scale/, "Early masters capped").
_EARLY_ITERATIONS = 300
# Up to this many 4-subsets the non-degenerate ones are counted before the solve; above,
# total_columns is C(n, 4): counting them would take an unpruned scan, which at n = 1000
# (4.1e10 subsets, several passes for a round's duals) costs most of a 30-minute budget.
_COUNT_COLUMNS = 5_000_000
# Column management: above this many master columns, those with reduced cost above
# DROP_COST at both the master's dual and the centre (and not in the LP's support) go.
_MASTER_KEEP = 40_000
_DROP_COST = 0.5
_DROP_NEAR = 0.02
# Memory of the duals one pricing pass evaluates at once (8 bytes per triangle each).
_SCAN_BYTES = 3 << 30
# Columns a column-generation round adds (the most negative at the master's dual and
# at the centre), at most 3 n^2.  Measured (results/exact-scale/, "Columns a round adds"):
# 250,000 instead of 100,000 certified n = 300 two rounds sooner, and at n = 500 the
# bound after ~30 minutes was 942 instead of 838: larger masters need more columns a round.
_COLUMNS_PER_ROUND = 250_000


@dataclass(eq=False)
class ExactResult:
    """What :func:`solve_exact` returns.

    ``status``: "certified" (the exact LP-dual bound, or Euler's t >= n - 3,
    proves ``tets`` optimal), "optimal" (HiGHS proved it; tets verified
    exactly) or "time limit" (the best tets found; not proven optimal).
    ``lower_bound``: every tetrahedralization has at least this many tets
    (the exact bound, raised by HiGHS's dual bound when a MIP ran).
    ``exact_lower_bound``: the part of it that is exact (Euler / LP dual).
    ``lp_bound``: the best exact Lagrangian bound of an LP dual, as a float:
    within PDLP's tolerance (1e-4 relative) of the LP optimum over all C(n, 4)
    columns when ``lp_converged``; nan when no LP dual was obtained (Euler
    certified first, or the time ran out).  ``certificate`` holds that dual as a
    :class:`mintet.certificate.Certificate` (README "Certificates"), which
    :func:`mintet.certificate.check` re-derives independently.
    """

    tets: np.ndarray
    tetrahedra: int
    internal_edges: int
    status: str
    lower_bound: int
    lp_bound: float
    seconds: float
    tetrahedralization: Tetrahedralization
    columns: int = 0  # columns in the (last) master LP
    total_columns: int = 0  # non-degenerate 4-subsets (all of them priced); C(n, 4) above _COUNT_COLUMNS
    exact_lower_bound: int = 0
    lp_converged: bool = False
    lp_integral: bool = False
    lp_rounds: int = 0
    mip_columns: int = 0
    mip_status: str = ""
    seed_tetrahedra: int = 0
    certificate: Certificate | None = None
    timings: dict = field(default_factory=dict)
    history: list = field(default_factory=list)  # (seconds, exact bound as a float, incumbent tets) at each rise
    interrupted: bool = False  # stopped by Ctrl-C (KeyboardInterrupt): the best found so far

    def summary(self) -> str:
        return (
            f"{self.status}: tetrahedra={self.tetrahedra} internal_edges={self.internal_edges} "
            f"lp_bound={self.lp_bound:.4f} lower_bound={self.lower_bound} ({self.seconds:.2f} s)"
        )


def solve_exact(points_or_problem, time_limit: float | None = 60, seed_tets=None, *,
                columns: str = "auto", verbose: bool = False, bound_only: bool = False,
                threads: int | None = None, executor=None, on_bound=None, warm: bool = True,
                reduce: bool = True) -> ExactResult:
    """A minimum tetrahedralization by integer programming, with an honest status.

    Contract: the returned ``tets`` always pass :func:`~mintet.reference.verify.verify`;
    ``status`` is "certified" only when an exact argument (the LP-dual bound
    of ``certificate``, or Euler's t >= n - 3) proves them optimal,
    "optimal" only when HiGHS proved it (tets still verified exactly),
    otherwise "time limit"; always ``lower_bound`` <= optimum <= ``tetrahedra``.
    ``time_limit`` (seconds, None = none) bounds the whole call, but the
    seed is always computed, and HiGHS checks its limit only now and then.
    Under a limit, or when interrupted (Ctrl-C: ``interrupted``), the best
    exact bound found so far is returned (``exact_lower_bound``, its dual in
    ``certificate``; ``history`` lists each rise of the bound).
    Column generation needs a good incumbent (it stops when the bound exceeds
    t - 1); the default one comes from pullings, peelings, local searches and
    seeded anneals (:mod:`mintet.exact.incumbent`), a small MIP over the master
    looks for a better one when the master's optimum shows the incumbent cannot
    be certified, and under a limit, when the MIPs are skipped or end without
    proof, anneals from the incumbent use the time that is left.
    ``seed_tets`` (e.g. a GA's best) joins the default incumbents (the best
    pulling / peeling).  ``columns``: "full" (one master with every column),
    "cg" (column generation) or "auto" (full up to FULL_COLUMNS columns).
    ``bound_only``: no MIP, the anytime bound of column generation only (the
    incumbent is then ``seed_tets`` or the cheap seeds).  ``threads`` (default:
    the process's cores) and ``executor`` (a
    :class:`mintet.exact.distributed.RayPricing`) run the pricing scan;
    ``on_bound(seconds, bound, tetrahedra)`` is called at each rise of the bound.
    ``warm``: start each column-generation master from the last one's
    solution (False: cold starts, the old path, kept for benchmarks).
    ``reduce``: hand PDLP only the master's columns not forced to 0 by a
    one-sided triangle row (:func:`mintet.exact.lp.implied_zero`; False: the
    whole master, the old path, kept for benchmarks).
    Polygonal hull facets and coplanar interior quadruples are modelled
    exactly (see the module docstring).  Raises InputError for invalid points,
    an invalid ``seed_tets`` or more than MAX_POINTS points.
    """
    t_start = time.perf_counter()
    problem = prepare(points_or_problem)
    if time_limit is not None and not (time_limit >= 0):
        raise InputError(f"exact: time limit must be >= 0 seconds, got {time_limit}")
    if columns not in ("auto", "full", "cg"):
        raise InputError(f"exact: columns must be auto, full or cg, got {columns!r}")
    check_supported(problem)
    n = problem.n
    timings: dict[str, float] = {}
    deadline = None if time_limit is None else t_start + float(time_limit)
    seed_arr = None
    if seed_tets is not None:
        seed_arr = np.asarray(seed_tets.tet_array() if hasattr(seed_tets, "tet_array") else seed_tets)
        verdict = verify(problem, seed_arr)
        if not verdict:
            raise InputError(f"exact: seed_tets is not a tetrahedralization of these points: {verdict.reason}")

    def remaining() -> float | None:
        return None if deadline is None else max(0.0, deadline - time.perf_counter())

    def log(msg: str) -> None:
        if verbose:
            print(f"[exact {time.perf_counter() - t_start:7.2f}s] {msg}", flush=True)

    # -- incumbent --------------------------------------------------------------
    # A bound needs columns, not the best incumbent: fewer, cheaper seeds.
    seed_best, pool = best_seed(problem, searches=3, pullings=200, anneals=3) if not bound_only else \
        best_seed(problem, searches=0 if seed_arr is not None else 1, pullings=12)
    best_T = Tetrahedralization(problem, seed_best)
    if seed_arr is not None:
        T = Tetrahedralization(problem, seed_arr)
        pool = list(T.tets) + pool
        if T.tetrahedra <= best_T.tetrahedra:
            best_T = T
    seed_count = best_T.tetrahedra
    timings["seed"] = time.perf_counter() - t_start

    def accept(tets) -> bool:
        nonlocal best_T
        if tets is None or len(tets) == 0 or len(tets) >= best_T.tetrahedra or not verify(problem, tets):
            return False
        best_T = Tetrahedralization(problem, tets)
        log(f"incumbent {best_T.tetrahedra}")
        return True

    euler = n - 3  # t = e + n - 3 >= n - 3, exactly
    # The best exact bound, the priced dual it came from (for reduced-cost fixing), its certificate's dual.
    state: dict = dict(bound=Fraction(euler), lp=None, fix=None, cert=None)
    history: list = []
    M = model(problem)

    def certified() -> bool:
        return state["bound"] > best_T.tetrahedra - 1

    def result(status: str, **kw) -> ExactResult:
        # A Ctrl-C (or the stop of mintet.exact.bound's parent) that lands while the answer is
        # assembled must not lose the bound proven until then: assemble it once more, marked
        # interrupted.  A second one abandons it, as a second Ctrl-C does anywhere.
        try:
            return assemble(status, **kw)
        except KeyboardInterrupt:
            return assemble(status, **{**kw, "interrupted": True})

    def assemble(status: str, **kw) -> ExactResult:
        tets = best_T.tet_array()
        assert verify(problem, tets), "exact: internal error, the incumbent does not verify"
        exact_lb = min(best_T.tetrahedra, math.ceil(state["bound"]))
        mip_lb = kw.pop("mip_lb", None) or 0
        lower = best_T.tetrahedra if status in ("certified", "optimal") else max(exact_lb, mip_lb)
        lpb = state["lp"]
        cert = None
        if state["cert"] is not None:  # built once, at the end
            cert = pricing.certificate_of(M, state["cert"].dual, state["cert"].bound)
        return ExactResult(
            tets=tets, tetrahedra=best_T.tetrahedra, internal_edges=best_T.internal_edges, status=status,
            lower_bound=int(lower), lp_bound=float(lpb) if lpb is not None else float("nan"),
            seconds=time.perf_counter() - t_start, tetrahedralization=best_T, exact_lower_bound=int(exact_lb),
            seed_tetrahedra=seed_count, certificate=cert, timings=timings, history=list(history), **kw)

    if certified():  # Euler: no internal edge
        return result("certified", columns=0, total_columns=0)

    valid = int(np.count_nonzero(M.signs(np.arange(M.N)))) if M.N <= _COUNT_COLUMNS else M.N
    mode = columns if columns != "auto" else ("full" if valid <= FULL_COLUMNS else "cg")

    def scan_many(duals: list[ExactDual], present=None, ks=None, threshold=None) -> list[Priced]:
        tols = [max(1, int((1 << e.bits) * 1e-9)) for e in duals]
        ks = ks or [0] * len(duals)
        out: list[Priced] = []
        step = max(1, _SCAN_BYTES // (8 * M.T))  # duals per pass: each is a dense C(n, 3) array in the scan
        for i in range(0, len(duals), step):
            out += pricing.price_many(M, duals[i:i + step], present, ks[i:i + step], tols[i:i + step], threshold,
                                      threads=threads, executor=executor)
        return out

    def scan(e: ExactDual, present=None, k: int = 0, threshold=None) -> Priced:
        return scan_many([e], present, [k], threshold)[0]

    def record(pr: Priced) -> None:
        b = pr.bound
        if state["lp"] is None or b > state["lp"]:
            state["lp"], state["fix"] = b, pr
            if b > state["bound"]:
                state["bound"] = b
                t = time.perf_counter() - t_start
                history.append((t, float(b), best_T.tetrahedra))
                if on_bound is not None:
                    on_bound(t, b, best_T.tetrahedra)
            if b > euler:
                state["cert"] = pr

    def price(dual: Dual, present=None, k: int = 0, centre: Dual | None = None, lams=()):
        """One pass over two tables, the dual and the centre rounded alike, for the round's duals
        (:func:`pricing.round_plan`: the scalings _THETAS of the dual, the points at _LAMBDAS between the
        centre and the dual, the centre).

        Returns (bound at the dual, its candidates, the best scaling, [(bound, dual) of the others], the
        centre's candidates)."""
        plan = pricing.round_plan(dual, k, _THETAS, _SHIFT, centre, lams)
        prs = pricing.price_combinations(M, plan.bases, plan.coefs, _SHIFT, present, plan.k_best, plan.tol,
                                         threads=threads, executor=executor)
        scanned[0] = prs[0].columns / M.N if M.N else 0.0
        for pr in prs:
            record(pr)
        one, nt = 1 << _SHIFT, len(_THETAS)
        best = max(range(nt), key=lambda i: prs[i].bound)  # (the first of equal bounds, as before)
        steps = [c[0] / one for c in plan.coefs[nt:nt + len(lams)]] if centre is not None else []
        others = [(prs[nt + i].bound, d) for i, d in enumerate(centre.segment(dual, steps))] if steps else []
        cand_centre = prs[-1].best if centre is not None else prs[best].best
        return prs[0].bound, prs[0].best, plan.coefs[best][0] / one, others, cand_centre

    scanned = [0.0]  # the share of the 4-subsets the last round's scan computed the signs of (not pruned)

    def near_columns(U: int, cap: bool) -> np.ndarray:
        """Columns with reduced cost at most U - bound at the best dual (all that fit a solution of <= U tets)."""
        pr = state["fix"]
        one = 1 << pr.dual.bits
        thr = U * one - pr.numerator
        return scan(pr.dual, threshold=min(thr, one // 100) if cap else thr).below

    annealed = [0]  # anneals from the incumbent so far (each its own seed)

    def anneal_incumbent(most: int | None) -> bool:
        """Anneals of doubling length from the incumbent, at most ``most`` (None: while the next fits
        in the time left); whether they found a better incumbent.

        The bound (its ceiling L) stands; an incumbent of L tets would be certified by it.  An
        anneal is the cheapest search for one: a second or two where a MIP may take its minute.
        How many fit depends on the machine's speed, like anything under a limit.
        """
        t_a, before = time.perf_counter(), best_T.tetrahedra
        steps, made, rate = ANNEAL_STEPS_PER_POINT * n, 0, None  # rate: steps a second, the last anneal's
        while not certified() and (most is None or made < most):
            left = remaining()
            if left is not None and (left <= 0 or (rate is not None and steps / rate > left)):
                break
            t0 = time.perf_counter()
            found = anneal(problem, steps, [1, annealed[0]], start=chromosome(problem, best_T.tet_array()))
            accept(found.tet_array())
            rate = steps / max(time.perf_counter() - t0, 1e-9)
            log(f"anneal {annealed[0]}: {steps} steps from the incumbent -> incumbent {best_T.tetrahedra}")
            steps, made, annealed[0] = 2 * steps, made + 1, annealed[0] + 1
        timings["anneal"] = timings.get("anneal", 0.0) + time.perf_counter() - t_a
        return best_T.tetrahedra < before

    t_lp = time.perf_counter()
    rounds = 0
    converged = False
    lp_integral = False
    x_support = np.zeros(0, dtype=np.int64)
    master_cols = 0
    interrupted = False
    try:
        # -- the LP relaxation -------------------------------------------------------
        if mode == "full" and (remaining() is None or remaining() > 0):
            g, lp = solve_master(M, M.all_columns(), deadline)
            rounds = 1
            master_cols = len(g)
            if lp.y is not None:
                b, _, _, _, _ = price(dual_of(M, lp))
                converged = lp.status == "optimal"
                log(f"lp ({lp.status}): {lp.objective:.6f} over {len(g)} columns; exact bound {float(b):.6f}")
            if lp.x is not None:
                x_support = g[lp.x > 1e-6]
                if np.all(np.abs(lp.x - np.rint(lp.x)) <= 1e-6):
                    lp_integral = accept(M.quads(g[lp.x > 0.5])) or True
        elif mode == "cg":
            # Column generation with in-out stabilisation: ybar, the dual with the best
            # exact bound so far, is the stability centre.  Each round prices the
            # master's dual y and points on the segment from ybar to y (the exact bound
            # is concave in the dual, and a compiled scan costs far less than a master),
            # moves ybar to the best of them, and adds the columns most negative at y
            # and at ybar.  Rows outside the master keep ybar's values.
            g = np.unique(M.quad_rank(np.sort(np.array(pool, dtype=np.int64), axis=1)))
            g = np.union1d(g[M.signs(g) != 0], M.rich_columns(3))
            ybar: Dual | None = None
            bbar = None
            mip_next = 0
            k_add = int(min(_COLUMNS_PER_ROUND, 3 * n * n))
            tol = _EARLY_TOLERANCE
            # Once the master grows little (the fine tolerance), PDLP starts from the last master's
            # primal and the centre's dual: such a round costs a fraction of a cold solve.  While
            # it still grows much the centre is poor and a cold start does better.
            start: Start | None = None
            while not certified():
                rem = remaining()
                if rem is not None and rem <= 0:
                    break
                t0 = time.perf_counter()
                outside = None if ybar is None else (
                    np.concatenate([1 + ybar.rows, 1 + M.T + np.arange(M.n_cells)]), np.concatenate([ybar.y, ybar.z]))
                gk, lp = solve_master(M, g, deadline, tol, start if warm and tol == PDLP_TOLERANCE else None,
                                      reduce=reduce, outside=outside,
                                      iterations=_EARLY_ITERATIONS if tol == _EARLY_TOLERANCE else None)
                t_master = time.perf_counter() - t0
                timings["master"] = timings.get("master", 0.0) + t_master
                rounds += 1
                master_cols = len(gk)
                if lp.y is None:
                    break
                if M.N > _COUNT_COLUMNS and remaining() is not None and remaining() <= 0:
                    break  # a scan cannot be stopped, and over this many columns it would overrun the limit
                t0 = time.perf_counter()
                y = dual_of(M, lp, ybar)
                b, cand, theta, others, cand_bar = price(y, g, k_add, ybar, _LAMBDAS if ybar is not None else ())
                pts = [(b, y.scaled(theta))] + others
                bt, yt = max(pts, key=lambda p: p[0])
                if bbar is None or bt > bbar:
                    bbar, ybar = bt, yt
                cand = np.union1d(cand, cand_bar)
                t_scan = time.perf_counter() - t0
                timings["pricing"] = timings.get("pricing", 0.0) + t_scan
                log(f"round {rounds}: master {len(gk)} columns ({lp.solved_columns} to PDLP, {lp.iterations} "
                    f"iterations, {t_master:.1f} s), scan {t_scan:.1f} s ({100 * scanned[0]:.1f} % of the 4-subsets "
                    f"not pruned), lp {lp.objective:.6f} ({lp.status}), "
                    f"bound {float(b):.6f}, centre {float(bbar):.6f}, new {len(cand)}")
                if lp.x is not None:
                    x_support = gk[lp.x > 1e-6]
                if lp.status == "time limit":
                    break
                # The master's optimum is at least the LP's: when it is within a hair of
                # t - 1, no dual will ever certify the incumbent t, so look for a better
                # one among the master's support and the nearly tight columns (a small MIP).
                if (not bound_only and lp.x is not None and rounds >= mip_next
                        and lp.objective < best_T.tetrahedra - 1 + _NOT_CERTIFIABLE
                        and (remaining() is None or remaining() > 0)):
                    # Two anneals from the incumbent first (a second or two; the MIP may take its minute).
                    retry = anneal_incumbent(2)  # better: the next round's bound tests it
                    if not retry:
                        U = best_T.tetrahedra - 1
                        cols = np.union1d(near_columns(U, cap=True), x_support)
                        retry = True  # too many nearly tight columns yet: the next round's dual has fewer
                        if len(cols) <= _MIP_MAX:
                            cap = time.perf_counter() + _INCUMBENT_MIP_SECONDS
                            st, tets, _ = solve_mip(M, cols, U, cap if deadline is None else min(deadline, cap))
                            retry = accept(tets)
                            log(f"incumbent mip: {len(cols)} columns -> {st}, incumbent {best_T.tetrahedra}")
                        else:
                            log(f"incumbent mip: {len(cols)} nearly tight columns, more than {_MIP_MAX}; next round")
                    mip_next = rounds + (1 if retry else 5)
                if len(cand) == 0 and tol > PDLP_TOLERANCE:
                    tol = PDLP_TOLERANCE  # converged to the loose tolerance: once more at the final one
                    continue
                if len(cand) == 0:
                    converged = True
                    break
                # While the master still changes much, a loose PDLP tolerance is enough: any
                # dual gives an exact bound, and the next round's columns move the optimum anyway.
                tol = _EARLY_TOLERANCE if len(cand) > _EARLY_GROWTH * len(g) else PDLP_TOLERANCE
                if len(gk) > _MASTER_KEEP and bbar is not None and bbar > (1 - _DROP_NEAR) * lp.objective:
                    # Column management, once the centre's bound is within _DROP_NEAR of the master's
                    # optimum (before, its reduced costs say little): drop the columns far from
                    # entering at both the master's dual and the centre (reduced cost above
                    # DROP_COST), unless the LP uses them; pricing brings back any that return.
                    far = np.ones(len(gk), dtype=bool)
                    for d in (y.scaled(theta), ybar):
                        e = pricing.round_dual(d)
                        far &= pricing.reduced_costs(M, e, gk) > int(_DROP_COST * e.one)
                    far &= ~np.isin(gk, x_support)
                    if far.any():
                        g = gk[~far]
                        log(f"dropped {int(far.sum())} columns")
                g = np.union1d(g, cand)
                if lp.x is not None:
                    # From the master's primal and the centre's dual: a master's own dual, fed
                    # back, let PDLP stop early on ever worse duals (bounds falling each round).
                    start = Start(gk, lp.x, np.concatenate([1 + ybar.rows, 1 + M.T + np.arange(M.n_cells)]),
                                  np.concatenate([ybar.y, ybar.z]))
    except KeyboardInterrupt:
        interrupted = True
    timings["lp"] = time.perf_counter() - t_lp
    info = dict(columns=int(master_cols), total_columns=int(valid), lp_converged=converged,
                lp_integral=bool(lp_integral), lp_rounds=rounds, interrupted=interrupted)
    if certified():
        return result("certified", **info)
    out_of_time = remaining() is not None and remaining() <= 0  # no scan for a MIP that cannot run
    if state["fix"] is None or bound_only or interrupted or out_of_time:
        return result("time limit", **info)

    # -- MIP over the columns that can appear in a better solution ---------------
    # Reduced-cost fixing, exact: with the dual Y / 2**bits and its bound L, any
    # tetrahedralization x has  #tets = L + sum over d_s > 0 of d_s x_s, so one with
    # at most U tets uses only columns with d_s <= U - L.
    t_mip = time.perf_counter()
    mip_status = ""
    mip_lb = None
    mip_cols = 0
    status = "time limit"
    try:
        # Stage A: the nearly tight columns (and the LP's support) -- a small MIP that
        # usually finds an optimal tetrahedralization, certified if it meets the bound.
        U = U_A = best_T.tetrahedra - 1
        tight = near_columns(U, cap=True)
        near = np.union1d(tight, x_support)
        if 0 < len(near) <= _MIP_MAX and (remaining() is None or remaining() > 0):
            st, tets, _ = solve_mip(M, near, U, deadline)
            accept(tets)
            log(f"mip A: {len(near)} columns -> {st}, incumbent {best_T.tetrahedra}")
        if certified():
            timings["mip"] = time.perf_counter() - t_mip
            return result("certified", mip_columns=len(near), mip_status="A", **info)
        # Stage B: every column that can appear in a better solution.
        U = best_T.tetrahedra - 1
        if U == U_A and len(tight) > _MIP_MAX:
            # Stage B's columns include stage A's (same U, a threshold at least as high): too many
            # already, so no scan (at n = 300 it would hold all C(n, 4) of them: 8 GB).
            sel, mip_cols = None, len(tight)
            mip_status = f"skipped (more than {mip_cols} columns)"
        else:
            sel = near_columns(U, cap=False)
            mip_cols = len(sel)
        if sel is None:
            pass
        elif mip_cols > _MIP_MAX:
            mip_status = f"skipped ({mip_cols} columns)"
        elif remaining() is None or remaining() > 0:
            st, tets, dual = solve_mip(M, sel, U, deadline)
            found = accept(tets)
            mip_status = st
            if st == "infeasible" or (st == "optimal" and found):
                status = "optimal"  # HiGHS: nothing better than the incumbent among the columns that could be
            if np.isfinite(dual):
                mip_lb = min(best_T.tetrahedra, math.ceil(dual - 1e-6))
            log(f"mip B: {mip_cols} columns -> {st}, dual bound {dual}, incumbent {best_T.tetrahedra}")
        if status != "optimal" and not certified() and deadline is not None:
            anneal_incumbent(None)  # the time the limit leaves
    except KeyboardInterrupt:
        info["interrupted"] = True
    timings["mip"] = time.perf_counter() - t_mip
    if certified():
        status = "certified"
    return result(status, mip_columns=mip_cols, mip_status=mip_status, mip_lb=mip_lb, **info)
