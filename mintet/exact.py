"""Exact minimum tetrahedralizations by integer programming, with exact certificates.

The model (De Loera, Hosten, Santos, Sturmfels: the universal polytope)
----------------------------------------------------------------------
One variable x_s in {0, 1} per non-degenerate 4-subset s of the n points (a
candidate tetrahedron).  For a triangle t = abc (a < b < c) and a tet s = t + d
let A[t, s] = orient(a, b, c, d) in {+1, -1}: the side of t that s lies on.

- every hull facet t:      sum over s containing t of x_s = 1   (written as
                           sum A[t, s] x_s = h_t, h_t = the common side sign);
- every other triangle t:  sum A[t, s] x_s = 0  (as many tets on its positive
                           side as on its negative side);
- volume:                  sum vol(s) x_s = vol(hull);
- minimise sum x_s (the number of tetrahedra).

Why the 0/1 solutions are exactly the tetrahedralizations (the points are in
convex position: every point is a vertex, so no three are collinear and no
point lies in a triangle or a tet spanned by others; coplanar interior
quadruples are allowed):

1. Let f(p) = sum x_s [p in s].  Walk between generic points of the hull's
   interior; f can only change where the path crosses a plane spanned by
   three points, at a generic point p of it.  The tets with p on their
   boundary have p in the relative interior of a face lying in that plane, so
   the jump of f is the sum over the triangles t of that plane containing p of
   (tets on t's far side - tets on its near side) = 0 by the equations.  Just
   inside a hull facet exactly one tet is present (the facet equation), so
   f = 1 almost everywhere in the hull: the chosen tets cover the hull and
   have pairwise disjoint interiors.  (This is linear in x: every real
   solution satisfies the volume equation, which is therefore redundant here;
   it is kept because it is what makes the model correct when hull facets are
   polygons, where facet triangles get no equation.)
2. Face to face: for a face F of a chosen tet and a point q in F's relative
   interior, the chosen tets containing F cover a neighbourhood of q inside
   the hull -- for a triangle, its equation gives the partner on the other
   side; for an edge, the tets around it, chained through their triangles,
   sweep a full turn (or the half-turn between two hull facets).  A chosen
   tet containing q but not F would overlap one of them.  So if q lies in two
   chosen tets, the smallest faces containing q in each are equal; hence any
   two chosen tets meet in a common face.
   Conversely every tetrahedralization satisfies all equations.

With interior coplanarities (four points on a plane through the hull) the
coplanar 4-subsets are simply not columns, and every triangle in that plane
keeps its own equation; the argument above holds unchanged.  Hull facets that
are polygons (four or more coplanar corners), which :func:`~mintet.problem.prepare`
may accept, are *not* supported here yet: :func:`solve_exact` raises
InputError for them rather than risk a wrong answer.

Algorithm
---------
The LP relaxation is solved by column generation: a restricted master LP
(``scipy.optimize.linprog``, HiGHS) over a growing set of columns, seeded with
the tets of the incumbent and of the pullings / peelings; its duals price all
C(n, 4) columns in vectorised chunks and the most negative are added.  Every
pricing pass also yields an **exact** Lagrangian lower bound: the duals (with
the volume row's dual folded into the triangle rows through the exact identity
vol(s) = sum_t A[t, s] det(t, o) / 6) are rounded to dyadic rationals
Y / 2**bits, every column's reduced cost d_s = 1 - sum_t A[t, s] Y_t / 2**bits
is computed exactly in int64, and since 0 <= x_s <= 1 in any
tetrahedralization,

    tets = sum_t (Y_t/2**bits) b_t + sum_s d_s x_s >= y.b + sum_s min(0, d_s),

an exact rational.  It holds for *any* Y, so a wrong dual can only weaken it.
If an incumbent with t tets has bound > t - 1 it is optimal: status
"certified".  Otherwise ``scipy.optimize.milp`` runs on the columns that can
appear in a better solution (reduced-cost fixing: d_s <= t - 1 - bound) with
the cut sum x <= t - 1; HiGHS proving it infeasible or optimal gives status
"optimal" (HiGHS's proof, in floating point; the tets are still verified
exactly), a time limit gives "time limit" with HiGHS's dual bound.
"""

from __future__ import annotations

import math
import time
import warnings
import weakref
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, OptimizeWarning, linprog, milp

from .errors import InputError
from .initializers import pulling, random_peeling
from .predicates import orient3d_signs, plane_signs
from .problem import Problem, prepare
from .tetra import Tetrahedralization, verify

__all__ = [
    "ExactResult",
    "DualCertificate",
    "solve_exact",
    "lagrangian_bound",
    "check_certificate",
    "STATUSES",
    "MAX_POINTS",
]

STATUSES = ("certified", "optimal", "time limit")
# C(200, 4) = 64.7M columns: a sign byte each and a few seconds per pricing pass.
MAX_POINTS = 200
# Exactness of the int64 pricing: |Y| <= 2**_MAX_BITS and bits <= _MAX_BITS keep
# every reduced cost below 2**47 and every block sum below 2**62.
_MAX_BITS = 44
_SUM_BLOCK = 1 << 15


