"""Exact minimum tetrahedralizations by integer programming, with exact certificates.

The model (De Loera, Hosten, Santos, Sturmfels: the universal polytope)
----------------------------------------------------------------------
One variable x_s in {0, 1} per non-degenerate 4-subset s of the n points (a
candidate tetrahedron).  For a triangle t = abc (a < b < c) and a tet s = t + d
let A[t, s] = orient(a, b, c, d) in {+1, -1}: the side of t that s lies on.

- every triangular hull facet t:  sum over s containing t of x_s = 1
                           (written as sum A[t, s] x_s = h_t, h_t = the
                           common side sign);
- every edge uw of a polygonal hull facet F (four or more corners): the
                           triangles uwz of F are covered once in all,
                           sum over z in F, s containing uwz of x_s = 1
                           (a "cell row"; F's triangles get no row of their own);
- every other triangle t:  sum A[t, s] x_s = 0  (as many tets on its positive
                           side as on its negative side);
- volume (simplicial hulls only): sum vol(s) x_s = vol(hull);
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
   inside a triangular hull facet exactly one tet is present (the facet
   equation); just inside a polygonal facet F near the middle of its edge
   uw, the tets present are exactly those on a triangle uwz of F, once in
   all (the cell row).  So f = 1 almost everywhere in the hull: the chosen
   tets cover the hull and have pairwise disjoint interiors.  (The argument
   is linear in x: every real solution has f = 1 a.e., so it satisfies the
   volume equation, which therefore cuts nothing; nor would a row for every
   cell of a polygonal facet's diagonals, or "each triangle of F at most
   once".  The volume row is kept on simplicial hulls, where its dual folds
   into the triangle duals, see :class:`_Space`.)
2. Face to face: for a face F of a chosen tet and a point q in F's relative
   interior, the chosen tets containing F cover a neighbourhood of q inside
   the hull -- for a triangle, its equation gives the partner on the other
   side; for an edge, the tets around it, chained through their triangles,
   sweep a full turn (or the half-turn between two boundary triangles:
   corners are in convex position, so a boundary triangle's neighbours near
   q are boundary triangles or the tets' own partners).  A chosen
   tet containing q but not F would overlap one of them.  So if q lies in two
   chosen tets, the smallest faces containing q in each are equal; hence any
   two chosen tets meet in a common face.
   Conversely every tetrahedralization satisfies all equations.

With interior coplanarities (four points on a plane through the hull) the
coplanar 4-subsets are simply not columns, and every triangle in that plane
keeps its own equation; the argument above holds unchanged.  On a polygonal
facet, two triangles of corners that overlap would give overlapping tets
(f = 2 near the overlap), so the boundary triangles of a solution tile every
facet, edge to edge (no three corners are collinear).  Checked against an
exhaustive search over every triangulation of the facets (tests/test_exact.py).

Algorithm
---------
1. Incumbent: the best of all n pullings, a few random peelings and a few
   local searches (or a given ``seed_tets``).  Euler's t >= n - 3 certifies
   it at once when it has no internal edge (stacked polytopes).
2. LP relaxation, over x in [0, 1].  The master is solved by HiGHS's
   first-order PDLP (reached through scipy's bundled HiGHS binding;
   ``linprog``'s interior point is the fallback; HiGHS's IPX, HiPO and
   simplex took over 120 s on a master PDLP solves in 3 s).  Up to
   FULL_COLUMNS columns one master holds every column; above, or with
   ``columns="cg"``, column generation: a master over the seeds' tets and
   every tet with three hull edges, grown by the columns priced most
   negative, with in-out stabilisation -- the dual with the best exact bound
   so far is a stability centre, each round evaluates points between it and
   the master's dual exactly (a pricing scan over all C(n, 4) columns costs
   ~0.1 s at n = 100) and adds the columns most negative at both.  The loop
   stops as soon as the bound certifies the incumbent.  (Measured on sphere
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
from .reference.tetra import Tetrahedralization
from .reference.verify import verify

__all__ = [
    "ExactResult",
    "DualCertificate",
    "solve_exact",
    "lagrangian_bound",
    "check_certificate",
    "certificate_json",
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
    (a*n + b)*n + c, a < b < c (other entries, and those of triangles inside
    a polygonal hull facet, are ignored); the dual is Y / 2**bits.  ``cells``
    (int64, one per edge of every polygonal hull facet, in the order of
    :func:`cell_edges`) holds the duals of the facets' cover rows; None when
    the hull is simplicial.  ``bound`` is the claimed value of
    :func:`lagrangian_bound`.
    """

    numerators: np.ndarray
    bits: int
    bound: Fraction
    cells: np.ndarray | None = None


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
    certified first, or the time ran out).  ``certificate`` holds that dual,
    checkable with :func:`check_certificate`.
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
    total_columns: int = 0  # non-degenerate 4-subsets (all of them priced)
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
        hull = problem.hull
        polys = [tuple(int(v) for v in p) for p in hull.polygons]
        # Hull side sign h_t of each triangular facet: every tet on it has A[t, s] = h_t.
        F = np.sort(np.array([p for p in polys if len(p) == 3], dtype=np.int64).reshape(-1, 3), axis=1)
        self.hull_codes = (F[:, 0] * n + F[:, 1]) * n + F[:, 2]
        other = np.array([min(set(range(4)) - set(f)) for f in F.tolist()], dtype=np.int64).reshape(-1)
        self.hull_sign = orient3d_signs(P, np.column_stack([F, other])).astype(np.int64) if len(F) \
            else np.zeros(0, dtype=np.int64)
        # Polygonal facets: their triangles get no row of their own; each polygon edge
        # uw gets the cell row "the facet triangles on uw are covered exactly once".
        # ptri marks those triangles, tri_cells lists the cell rows of their polygon
        # edges (-1 padded), tri_sign their h_t.
        T = len(tri)
        self.ptri = np.zeros(T, dtype=bool)
        self.tri_cells = np.full((T, 3), -1, dtype=np.int64)
        tri_sign = np.zeros(T, dtype=np.int64)
        self.cell_edges: list[tuple[int, int]] = []
        for p in polys:
            if len(p) == 3:
                continue
            k = len(p)
            edge_id = {frozenset((p[i], p[(i + 1) % k])): len(self.cell_edges) + i for i in range(k)}
            self.cell_edges += [(p[i], p[(i + 1) % k]) for i in range(k)]
            x = next(v for v in range(n) if v not in p)  # off the facet's plane: its corners are all on it
            trip = np.array(list(combinations(sorted(p), 3)), dtype=np.int64)
            ti = self.tri_index[(trip[:, 0] * n + trip[:, 1]) * n + trip[:, 2]]
            self.ptri[ti] = True
            tri_sign[ti] = orient3d_signs(P, np.column_stack([trip, np.full(len(trip), x)]))
            for r, (a, b, c) in zip(ti.tolist(), trip.tolist()):
                ids = [edge_id[e] for e in (frozenset((a, b)), frozenset((a, c)), frozenset((b, c))) if e in edge_id]
                self.tri_cells[r, :len(ids)] = ids
        self.n_cells = len(self.cell_edges)
        # What effective() folds, gathered once: codes, h_t and cell rows (-1 -> the zero pad).
        self.ptri_codes = self.tcode[self.ptri]
        self.ptri_sign = tri_sign[self.ptri]
        self.ptri_cells = np.where(self.tri_cells[self.ptri] < 0, self.n_cells, self.tri_cells[self.ptri])
        # The volume row is redundant given the facet rows (module docstring); it is
        # kept for simplicial hulls only, where its dual folds into the triangle duals:
        # mu_t = det(t, o) / (6 V) gives vol(s)/V = sum_t A[t, s] mu_t for every tet s,
        # so a volume-row dual y_v is the triangle dual y_v * mu (exactly, in real
        # arithmetic).  With polygonal facets the sum over a facet's triangles would
        # count its area several times, so there the cell rows alone fix the volume.
        self.volume_row = self.n_cells == 0
        self.volume = problem.hull.volume6 / 6.0 / 8.0 ** problem.hull.shift
        self.mu = np.zeros(n**3)
        if self.volume_row:
            o = P.mean(axis=0)
            A, B, C = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
            det = np.einsum("ij,ij->i", np.cross(B - A, C - A), o - A)
            self.mu[self.tcode] = det / 6.0 / self.volume

    def effective(self, Y: np.ndarray, Z: np.ndarray | None) -> np.ndarray:
        """Y with each polygonal-facet triangle t set to h_t * (sum of its polygon edges' cell duals Z).

        A cell row's dual enters the reduced cost of every tet on one of its
        triangles with coefficient 1 = A[t, s] h_t, so this folds the cell rows
        into the triangle-indexed scan.  Exact integers in, exact integers out.
        """
        if not self.n_cells:
            return Y
        Zp = np.concatenate([np.asarray(Z, dtype=np.int64), np.zeros(1, dtype=np.int64)])
        Y = Y.copy()
        Y[self.ptri_codes] = self.ptri_sign * Zp[self.ptri_cells].sum(axis=1)
        return Y

    def hull_rich(self, problem: Problem, k: int) -> np.ndarray:
        """Global indices of the non-degenerate columns with at least k hull edges.

        At the LP optimum most columns of small reduced cost have three or more
        hull edges (n = 30: 8% of all columns, 58% of the nearly tight ones), so
        they make a good first master.
        """
        n = self.n
        HE = np.zeros((n, n), dtype=np.int8)
        for e in problem.hull.edge_codes:
            u, v = divmod(e, n)
            HE[u, v] = HE[v, u] = 1
        out = []
        tri = self.tri
        for a in range(n - 3):
            lo, hi = int(self.offsets[a]), int(self.offsets[a + 1])
            T = tri[int(self.sfx[a]):]
            b, c, d = T[:, 0], T[:, 1], T[:, 2]
            cnt = HE[a, b] + HE[a, c] + HE[a, d] + HE[b, c] + HE[b, d] + HE[c, d]
            sel = np.flatnonzero((cnt >= k) & (self.signs[lo:hi] != 0))
            out.append(sel + lo)
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)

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

    def bound_numerator(self, Y: np.ndarray, bits: int, neg_total: int, Z: np.ndarray | None = None) -> int:
        """2**bits times the Lagrangian bound y.b + sum min(0, d), exactly (cell rows have b = 1)."""
        cells = 0 if Z is None or not self.n_cells else sum(int(z) for z in np.asarray(Z, dtype=np.int64))
        return int(np.dot(self.hull_sign, Y[self.hull_codes])) + cells + neg_total


