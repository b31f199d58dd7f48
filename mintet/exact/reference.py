"""The reference pricing: the numpy scan over a table of all C(n, 4) signs (n <= 200).

This is the solver's first pricing, kept as the oracle the compiled scan
(:mod:`mintet.exact.pricing`, ``mintet._core.price``) is tested against and
as the OLD side of ``tests/bench/bench_exact.py``.  :class:`Space` holds every
4-subset's exact orientation sign (one byte each) and the triangle tables by
code (a*n + b)*n + c; a dual is a dense vector Y over those codes, over the
denominator 2**bits.  :func:`scan` evaluates every reduced cost exactly in
int64; :func:`bound_numerator` gives 2**bits times the Lagrangian bound
y.b + sum_s min(0, d_s) (the bound of :func:`mintet.certificate.lagrangian_bound`).
"""

from __future__ import annotations

import weakref
from itertools import combinations

import numpy as np

from ..predicates import orient3d_signs
from ..problem import Problem

__all__ = ["Space", "space", "effective", "scan", "bound_numerator", "check_exact", "MAX_BITS"]

# Exactness of the int64 scan: |Y| <= 2**MAX_BITS and bits <= MAX_BITS keep
# every reduced cost below 2**47 and every block sum below 2**62.
MAX_BITS = 44
_SUM_BLOCK = 1 << 15


class Space:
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
        # What pricing.effective() folds, gathered once: codes, h_t and cell rows (-1 -> the zero pad).
        self.ptri_codes = self.tcode[self.ptri]
        self.ptri_sign = tri_sign[self.ptri]
        self.ptri_cells = np.where(self.tri_cells[self.ptri] < 0, self.n_cells, self.tri_cells[self.ptri])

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

_CACHE: "weakref.WeakKeyDictionary[Problem, Space]" = weakref.WeakKeyDictionary()


def space(problem: Problem) -> Space:
    """The column space of a prepared problem, built once per problem."""
    S = _CACHE.get(problem)
    if S is None:
        S = Space(problem)
        _CACHE[problem] = S
    return S


def effective(S: Space, Y: np.ndarray, Z: np.ndarray | None) -> np.ndarray:
    """Y with each polygonal-facet triangle t set to h_t * (sum of its polygon edges' cell duals Z).

    A cell row's dual enters the reduced cost of every tet on one of its
    triangles with coefficient 1 = A[t, s] h_t, so this folds the cell rows
    into the triangle-indexed scan.  Exact integers in, exact integers out.
    """
    if not S.n_cells:
        return Y
    Zp = np.concatenate([np.asarray(Z, dtype=np.int64), np.zeros(1, dtype=np.int64)])
    Y = Y.copy()
    Y[S.ptri_codes] = S.ptri_sign * Zp[S.ptri_cells].sum(axis=1)
    return Y


def scan(S: Space, Y: np.ndarray, bits: int, present: np.ndarray | None = None, k_best: int = 0,
         tol: int = 0, threshold: int | None = None):
    """Exact reduced costs D = 2**bits * d of every column for the dual Y / 2**bits.

    Returns (sum of the negative D as a Python int, the up to ``k_best``
    columns not ``present`` with the most negative D < -tol, and -- when
    ``threshold`` is given -- every column with D <= threshold).
    """
    n = S.n
    one = np.int64(1) << np.int64(bits)
    neg_total = 0
    best_g: list[np.ndarray] = []
    best_d: list[np.ndarray] = []
    below: list[np.ndarray] = []
    nn = n * n
    for a in range(n - 3):
        lo, hi = int(S.offsets[a]), int(S.offsets[a + 1])
        s0 = int(S.sfx[a])
        base = a * nn
        s = S.signs[lo:hi].astype(np.int64)
        v = Y[base + S.k_bc[s0:]] - Y[base + S.k_bd[s0:]] + Y[base + S.k_cd[s0:]] - Y[S.tcode[s0:]]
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

def bound_numerator(S: Space, Y: np.ndarray, bits: int, neg_total: int, Z: np.ndarray | None = None) -> int:
    """2**bits times the Lagrangian bound y.b + sum min(0, d), exactly (cell rows have b = 1)."""
    cells = 0 if Z is None or not S.n_cells else sum(int(z) for z in np.asarray(Z, dtype=np.int64))
    return int(np.dot(S.hull_sign, Y[S.hull_codes])) + cells + neg_total



def check_exact(S: Space, Y: np.ndarray, bits: int, Z: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(Y, Z) as int64 after checking they fit the exact int64 scan; ValueError saying what does not.

    Y is indexed by triangle code (a*n + b)*n + c (length n**3), Z has one
    entry per polygon edge (:func:`mintet.exact.model.cell_edges`; zeros when
    None); the scan is exact for |Y| <= 2**44, |Z| <= 2**42, 0 <= bits <= 44.
    """
    Y = np.asarray(Y)
    n = S.n
    if Y.shape != (n**3,) or Y.dtype.kind not in "iu":
        raise ValueError(f"numerators must be an integer vector of length n**3 = {n**3}")
    Y = Y.astype(np.int64)
    Z = np.zeros(S.n_cells, dtype=np.int64) if Z is None else np.asarray(Z)
    if Z.shape != (S.n_cells,) or (S.n_cells and Z.dtype.kind not in "iu"):
        raise ValueError(f"cells must be an integer vector of length {S.n_cells} (one per polygon edge)")
    Z = Z.astype(np.int64)
    if (not (0 <= int(bits) <= MAX_BITS) or int(np.abs(Y[S.tcode]).max(initial=0)) > (1 << MAX_BITS)
            or int(np.abs(Z).max(initial=0)) > (1 << (MAX_BITS - 2))):
        raise ValueError(f"dual too large for exact evaluation (need |Y| <= 2**{MAX_BITS}, "
                         f"|Z| <= 2**{MAX_BITS - 2}, 0 <= bits <= {MAX_BITS})")
    return Y, Z