# ---------------------------------------------------------------------------
# results and certificates
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class DualCertificate:
    """An exact lower bound on every tetrahedralization's size, checkable by anyone.

    ``numerators`` (int64, length n**3) holds Y_t for the triangle with code
    (a*n + b)*n + c, a < b < c (other entries are ignored); the dual is
    Y / 2**bits.  ``bound`` is the claimed value of :func:`lagrangian_bound`.
    """

    numerators: np.ndarray
    bits: int
    bound: Fraction


@dataclass(eq=False)
class ExactResult:
    """What :func:`solve_exact` returns.

    ``status``: "certified" (the exact LP-dual bound, or Euler's t >= n - 3,
    proves ``tets`` optimal), "optimal" (HiGHS proved it; tets verified
    exactly) or "time limit" (the best tets found; not proven optimal).
    ``lower_bound``: every tetrahedralization has at least this many tets
    (the exact bound, raised by HiGHS's dual bound when a MIP ran).
    ``exact_lower_bound``: the part of it that is exact (Euler / LP dual).
    ``lp_bound``: the best exact Lagrangian LP bound found, as a float (the LP
    optimum over all C(n, 4) columns when ``lp_converged``).
    """

    tets: np.ndarray
    tetrahedra: int
    internal_edges: int
    status: str
    lower_bound: int
    lp_bound: float
    seconds: float
    columns: int  # columns in the final restricted master LP
    total_columns: int  # non-degenerate 4-subsets (all columns priced)
    tetrahedralization: Tetrahedralization
    exact_lower_bound: int = 0
    lp_converged: bool = False
    lp_integral: bool = False
    lp_rounds: int = 0
    mip_columns: int = 0
    mip_status: str = ""
    seed_tetrahedra: int = 0
    certificate: DualCertificate | None = None
    timings: dict = field(default_factory=dict)

    def summary(self) -> str:
        return (
            f"{self.status}: tetrahedra={self.tetrahedra} internal_edges={self.internal_edges} "
            f"lp_bound={self.lp_bound:.4f} lower_bound={self.lower_bound} ({self.seconds:.2f} s)"
        )


# ---------------------------------------------------------------------------
# the column space: all 4-subsets, chunked by their smallest index
# ---------------------------------------------------------------------------