_SPACES: "weakref.WeakKeyDictionary[Problem, _Space]" = weakref.WeakKeyDictionary()


def _space(problem: Problem) -> _Space:
    sp_ = _SPACES.get(problem)
    if sp_ is None:
        sp_ = _Space(problem)
        _SPACES[problem] = sp_
    return sp_


def cell_edges(problem) -> list[tuple[int, int]]:
    """The polygon edges (u, w) whose cover rows :class:`DualCertificate`'s ``cells`` index.

    Every hull facet with four or more corners, in ``problem.hull.polygons``
    order, contributes its edges p[i] p[i+1] in cyclic order; the row of edge
    uw says: the triangles uwz of that facet are covered exactly once.
    """
    problem = prepare(problem)
    _check_supported(problem)
    return list(_space(problem).cell_edges)


def lagrangian_bound(problem: Problem, numerators: np.ndarray, bits: int, cells=None) -> Fraction:
    """The exact Lagrangian lower bound of the dual (Y, Z) / 2**bits on every tetrahedralization's size.

    Valid for any integer vectors Y (indexed by triangle code) and Z (one per
    polygon edge, see :class:`DualCertificate`; zeros when None): bound = sum
    over triangular hull facets of h_t Y_t / 2**bits + sum Z / 2**bits + sum
    over all non-degenerate 4-subsets of min(0, reduced cost), computed in
    exact integer arithmetic.  Raises ValueError for entries too large for
    the exact int64 evaluation (|Y| > 2**44, |Z| > 2**42, bits outside 0..44).
    """
    problem = prepare(problem)
    _check_supported(problem)
    S = _space(problem)
    Y = np.asarray(numerators)
    if Y.shape != (problem.n**3,) or Y.dtype.kind not in "iu":
        raise ValueError(f"numerators must be an integer vector of length n**3 = {problem.n**3}")
    Y = Y.astype(np.int64)
    Z = np.zeros(S.n_cells, dtype=np.int64) if cells is None else np.asarray(cells)
    if Z.shape != (S.n_cells,) or (S.n_cells and Z.dtype.kind not in "iu"):
        raise ValueError(f"cells must be an integer vector of length {S.n_cells} (one per polygon edge)")
    Z = Z.astype(np.int64)
    if (not (0 <= int(bits) <= _MAX_BITS) or int(np.abs(Y[S.tcode]).max(initial=0)) > (1 << _MAX_BITS)
            or int(np.abs(Z).max(initial=0)) > (1 << (_MAX_BITS - 2))):
        raise ValueError(f"dual too large for exact evaluation (need |Y| <= 2**{_MAX_BITS}, "
                         f"|Z| <= 2**{_MAX_BITS - 2}, 0 <= bits <= {_MAX_BITS})")
    Y = S.effective(Y, Z)
    neg_total, _, _ = S.scan(Y, int(bits))
    return Fraction(S.bound_numerator(Y, int(bits), neg_total, Z), 1 << int(bits))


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
        bound = lagrangian_bound(problem, certificate.numerators, certificate.bits, certificate.cells)
    except ValueError:
        return False
    return bound == certificate.bound and bound > len(np.asarray(tets)) - 1