class _Space:
    """All 4-subsets of range(n) in lexicographic order, with their exact orientation signs.

    Chunk a holds the quads (a, b, c, d) with (b, c, d) running over the
    sorted triples with b > a -- a suffix of the lexicographic triple list --
    so every chunk is a few vectorised gathers.  A column's global index is
    its position in this order.
    """

    def __init__(self, problem: Problem):
        n = problem.n
        P = problem.points
        self.n = n
        tri = np.array(list(combinations(range(n), 3)), dtype=np.int64).reshape(-1, 3)
        self.tri = tri
        b, c, d = tri[:, 0], tri[:, 1], tri[:, 2]
        self.k_bc = b * n + c
        self.k_bd = b * n + d
        self.k_cd = c * n + d
        self.tcode = (b * n + c) * n + d
        self.tri_index = np.full(n**3, -1, dtype=np.int64)
        self.tri_index[self.tcode] = np.arange(len(tri))
        self.sfx = np.searchsorted(tri[:, 0], np.arange(n), side="right")
        sizes = len(tri) - self.sfx
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.N = int(self.offsets[-1])
        self.signs = np.empty(self.N, dtype=np.int8)
        for a in range(n - 3):
            lo, hi = self.offsets[a], self.offsets[a + 1]
            T = tri[self.sfx[a]:]
            q = np.column_stack([np.full(len(T), a, dtype=np.int64), T])
            self.signs[lo:hi] = orient3d_signs(P, q)
        self.valid = int(np.count_nonzero(self.signs))
        # Hull side sign h_t of each facet: every tet on it has A[t, s] = h_t.
        F = np.sort(problem.hull.facets, axis=1)
        self.hull_codes = (F[:, 0] * n + F[:, 1]) * n + F[:, 2]
        other = np.array([min(set(range(4)) - set(f)) for f in F.tolist()], dtype=np.int64)
        self.hull_sign = orient3d_signs(P, np.column_stack([F, other])).astype(np.int64)
        # mu_t = det(t, o) / (6 V): vol(s)/V = sum_t A[t, s] mu_t for every tet s, so a
        # volume-row dual y_v is the triangle dual y_v * mu (exactly, in real arithmetic).
        o = P.mean(axis=0)
        A, B, C = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
        det = np.einsum("ij,ij->i", np.cross(B - A, C - A), o - A)
        self.volume = problem.hull.volume6 / 6.0 / 8.0 ** problem.hull.shift
        self.mu = np.zeros(n**3)
        self.mu[self.tcode] = det / 6.0 / self.volume

    # -- index conversions ----------------------------------------------------
    def quads(self, g: np.ndarray) -> np.ndarray:
        """The sorted quads (k, 4) of global column indices g."""
        g = np.asarray(g, dtype=np.int64)
        a = np.searchsorted(self.offsets, g, side="right") - 1
        rows = self.sfx[a] + (g - self.offsets[a])
        return np.column_stack([a, self.tri[rows]])

    def index(self, quads: np.ndarray) -> np.ndarray:
        """Global column indices of sorted quads (k, 4)."""
        Q = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
        n = self.n
        t = self.tri_index[(Q[:, 1] * n + Q[:, 2]) * n + Q[:, 3]]
        return self.offsets[Q[:, 0]] + t - self.sfx[Q[:, 0]]

    # -- the one pass over all columns ------------------------------------------
    def scan(self, Y: np.ndarray, bits: int, present: np.ndarray | None = None, k_best: int = 0,
             tol: int = 0, threshold: int | None = None):
        """Exact reduced costs D = 2**bits * d of every column for the dual Y / 2**bits.

        Returns (sum of the negative D as a Python int, the up to ``k_best``
        columns not ``present`` with the most negative D < -tol, and -- when
        ``threshold`` is given -- every column with D <= threshold).
        """
        n = self.n
        one = np.int64(1) << np.int64(bits)
        neg_total = 0
        best_g: list[np.ndarray] = []
        best_d: list[np.ndarray] = []
        below: list[np.ndarray] = []
        nn = n * n
        for a in range(n - 3):
            lo, hi = int(self.offsets[a]), int(self.offsets[a + 1])
            s0 = int(self.sfx[a])
            base = a * nn
            s = self.signs[lo:hi].astype(np.int64)
            v = Y[base + self.k_bc[s0:]] - Y[base + self.k_bd[s0:]] + Y[base + self.k_cd[s0:]] - Y[self.tcode[s0:]]
            D = one - s * v
            D[s == 0] = np.iinfo(np.int64).max  # degenerate 4-subsets are not columns
            neg = D[D < 0]
            for i in range(0, len(neg), _SUM_BLOCK):
                neg_total += int(neg[i:i + _SUM_BLOCK].sum())
            if k_best:
                m = D < -tol
                if present is not None:
                    m &= ~present[lo:hi]
                idx = np.flatnonzero(m)
                if len(idx) > k_best:
                    idx = idx[np.argpartition(D[idx], k_best)[:k_best]]
                if len(idx):
                    best_g.append(idx + lo)
                    best_d.append(D[idx])
            if threshold is not None:
                below.append(np.flatnonzero(D <= threshold) + lo)
        cand = np.zeros(0, dtype=np.int64)
        if best_g:
            g = np.concatenate(best_g)
            d = np.concatenate(best_d)
            if len(g) > k_best:
                g = g[np.argpartition(d, k_best)[:k_best]]
            cand = np.sort(g)
        sel = np.concatenate(below) if below else np.zeros(0, dtype=np.int64)
        return neg_total, cand, sel

    def bound_numerator(self, Y: np.ndarray, bits: int, neg_total: int) -> int:
        """2**bits times the Lagrangian bound y.b + sum min(0, d), exactly."""
        return int(np.dot(self.hull_sign, Y[self.hull_codes])) + neg_total


_SPACES: "weakref.WeakKeyDictionary[Problem, _Space]" = weakref.WeakKeyDictionary()


def _space(problem: Problem) -> _Space:
    sp_ = _SPACES.get(problem)
    if sp_ is None:
        sp_ = _Space(problem)
        _SPACES[problem] = sp_
    return sp_


def lagrangian_bound(problem: Problem, numerators: np.ndarray, bits: int) -> Fraction:
    """The exact Lagrangian lower bound of the dual Y / 2**bits on every tetrahedralization's size.

    Valid for any integer vector Y (indexed by triangle code, see
    :class:`DualCertificate`): bound = sum over hull facets of h_t Y_t / 2**bits
    + sum over all non-degenerate 4-subsets of min(0, reduced cost), computed
    in exact integer arithmetic.  Raises ValueError for entries too large for
    the exact int64 evaluation (|Y| > 2**44 or bits outside 0..44).
    """
    problem = prepare(problem)
    _check_supported(problem)
    S = _space(problem)
    Y = np.asarray(numerators)
    if Y.shape != (problem.n**3,) or Y.dtype.kind not in "iu":
        raise ValueError(f"numerators must be an integer vector of length n**3 = {problem.n**3}")
    Y = Y.astype(np.int64)
    if not (0 <= int(bits) <= _MAX_BITS) or int(np.abs(Y[S.tcode]).max(initial=0)) > (1 << _MAX_BITS):
        raise ValueError(f"dual too large for exact evaluation (need |Y| <= 2**{_MAX_BITS}, 0 <= bits <= {_MAX_BITS})")
    neg_total, _, _ = S.scan(Y, int(bits))
    return Fraction(S.bound_numerator(Y, int(bits), neg_total), 1 << int(bits))


def check_certificate(problem, certificate: DualCertificate, tets) -> bool:
    """Does ``certificate`` prove that ``tets`` is a minimum tetrahedralization?

    True iff ``tets`` passes :func:`~mintet.tetra.verify`, the certificate's
    bound recomputes exactly to its claimed value, and that bound exceeds
    len(tets) - 1 (so no tetrahedralization has fewer tets).
    """
    problem = prepare(problem)
    if not verify(problem, tets):
        return False
    try:
        bound = lagrangian_bound(problem, certificate.numerators, certificate.bits)
    except ValueError:
        return False
    return bound == certificate.bound and bound > len(np.asarray(tets)) - 1


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def _check_supported(problem: Problem) -> None:
    """InputError for inputs the triangle equations do not model (see the module docstring)."""
    n = problem.n
    if n > MAX_POINTS:
        raise InputError(f"exact: at most {MAX_POINTS} points are supported (C(n, 4) columns), got {n}")
    F = np.asarray(problem.hull.facets, dtype=np.int64)
    # Exactly three points on every facet plane: triangular facets only.  Decided
    # here from the signs, independently of how the hull labels its facets.
    S = plane_signs(problem.points, F)
    on_plane = (S == 0).sum(axis=1)
    if (on_plane != 3).any() or len(problem.hull.facet_codes) != len(F):
        r = int(np.flatnonzero(on_plane != 3)[0]) if (on_plane != 3).any() else 0
        pts = sorted(np.flatnonzero(S[r] == 0).tolist())
        raise InputError(
            f"exact: hull facets with four or more coplanar corners (points {', '.join(map(str, pts[:10]))}) "
            "are not supported yet"
        )
    used = np.zeros(n, dtype=bool)
    used[F.ravel()] = True
    if not used.all():
        raise InputError(f"exact: point {int(np.flatnonzero(~used)[0])} is not a hull vertex")


def _round_dual(y: np.ndarray, S: _Space) -> tuple[np.ndarray, int]:
    """Dyadic rounding Y / 2**bits of a float dual, with bits as large as exactness allows."""
    m = float(np.abs(y[S.tcode]).max(initial=0.0))
    bits = int(min(40, max(0, math.floor(40 - math.log2(4.0 * m + 1.0)))))
    Y = np.rint(y * float(1 << bits)).astype(np.int64)
    return Y, bits


def _volumes(P: np.ndarray, Q: np.ndarray, V: float) -> np.ndarray:
    """Float tet volumes divided by the hull's (the volume row's coefficients)."""
    A = P[Q[:, 0]]
    det = np.einsum("ij,ij->i", np.cross(P[Q[:, 1]] - A, P[Q[:, 2]] - A), P[Q[:, 3]] - A)
    return np.abs(det) / 6.0 / V


_WARM = True
_STEPS: tuple = ()
_COLLECT_ALL = False
_COLD_AFTER_RECENTRE = True
_PDLP = True
_K_CAP = 20_000
_PDLP_BOX = True
_PDLP_TOL = 1e-4
_K_ADD = 1.5
_DELTA = 0.5