def certificate_json(problem, certificate: DualCertificate) -> dict:
    """The certificate in the result-file format of :mod:`mintet.certificate` (exact integers over 2**bits).

    Only the rows with a nonzero dual are listed; the triangles of polygonal
    facets are dropped (their cell rows stand for them), and the volume row's
    dual is already folded into the triangle rows.
    """
    from . import certificate as C

    problem = prepare(problem)
    S = _space(problem)
    Y = np.asarray(certificate.numerators, dtype=np.int64)
    keep = (Y[S.tcode] != 0) & ~S.ptri
    tris = S.tri[keep]
    cells = []
    if certificate.cells is not None and S.n_cells:
        facet_of = [tuple(sorted(int(v) for v in p)) for p in problem.hull.polygons if len(p) > 3
                    for _ in range(len(p))]
        for (u, w), F, z in zip(S.cell_edges, facet_of, np.asarray(certificate.cells).tolist()):
            if z:
                cells.append((F, (min(u, w), max(u, w)), int(z)))
    cert = C.Certificate(1 << int(certificate.bits), [tuple(t) for t in tris.tolist()], Y[S.tcode][keep].tolist(),
                         cells, certificate.bound, math.ceil(certificate.bound))
    return C.to_json(cert)


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def _check_supported(problem: Problem) -> None:
    """InputError for inputs the triangle equations do not model (see the module docstring)."""
    n = problem.n
    if n > MAX_POINTS:
        raise InputError(f"exact: at most {MAX_POINTS} points are supported (C(n, 4) columns), got {n}")
    # Every facet plane holds exactly its polygon's corners: the cell rows and the
    # "ignored" polygon triangles rest on it.  Decided here from the exact signs,
    # independently of how the hull labels its facets.
    polys = problem.hull.polygons
    F = np.array([p[:3] for p in polys], dtype=np.int64).reshape(-1, 3)
    S = plane_signs(problem.points, F)
    for r, p in enumerate(polys):
        on = np.flatnonzero(S[r] == 0)
        if sorted(on.tolist()) != sorted(int(v) for v in p):
            raise InputError(f"exact: hull facet {tuple(int(v) for v in p)} does not hold exactly the points "
                             f"on its plane ({', '.join(map(str, on[:10].tolist()))})")
    used = np.zeros(n, dtype=bool)
    used[[int(v) for p in polys for v in p]] = True
    if not used.all():
        raise InputError(f"exact: point {int(np.flatnonzero(~used)[0])} is not a hull vertex")