class _Master:
    """The restricted master LP of column generation, box-step stabilised.

    min sum x + sum_rows (c+ s+ + c- s-)  s.t.  A x + s+ - s- = b,  x, s in [0, 1],
    with rows added lazily (a triangle's row appears with the first column on
    it; the volume row is row 0).  Slack costs c+- = centre +- delta make the
    duals stay within delta of the stability centre unless leaving the box
    pays: the master is massively degenerate, and among its many optimal
    duals HiGHS otherwise returns ones that price terribly.  x <= 1 and
    s <= 1 keep it bounded and feasible (x = 0, s = b is a solution).

    Two backends, same results up to the choice among optimal solutions:
    HiGHS kept alive between rounds through scipy's own binding
    (``scipy.optimize._highspy``), so every round warm-starts from the last
    basis; or, if that private binding is unavailable, ``linprog`` from
    scratch each round.
    """

    def __init__(self, S: "_Space", delta: float, warm: bool = True):
        self.S = S
        self.delta = float(delta)
        self.row_of = np.full(S.n**3, -1, dtype=np.int64)  # triangle code -> row (0 = volume)
        self.row_codes = np.zeros(0, dtype=np.int64)
        self.rhs = np.ones(1)
        self.row_center = np.zeros(1)  # the centre's dual per row (volume row: folded, 0)
        self.ncols = 0
        self.col_parts: list[tuple[np.ndarray, np.ndarray]] = []  # (rows, vals), 5 per column
        # Warm backend's column layout: real columns and slacks interleaved by batch.
        self.is_real = np.zeros(0, dtype=bool)
        self.slack_row = np.zeros(0, dtype=np.int64)
        self.slack_sign = np.zeros(0)
        self.H = None
        self.recentred = False
        if warm:
            try:
                from scipy.optimize._highspy import _core  # private, but shipped with scipy's HiGHS

                H = _core._Highs()
                H.setOptionValue("output_flag", False)
                H.setOptionValue("presolve", "off")  # re-solves start from the previous basis
                H.setOptionValue("solver", "simplex")
                H.addRows(1, np.array([1.0]), np.array([1.0]), 0, np.zeros(1, dtype=np.int32),
                          np.zeros(0, dtype=np.int32), np.zeros(0))
                self._core = _core
                self.H = H
                self._add_slacks(np.array([0]))
            except Exception:  # noqa: BLE001 -- any trouble with the private binding: fall back
                self.H = None

    @property
    def warm(self) -> bool:
        return self.H is not None

    def _add_slacks(self, rows: np.ndarray) -> None:
        k = len(rows)
        sign = np.concatenate([np.ones(k), -np.ones(k)])
        rr = np.concatenate([rows, rows])
        cost = sign * self.row_center[rr] + self.delta
        self.H.addCols(2 * k, cost, np.zeros(2 * k), np.ones(2 * k), 2 * k, np.arange(2 * k, dtype=np.int32),
                       rr.astype(np.int32), sign)
        self.is_real = np.concatenate([self.is_real, np.zeros(2 * k, dtype=bool)])
        self.slack_row = np.concatenate([self.slack_row, rr])
        self.slack_sign = np.concatenate([self.slack_sign, sign])

    def add_columns(self, Q: np.ndarray, s: np.ndarray, vol: np.ndarray, center: np.ndarray) -> None:
        """Add tets Q (sorted quads) with signs s and volume coefficients vol (rows as needed)."""
        S = self.S
        n = S.n
        a, b, c, d = Q[:, 0], Q[:, 1], Q[:, 2], Q[:, 3]
        faces = np.column_stack([(a * n + b) * n + c, (a * n + b) * n + d, (a * n + c) * n + d, (b * n + c) * n + d])
        new = np.unique(faces.ravel())
        if len(self.row_codes) == 0:
            new = np.union1d(new, S.hull_codes)  # every hull facet must be covered
        new = new[self.row_of[new] < 0]
        if len(new):
            first = 1 + len(self.row_codes)
            rows_new = np.arange(first, first + len(new))
            self.row_of[new] = rows_new
            self.row_codes = np.concatenate([self.row_codes, new])
            b_new = np.zeros(len(new))
            pos = np.searchsorted(new, S.hull_codes)
            hit = (pos < len(new)) & (new[np.minimum(pos, len(new) - 1)] == S.hull_codes)
            b_new[pos[hit]] = S.hull_sign[hit]
            self.rhs = np.concatenate([self.rhs, b_new])
            self.row_center = np.concatenate([self.row_center, center[new]])
            if self.H is not None:
                k = len(new)
                self.H.addRows(k, b_new, b_new, 0, np.zeros(k, dtype=np.int32), np.zeros(0, dtype=np.int32), np.zeros(0))
                self._add_slacks(rows_new)
        k = len(Q)
        rows = np.column_stack([self.row_of[faces], np.zeros(k, dtype=np.int64)])  # 4 faces + volume row
        sf = s.astype(np.float64)
        vals = np.column_stack([sf, -sf, sf, -sf, vol])
        self.col_parts.append((rows, vals))
        if self.H is not None:
            self.H.addCols(k, np.ones(k), np.zeros(k), np.ones(k), 5 * k, (5 * np.arange(k)).astype(np.int32),
                           rows.ravel().astype(np.int32), vals.ravel())
            self.is_real = np.concatenate([self.is_real, np.ones(k, dtype=bool)])
            self.slack_row = np.concatenate([self.slack_row, np.full(k, -1)])
            self.slack_sign = np.concatenate([self.slack_sign, np.zeros(k)])
        self.ncols += k

    def set_center(self, center: np.ndarray) -> None:
        """Re-centre the box on a new stability centre (slack costs only: the basis stays valid)."""
        self.row_center = np.concatenate([[0.0], center[self.row_codes]])
        self.set_center_values()
        self.recentred = True

    def widen(self, factor: float) -> None:
        """Widen the box (delta *= factor)."""
        self.delta *= factor
        self.set_center_values()

    def set_center_values(self) -> None:
        if self.H is not None:
            ids = np.flatnonzero(~self.is_real)
            cost = self.slack_sign[ids] * self.row_center[self.slack_row[ids]] + self.delta
            self.H.changeColsCost(len(ids), ids.astype(np.int32), cost)

    def _solve_pdlp(self, time_left):
        from scipy.optimize._highspy import _core as h

        m = 1 + len(self.row_codes)
        rows = np.concatenate([r.ravel() for r, _ in self.col_parts])
        vals = np.concatenate([v.ravel() for _, v in self.col_parts])
        cols = np.repeat(np.arange(self.ncols), 5)
        A = sp.csc_matrix((vals, (rows, cols)), shape=(m, self.ncols))
        c = np.ones(self.ncols)
        if _PDLP_BOX:
            I = sp.identity(m, format="csc")
            A = sp.hstack([A, I, -I], format="csc")
            ctr = self.row_center
            c = np.concatenate([c, ctr + self.delta, self.delta - ctr])
        k = A.shape[1]
        H = h._Highs()
        H.setOptionValue("output_flag", False)
        H.setOptionValue("solver", "pdlp")
        H.setOptionValue("pdlp_d_gap_tol", _PDLP_TOL)
        H.setOptionValue("primal_feasibility_tolerance", _PDLP_TOL)
        H.setOptionValue("dual_feasibility_tolerance", _PDLP_TOL)
        if time_left is not None:
            H.setOptionValue("time_limit", max(time_left, 0.0))
        lp = h.HighsLp()
        lp.num_col_ = k
        lp.num_row_ = m
        lp.col_cost_ = c
        lp.col_lower_ = np.zeros(k)
        lp.col_upper_ = np.ones(k)
        lp.row_lower_ = self.rhs
        lp.row_upper_ = self.rhs
        lp.a_matrix_.format_ = h.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr
        lp.a_matrix_.index_ = A.indices
        lp.a_matrix_.value_ = A.data
        lp.a_matrix_.num_col_ = k
        lp.a_matrix_.num_row_ = m
        H.passModel(lp)
        H.run()
        st = H.getModelStatus()
        if st == h.HighsModelStatus.kTimeLimit:
            return "time limit", None, None, 0.0
        sol = H.getSolution()
        xv = np.asarray(sol.col_value)
        return "optimal", xv[: self.ncols], np.asarray(sol.row_dual), float(xv[self.ncols:].sum())

    def solve(self, time_left: float | None):
        """('optimal' | 'time limit', x of the real columns in order added, row duals, slack sum)."""
        m = 1 + len(self.row_codes)
        if self.H is not None and not _PDLP:
            H = self.H
            H.setOptionValue("time_limit", 1e30 if time_left is None else H.getRunTime() + max(time_left, 0.0))
            if self.recentred and _COLD_AFTER_RECENTRE:
                # New slack costs everywhere: the old basis is far from optimal, and
                # HiGHS from scratch (with presolve) beats a long primal simplex.
                H.clearSolver()
                H.setOptionValue("presolve", "on")
                H.run()
                H.setOptionValue("presolve", "off")
            else:
                H.run()
            self.recentred = False
            st = H.getModelStatus()
            if st == self._core.HighsModelStatus.kTimeLimit:
                return "time limit", None, None, 0.0
            if st != self._core.HighsModelStatus.kOptimal:
                raise RuntimeError(f"exact: master LP failed: {H.modelStatusToString(st)}")
            sol = H.getSolution()
            xv = np.asarray(sol.col_value)
            y = np.asarray(sol.row_dual)
            return "optimal", xv[self.is_real], y, float(xv[~self.is_real].sum())
        if _PDLP:
            return self._solve_pdlp(time_left)
        # linprog: rebuild everything, from scratch (the cold fallback).
        rows = np.concatenate([r.ravel() for r, _ in self.col_parts])
        vals = np.concatenate([v.ravel() for _, v in self.col_parts])
        cols = np.repeat(np.arange(self.ncols), 5)
        A = sp.csr_matrix((vals, (rows, cols)), shape=(m, self.ncols))
        I = sp.identity(m, format="csr")
        A = sp.hstack([A, I, -I], format="csr")
        ctr = self.row_center
        c = np.concatenate([np.ones(self.ncols), ctr + self.delta, self.delta - ctr])
        opts: dict = {"presolve": True}
        if time_left is not None:
            opts["time_limit"] = max(time_left, 0.0)
        res = linprog(c, A_eq=A, b_eq=self.rhs, bounds=(0, 1), method="highs-ds", options=opts)
        if res.status == 1:
            return "time limit", None, None, 0.0
        if res.status != 0 or res.x is None:
            raise RuntimeError(f"exact: master LP failed: {res.message}")
        return "optimal", res.x[: self.ncols], res.eqlin.marginals, float(res.x[self.ncols:].sum())


def _matrix(S: _Space, Q: np.ndarray, s: np.ndarray, vol: np.ndarray):
    """Equality rows of the model restricted to columns Q: (A, b, row codes); last row = volume."""
    n = S.n
    a, b, c, d = Q[:, 0], Q[:, 1], Q[:, 2], Q[:, 3]
    faces = [(a * n + b) * n + c, (a * n + b) * n + d, (a * n + c) * n + d, (b * n + c) * n + d]
    codes, inv = np.unique(np.concatenate(faces + [S.hull_codes]), return_inverse=True)
    k = len(Q)
    m = len(codes)
    s = s.astype(np.float64)
    rows = np.concatenate([inv[: 4 * k], np.full(k, m)])
    cols = np.concatenate([np.tile(np.arange(k), 4), np.arange(k)])
    vals = np.concatenate([s, -s, s, -s, vol])
    A = sp.csr_matrix((vals, (rows, cols)), shape=(m + 1, k))
    rhs = np.zeros(m + 1)
    rhs[inv[4 * k:]] = S.hull_sign
    rhs[m] = 1.0
    return A, rhs, codes


def _best_seed(problem: Problem, rng_seed: int = 0, peelings: int = 8) -> tuple[Tetrahedralization, list]:
    """The best of all n pullings and a few random peelings, and every tet they use.

    (A short GA run does not beat the best pulling at n = 30..100 -- measured --
    so it is not worth its seconds here; pass ``seed_tets`` to use one.)
    """
    cands = [pulling(problem, v) for v in range(problem.n)]
    rng = np.random.default_rng(rng_seed)
    cands += [random_peeling(problem, rng) for _ in range(peelings)]
    best = min(cands, key=lambda T: (T.tetrahedra, sorted(T.tets)))
    # Columns: the best few (not all n pullings: a lean master LP solves faster).
    cands.sort(key=lambda T: T.tetrahedra)
    pool = [t for T in cands[: max(4, min(12, len(cands)))] for t in T.tets]
    return best, pool