def _round_dual(y: np.ndarray, z: np.ndarray, S: _Space) -> tuple[np.ndarray, np.ndarray, int]:
    """Dyadic rounding (Y, Z) / 2**bits of a float dual, with bits as large as exactness allows.

    Non-finite entries become 0 and huge ones are clipped: any dual gives a
    valid bound, so this only keeps the int64 evaluation exact.
    """
    def clean(v):
        return np.clip(np.nan_to_num(v, nan=0.0, posinf=0.0, neginf=0.0), -(2.0**36), 2.0**36)

    y, z = clean(y), clean(z)
    m = max(float(np.abs(y[S.tcode]).max(initial=0.0)), float(np.abs(z).max(initial=0.0)))
    bits = int(min(40, max(0, math.floor(40 - math.log2(4.0 * m + 1.0)))))
    Y = np.rint(y * float(1 << bits)).astype(np.int64)
    Z = np.rint(z * float(1 << bits)).astype(np.int64)
    return Y, Z, bits


def _volumes(P: np.ndarray, Q: np.ndarray, V: float) -> np.ndarray:
    """Float tet volumes divided by the hull's (the volume row's coefficients)."""
    A = P[Q[:, 0]]
    det = np.einsum("ij,ij->i", np.cross(P[Q[:, 1]] - A, P[Q[:, 2]] - A), P[Q[:, 3]] - A)
    return np.abs(det) / 6.0 / V


# Scalings of a master dual tried when bounding (cheap passes; a dual slightly
# off dual-feasibility often bounds better scaled down a little).
_THETAS = (1.0, 0.9999, 0.999, 0.99, 0.97, 0.9, 0.75, 0.5)
# Points ybar + lam (y - ybar) between the stability centre and a master's dual tried each round.
_LAMBDAS = (0.7, 0.5, 0.3, 0.15)
# Largest MIP handed to HiGHS (columns); beyond it the result is not proven.
_MIP_MAX = 300_000
# A master optimum below t - 1 + this (PDLP's objective is accurate to ~1e-3 here)
# means the incumbent t cannot be certified: search the master for a better one,
# for at most this many seconds, and again after five more rounds if it fails.
_NOT_CERTIFIABLE = 0.02
_INCUMBENT_MIP_SECONDS = 60.0


# ---------------------------------------------------------------------------
# the LP master: columns -> HiGHS
# ---------------------------------------------------------------------------

# Columns above which "auto" runs column generation instead of one master with
# every column: stabilised column generation wins from n ~ 30 on (n = 50: 6 s vs
# 25 s; n = 80: 28 s vs 180 s), the single master is simpler for tiny sets.
FULL_COLUMNS = 20_000
PDLP_TOLERANCE = 1e-4


@dataclass
class _LPResult:
    status: str  # "optimal", "time limit" or "failed"
    x: np.ndarray | None  # primal values of the master's columns
    y: np.ndarray | None  # dual per used row (row 0 = volume)
    rows: np.ndarray  # global row ids of the master's rows (0 = volume, 1 + lexicographic triangle index)
    objective: float


def _build(S: _Space, P: np.ndarray, g: np.ndarray):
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


def _build_polygonal(S: _Space, g: np.ndarray):
    """:func:`_build` for hulls with polygonal facets: no volume row, cell rows instead of their triangles."""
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
    """PDLP through scipy's bundled HiGHS binding; None if that binding is unavailable.

    ``scipy.optimize.linprog`` offers HiGHS's simplex and interior point but not
    its first-order PDLP solver, which is by far the fastest on these
    degenerate LPs (n = 50: 12 s on all 230k columns; dual simplex > 5 min).
    """
    try:
        from scipy.optimize._highspy import _core as h
    except Exception:  # noqa: BLE001 -- a scipy without the binding: use linprog
        return None
    k = len(indptr) - 1
    m = len(rhs)
    H = h._Highs()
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


def _solve_master(S: _Space, P: np.ndarray, g: np.ndarray, deadline: float | None) -> tuple[np.ndarray, _LPResult]:
    """min sum x over the columns g, x in [0, 1], the model's equalities; PDLP or linprog."""
    g, indptr, indices, data, rhs, rows = _build(S, P, g)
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
    return g, _LPResult(status, x, y, rows, obj)