# ---------------------------------------------------------------------------
# the solver
# ---------------------------------------------------------------------------


def solve_exact(points_or_problem, time_limit: float | None = 60, seed_tets=None, *,
                max_rounds: int = 10_000, verbose: bool = False) -> ExactResult:
    """A minimum tetrahedralization by integer programming, with an honest status.

    Contract: the returned ``tets`` always pass :func:`~mintet.tetra.verify`;
    ``status`` is "certified" only when the exact bound proves them optimal,
    "optimal" only when HiGHS proved it (and the tets verified), otherwise
    "time limit"; ``lower_bound`` <= the true optimum <= ``tetrahedra``.
    ``time_limit`` (seconds, None = unlimited) bounds the LP and MIP phases;
    setting up the C(n, 4) signs and the seed comes on top (about a second at
    n = 100).  ``seed_tets`` (a verified tetrahedralization, e.g. a GA's best)
    is the starting incumbent; by default the best pulling / peeling is.
    Raises InputError for invalid points, an invalid ``seed_tets``, polygonal
    hull facets or more than MAX_POINTS points (see the module docstring).
    """
    t_start = time.perf_counter()
    problem = prepare(points_or_problem)
    if time_limit is not None and not (time_limit >= 0):
        raise InputError(f"exact: time limit must be >= 0 seconds, got {time_limit}")
    _check_supported(problem)
    n = problem.n
    P = problem.points
    timings: dict[str, float] = {}

    def log(msg: str) -> None:
        if verbose:
            print(f"[exact {time.perf_counter() - t_start:7.2f}s] {msg}", flush=True)

    # -- incumbent and starting columns --------------------------------------
    best_T, pool = _best_seed(problem)
    if seed_tets is not None:
        seed_arr = np.asarray(seed_tets.tet_array() if isinstance(seed_tets, Tetrahedralization) else seed_tets)
        verdict = verify(problem, seed_arr)
        if not verdict:
            raise InputError(f"exact: seed_tets is not a tetrahedralization of these points: {verdict.reason}")
        T = Tetrahedralization(problem, seed_arr)
        pool = list(T.tets) + pool
        if T.tetrahedra <= best_T.tetrahedra:
            best_T = T
    seed_count = best_T.tetrahedra
    timings["seed"] = time.perf_counter() - t_start

    S = _space(problem)
    timings["signs"] = time.perf_counter() - t_start - timings["seed"]
    deadline = None if time_limit is None else time.perf_counter() + float(time_limit)

    def remaining() -> float | None:
        return None if deadline is None else max(0.0, deadline - time.perf_counter())

    euler = n - 3  # t = e + n - 3 >= n - 3, exactly
    best_bound = Fraction(euler)  # an exact lower bound
    cert: DualCertificate | None = None
    fix = None  # (Y, bits, bound numerator) of the best dual, for reduced-cost fixing
    rounds = 0
    converged = False
    lp_integral = False
    status = None

    def accept(tets: np.ndarray) -> bool:
        nonlocal best_T
        if len(tets) >= best_T.tetrahedra or not verify(problem, tets):
            return False
        best_T = Tetrahedralization(problem, tets)
        return True

    def certified() -> bool:
        return best_bound > best_T.tetrahedra - 1

    # -- column generation for the LP relaxation ----------------------------
    present = np.zeros(S.N, dtype=bool)
    g0 = np.unique(S.index(np.sort(np.array(pool, dtype=np.int64), axis=1)))
    g0 = g0[S.signs[g0] != 0]
    k_add = int(min(_K_CAP, max(300, _K_ADD * n * n)))
    center = np.zeros(n**3)  # the stability centre (dual 0: bound 0, every d = 1)
    center_bound = Fraction(0)
    fix = (np.zeros(n**3, dtype=np.int64), 0, 0)  # (Y, bits, bound numerator) of the centre
    master = _Master(S, _DELTA, warm=_WARM)
    col_g: list[np.ndarray] = []

    def add(g: np.ndarray) -> None:
        present[g] = True
        col_g.append(g)
        Q = S.quads(g)
        master.add_columns(Q, S.signs[g], _volumes(P, Q, S.volume), center)

    def price(y: np.ndarray, collect: bool = True):
        """Exact bound of dual y (float, dense) and the columns it prices in; moves the centre."""
        nonlocal best_bound, cert, fix, center, center_bound
        Y, bits = _round_dual(y, S)
        tol = max(1, int((1 << bits) * 1e-9))
        neg_total, cand, _ = S.scan(Y, bits, present, k_add if collect else 0, tol)
        num = S.bound_numerator(Y, bits, neg_total)
        bound = Fraction(num, 1 << bits)
        if bound > center_bound:
            center, center_bound = y, bound  # a serious step
            fix = (Y, bits, num)
            master.set_center(center)
            if bound > best_bound:
                best_bound = bound
            if bound > euler:
                cert = DualCertificate(Y, bits, bound)
        return bound, cand

    add(g0)
    t_lp = time.perf_counter()
    while not certified() and rounds < max_rounds:
        rem = remaining()
        if rem is not None and rem <= 0:
            break
        st, x, marg, slack = master.solve(rem)
        rounds += 1
        if st != "optimal":
            break
        cols = np.concatenate(col_g)
        frac = np.abs(x - np.rint(x)) > 1e-6
        if not frac.any() and slack <= 1e-7:
            accept(S.quads(cols[x > 0.5]))
        # The master's dual on its rows, the centre's elsewhere (rows without columns
        # have free duals), and the volume row's dual folded in through mu.
        y = center.copy()
        y[master.row_codes] = marg[1:]
        y += marg[0] * S.mu
        # Line search from the centre towards the master's dual: pricing is cheap next
        # to a master solve, and a point short of y often bounds better (and moves
        # the centre, a serious step).  Columns come from the master's own dual.
        c0 = center
        bound, cand = price(y)
        for t in _STEPS:
            b_t, c_t = price(c0 + t * (y - c0), collect=_COLLECT_ALL)
            if _COLLECT_ALL and len(c_t):
                cand = np.union1d(cand, c_t)
        primal = float(x.sum())
        log(f"round {rounds}: columns {len(cols)}, rows {len(marg)}, lp {primal:.6f}, slack {slack:.3g}, "
            f"delta {master.delta:g}, bound {float(bound):.6f}, best {float(center_bound):.6f}, new {len(cand)}, "
            f"incumbent {best_T.tetrahedra}")
        if slack <= 1e-7 and center_bound >= Fraction(primal) - Fraction(1, 10**6):
            converged = True  # a feasible master solution within 1e-6 of the exact bound
            lp_integral = not frac.any()
            break
        if len(cand) == 0:
            master.widen(2.0)  # nothing to price in: the box binds, widen it
            continue
        add(cand)
    timings["lp"] = time.perf_counter() - t_lp
    lp_cols = master.ncols

    mip_cols = 0
    mip_status = ""
    mip_lb: int | None = None
    if certified():
        status = "certified"
    elif converged and fix is not None:
        # -- MIP over the columns that can appear in a better solution ----------
        t_mip = time.perf_counter()
        Y, bits, num = fix
        U = best_T.tetrahedra - 1
        # d_s <= U - bound, i.e. D_s <= U * 2**bits - num (exact integers).
        _, _, sel = S.scan(Y, bits, threshold=U * (1 << bits) - num)
        mip_cols = len(sel)
        rem = remaining()
        log(f"mip: {mip_cols} columns (reduced cost <= {U - float(Fraction(num, 1 << bits)):.4f}), "
            f"time left {rem}")
        if mip_cols == 0:
            status, mip_status = "certified", "no columns"  # exact: nothing can beat the incumbent
            best_bound = Fraction(best_T.tetrahedra)
        elif rem is None or rem > 0:
            Q = S.quads(sel)
            A, rhs, _ = _matrix(S, Q, S.signs[sel], _volumes(P, Q, S.volume))
            opts = {"mip_rel_gap": 1e-9, "presolve": True}
            if rem is not None:
                opts["time_limit"] = rem
            cons = [LinearConstraint(A, rhs, rhs), LinearConstraint(np.ones((1, mip_cols)), -np.inf, U)]
            res = milp(np.ones(mip_cols), constraints=cons, integrality=np.ones(mip_cols),
                       bounds=Bounds(0, 1), options=opts)
            mip_status = {0: "optimal", 1: "limit", 2: "infeasible"}.get(res.status, f"status {res.status}")
            found_valid = True
            if res.x is not None:
                found_valid = accept(Q[res.x > 0.5])
            if res.status == 2:
                status = "optimal"  # HiGHS: no tetrahedralization with <= U tets
            elif res.status == 0 and found_valid:
                status = "optimal"
            dual = getattr(res, "mip_dual_bound", None)
            if dual is not None and np.isfinite(dual):
                mip_lb = min(best_T.tetrahedra, math.ceil(dual - 1e-6))
            log(f"mip: {mip_status}, dual bound {dual}, incumbent {best_T.tetrahedra}")
        timings["mip"] = time.perf_counter() - t_mip
    if status is None:
        status = "time limit"

    exact_lb = min(best_T.tetrahedra, math.ceil(best_bound))
    if status in ("certified", "optimal"):
        lower = best_T.tetrahedra
    else:
        lower = max(exact_lb, mip_lb or 0)
    tets = best_T.tet_array()
    assert verify(problem, tets), "exact: internal error, the incumbent does not verify"
    return ExactResult(
        tets=tets,
        tetrahedra=best_T.tetrahedra,
        internal_edges=best_T.internal_edges,
        status=status,
        lower_bound=int(lower),
        lp_bound=float(center_bound),
        seconds=time.perf_counter() - t_start,
        columns=lp_cols,
        total_columns=S.valid,
        tetrahedralization=best_T,
        exact_lower_bound=int(exact_lb),
        lp_converged=converged,
        lp_integral=lp_integral,
        lp_rounds=rounds,
        mip_columns=mip_cols,
        mip_status=mip_status,
        seed_tetrahedra=seed_count,
        certificate=cert,
        timings=timings,
    )