def _dense_dual(S: _Space, lp: _LPResult, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def _mip(S: _Space, P: np.ndarray, g: np.ndarray, U: int, deadline: float | None):
    """HiGHS MIP over columns g with the cut sum x <= U: (status, tets or None, dual bound)."""
    g, indptr, indices, data, rhs, _ = _build(S, P, g)
    time_left = None if deadline is None else deadline - time.perf_counter()
    A = sp.csc_matrix((data, indices, indptr), shape=(len(rhs), len(g)))
    opts: dict = {"mip_rel_gap": 1e-9, "presolve": True}
    if time_left is not None:
        opts["time_limit"] = max(float(time_left), 1e-3)
    k = len(g)
    cons = [LinearConstraint(A, rhs, rhs), LinearConstraint(np.ones((1, k)), -np.inf, U)]
    res = milp(np.ones(k), constraints=cons, integrality=np.ones(k), bounds=Bounds(0, 1), options=opts)
    status = {0: "optimal", 1: "limit", 2: "infeasible"}.get(res.status, f"status {res.status}")
    tets = None if res.x is None else S.quads(g[res.x > 0.5])
    dual = getattr(res, "mip_dual_bound", None)
    return status, tets, (float(dual) if dual is not None else float("nan"))


def _best_seed(problem: Problem, rng_seed: int = 0, peelings: int = 8, searches: int = 3,
               flips_per_point: int = 1000) -> tuple[Tetrahedralization, list]:
    """The best of all n pullings, a few random peelings and a few local searches, and the tets they use.

    The bound only certifies an incumbent it exceeds by less than one, so the
    incumbent should be optimal: the local searches (descent with tabu kicks
    from the best pulling, through :func:`mintet.localsearch.local_search`)
    find 3 tets fewer than the best pulling at n = 100 (measured: 182 vs 185),
    0.4 s each at n = 100 (compiled engine, 1000 flips per point).
    """
    from .localsearch import local_search

    cands = [pulling(problem, v) for v in range(problem.n)]
    rng = np.random.default_rng(rng_seed)
    cands += [random_peeling(problem, rng) for _ in range(peelings)]
    if problem.n > 12:
        flips = flips_per_point * problem.n
        cands += [local_search(problem, flips, init="pulling", seed=k).best for k in range(searches)]
    cands = [Tetrahedralization(problem, T.tet_array()) for T in cands]  # compiled chromosomes -> tet sets
    best = min(cands, key=lambda T: (T.tetrahedra, sorted(T.tets)))
    # Columns: the best few (not all n pullings: a lean master LP solves faster).
    cands.sort(key=lambda T: T.tetrahedra)
    pool = [t for T in cands[: max(4, min(12, len(cands)))] for t in T.tets]
    return best, pool


# ---------------------------------------------------------------------------
# the solver
# ---------------------------------------------------------------------------


def solve_exact(points_or_problem, time_limit: float | None = 60, seed_tets=None, *,
                columns: str = "auto", verbose: bool = False) -> ExactResult:
    """A minimum tetrahedralization by integer programming, with an honest status.

    Contract: the returned ``tets`` always pass :func:`~mintet.tetra.verify`;
    ``status`` is "certified" only when an exact argument (the LP-dual bound
    of ``certificate``, or Euler's t >= n - 3) proves them optimal,
    "optimal" only when HiGHS proved it (tets still verified exactly),
    otherwise "time limit"; always ``lower_bound`` <= optimum <= ``tetrahedra``.
    ``time_limit`` (seconds, None = none) bounds the whole call, but the
    C(n, 4) signs and the seed are always computed (about 3 s at n = 100),
    and HiGHS checks its limit only now and then.  Under a limit the best
    exact bound found so far is returned (``exact_lower_bound``, its dual in
    ``certificate``).
    Column generation needs a good incumbent (it stops when the bound exceeds
    t - 1); the default one comes from pullings, peelings and local searches,
    and a small MIP over the master looks for a better one when the master's
    optimum shows the incumbent cannot be certified.
    ``seed_tets`` (e.g. a GA's best) joins the default incumbents (the best
    pulling / peeling).  ``columns``: "full" (one master with every column),
    "cg" (column generation) or "auto" (full up to FULL_COLUMNS columns).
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
    _check_supported(problem)
    n = problem.n
    P = problem.points
    timings: dict[str, float] = {}
    deadline = None if time_limit is None else t_start + float(time_limit)

    def remaining() -> float | None:
        return None if deadline is None else max(0.0, deadline - time.perf_counter())

    def log(msg: str) -> None:
        if verbose:
            print(f"[exact {time.perf_counter() - t_start:7.2f}s] {msg}", flush=True)

    # -- incumbent --------------------------------------------------------------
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

    def accept(tets) -> bool:
        nonlocal best_T
        if tets is None or len(tets) == 0 or len(tets) >= best_T.tetrahedra or not verify(problem, tets):
            return False
        best_T = Tetrahedralization(problem, tets)
        log(f"incumbent {best_T.tetrahedra}")
        return True

    euler = n - 3  # t = e + n - 3 >= n - 3, exactly
    state = dict(bound=Fraction(euler), lp=None, fix=None, cert=None)  # best exact bound and its dual

    def certified() -> bool:
        return state["bound"] > best_T.tetrahedra - 1

    def result(status: str, **kw) -> ExactResult:
        tets = best_T.tet_array()
        assert verify(problem, tets), "exact: internal error, the incumbent does not verify"
        exact_lb = min(best_T.tetrahedra, math.ceil(state["bound"]))
        mip_lb = kw.pop("mip_lb", None) or 0
        lower = best_T.tetrahedra if status in ("certified", "optimal") else max(exact_lb, mip_lb)
        lpb = state["lp"]
        return ExactResult(
            tets=tets, tetrahedra=best_T.tetrahedra, internal_edges=best_T.internal_edges, status=status,
            lower_bound=int(lower), lp_bound=float(lpb) if lpb is not None else float("nan"),
            seconds=time.perf_counter() - t_start, tetrahedralization=best_T, exact_lower_bound=int(exact_lb),
            seed_tetrahedra=seed_count, certificate=state["cert"], timings=timings, **kw)

    if certified():  # Euler: no internal edge
        return result("certified", columns=0, total_columns=0)

    S = _space(problem)
    timings["signs"] = time.perf_counter() - t_start - timings["seed"]
    all_g = np.flatnonzero(S.signs != 0)
    mode = columns if columns != "auto" else ("full" if S.valid <= FULL_COLUMNS else "cg")

    def bound_of(y: np.ndarray, z: np.ndarray, present=None, k: int = 0):
        """Exact Lagrangian bound of the float dual (y, z), its exact form, and its k most negative new columns."""
        Y, Z, bits = _round_dual(y, z, S)
        Ye = S.effective(Y, Z)
        tol = max(1, int((1 << bits) * 1e-9))
        neg, cand, _ = S.scan(Ye, bits, present, k, tol)
        num = S.bound_numerator(Ye, bits, neg, Z)
        return Fraction(num, 1 << bits), (Y, Z, Ye, bits, num), cand

    def record(b: Fraction, exact_dual) -> None:
        Y, Z, Ye, bits, num = exact_dual
        if state["lp"] is None or b > state["lp"]:
            state["lp"], state["fix"] = b, (Ye, bits, num)
            if b > state["bound"]:
                state["bound"] = b
            if b > euler:
                state["cert"] = DualCertificate(Y, bits, b, Z if S.n_cells else None)

    def price(dual: tuple[np.ndarray, np.ndarray], present=None, k: int = 0):
        """The best exact bound of a dual (y, z) and a few scalings of it; the k most negative columns at (y, z)."""
        y, z = dual
        best = None
        for theta in _THETAS:
            b, ex, cand = bound_of(theta * y, theta * z, present, k if theta == 1.0 else 0)
            if theta == 1.0:
                cands = cand
            if best is None or b > best[0]:
                best = (b, ex, theta)
        record(best[0], best[1])
        return best[0], cands, best[2]

    # -- the LP relaxation -------------------------------------------------------
    t_lp = time.perf_counter()
    rounds = 0
    converged = False
    lp_integral = False
    x_support = np.zeros(0, dtype=np.int64)
    master_cols = 0
    if mode == "full" and (remaining() is None or remaining() > 0):
        g, lp = _solve_master(S, P, all_g, deadline)
        rounds = 1
        master_cols = len(g)
        if lp.y is not None:
            y = _dense_dual(S, lp, np.zeros(n**3))
            b, _, _ = price(y)
            converged = lp.status == "optimal"
            log(f"lp ({lp.status}): {lp.objective:.6f} over {len(g)} columns; exact bound {float(b):.6f}")
        if lp.x is not None:
            x_support = g[lp.x > 1e-6]
            if np.all(np.abs(lp.x - np.rint(lp.x)) <= 1e-6):
                lp_integral = accept(S.quads(g[lp.x > 0.5])) or True
    elif mode == "cg":
        # Column generation with in-out stabilisation: ybar, the dual with the best
        # exact bound so far, is the stability centre.  Each round prices the
        # master's dual y and points on the segment from ybar to y (the exact bound
        # is concave in the dual, and a scan costs ~0.1 s at n = 100, far less than a
        # master), moves ybar to the best of them, and adds the columns most
        # negative at y and at ybar.  Rows outside the master keep ybar's values.
        present = np.zeros(S.N, dtype=bool)
        g = np.unique(S.index(np.sort(np.array(pool, dtype=np.int64), axis=1)))
        g = np.union1d(g[S.signs[g] != 0], S.hull_rich(problem, 3))
        present[g] = True
        ybar: tuple[np.ndarray, np.ndarray] | None = None
        bbar = None
        mip_next = 0
        k_add = int(min(100_000, 3 * n * n))
        while not certified():
            rem = remaining()
            if rem is not None and rem <= 0:
                break
            gk, lp = _solve_master(S, P, g, deadline)
            rounds += 1
            master_cols = len(gk)
            if lp.y is None:
                break
            y = _dense_dual(S, lp, np.zeros(n**3) if ybar is None else ybar[0])
            b, cand, theta = price(y, present, k_add)
            pts = [(b, (theta * y[0], theta * y[1]))]
            if ybar is not None:
                for lam in _LAMBDAS:
                    yl = (ybar[0] + lam * (y[0] - ybar[0]), ybar[1] + lam * (y[1] - ybar[1]))
                    bl, ex, _ = bound_of(*yl)
                    record(bl, ex)
                    pts.append((bl, yl))
            bt, yt = max(pts, key=lambda p: p[0])
            if bbar is None or bt > bbar:
                bbar, ybar = bt, yt
            _, _, cand_bar = bound_of(*ybar, present, k_add // 2)
            cand = np.union1d(cand, cand_bar)
            log(f"round {rounds}: master {len(gk)} columns, lp {lp.objective:.6f} ({lp.status}), "
                f"bound {float(b):.6f}, centre {float(bbar):.6f}, new {len(cand)}")
            if lp.x is not None:
                x_support = gk[lp.x > 1e-6]
            if lp.status == "time limit":
                break
            # The master's optimum is at least the LP's: when it is within a hair of
            # t - 1, no dual will ever certify the incumbent t, so look for a better
            # one among the master's support and the nearly tight columns (a small MIP).
            if (lp.x is not None and rounds >= mip_next and lp.objective < best_T.tetrahedra - 1 + _NOT_CERTIFIABLE
                    and (remaining() is None or remaining() > 0)):
                U = best_T.tetrahedra - 1
                Ye, bits, num = state["fix"]
                _, _, near = S.scan(Ye, bits, threshold=min(U * (1 << bits) - num, (1 << bits) // 100))
                cols = np.union1d(near, x_support)
                found = False
                if len(cols) <= _MIP_MAX:
                    cap = time.perf_counter() + _INCUMBENT_MIP_SECONDS
                    st, tets, _ = _mip(S, P, cols, U, cap if deadline is None else min(deadline, cap))
                    found = accept(tets)
                    log(f"incumbent mip: {len(cols)} columns -> {st}, incumbent {best_T.tetrahedra}")
                mip_next = rounds + (1 if found else 5)
            if len(cand) == 0:
                converged = True
                break
            present[cand] = True
            g = np.concatenate([g, cand])
    timings["lp"] = time.perf_counter() - t_lp
    info = dict(columns=int(master_cols), total_columns=S.valid, lp_converged=converged,
                lp_integral=bool(lp_integral), lp_rounds=rounds)
    if certified():
        return result("certified", **info)
    if state["fix"] is None:
        return result("time limit", **info)

    # -- MIP over the columns that can appear in a better solution ---------------
    # Reduced-cost fixing, exact: with the dual Y / 2**bits and its bound L, any
    # tetrahedralization x has  #tets = L + sum over d_s > 0 of d_s x_s, so one with
    # at most U tets uses only columns with d_s <= U - L.
    t_mip = time.perf_counter()
    Y, bits, num = state["fix"]
    mip_status = ""
    mip_lb = None
    mip_cols = 0
    # Stage A: the nearly tight columns (and the LP's support) -- a small MIP that
    # usually finds an optimal tetrahedralization, certified if it meets the bound.
    U = best_T.tetrahedra - 1
    _, _, near = S.scan(Y, bits, threshold=min(U * (1 << bits) - num, (1 << bits) // 100))
    near = np.union1d(near, x_support)
    if 0 < len(near) <= _MIP_MAX and (remaining() is None or remaining() > 0):
        st, tets, _ = _mip(S, P, near, U, deadline)
        accept(tets)
        log(f"mip A: {len(near)} columns -> {st}, incumbent {best_T.tetrahedra}")
    if certified():
        timings["mip"] = time.perf_counter() - t_mip
        return result("certified", mip_columns=len(near), mip_status="A", **info)
    # Stage B: every column that can appear in a better solution.
    U = best_T.tetrahedra - 1
    _, _, sel = S.scan(Y, bits, threshold=U * (1 << bits) - num)
    mip_cols = len(sel)
    status = "time limit"
    if mip_cols > _MIP_MAX:
        mip_status = f"skipped ({mip_cols} columns)"
    elif remaining() is None or remaining() > 0:
        st, tets, dual = _mip(S, P, sel, U, deadline)
        found = accept(tets)
        mip_status = st
        if st == "infeasible" or (st == "optimal" and found):
            status = "optimal"  # HiGHS: nothing better than the incumbent among the columns that could be
        if np.isfinite(dual):
            mip_lb = min(best_T.tetrahedra, math.ceil(dual - 1e-6))
        log(f"mip B: {mip_cols} columns -> {st}, dual bound {dual}, incumbent {best_T.tetrahedra}")
    timings["mip"] = time.perf_counter() - t_mip
    if certified():
        status = "certified"
    return result(status, mip_columns=mip_cols, mip_status=mip_status, mip_lb=mip_lb, **info)
