"""Pricing: exact reduced costs of all C(n, 4) columns for a dual, and the Lagrangian bound they give.

A dual is rounded to dyadic rationals (Y, Z) / 2**bits (:func:`round_dual`);
the cell duals Z of polygonal facets are folded onto the facets' triangles
(:func:`effective`), and one pass over every non-degenerate 4-subset
(:func:`scan`) gives each column's reduced cost D = 2**bits * d_s exactly in
int64, the sum of the negative ones, the most negative new columns, and the
columns below a threshold (for reduced-cost fixing).  The bound itself,
y.b + sum_s min(0, d_s), is :func:`bound_numerator` / 2**bits; it is the
Lagrangian bound of :func:`mintet.certificate.lagrangian_bound`, which the
result's certificate (:func:`certificate_of`, format in README
"Certificates") lets anyone re-derive independently.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from .. import certificate as C
from ..problem import Problem
from .model import Space

__all__ = ["effective", "scan", "bound_numerator", "round_dual", "check_exact", "certificate_of", "MAX_BITS"]

# Exactness of the int64 pricing: |Y| <= 2**MAX_BITS and bits <= MAX_BITS keep
# every reduced cost below 2**47 and every block sum below 2**62.
MAX_BITS = 44
_SUM_BLOCK = 1 << 15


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
    entry per polygon edge (:func:`~mintet.exact.model.cell_edges`; zeros when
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


def round_dual(y: np.ndarray, z: np.ndarray, S: Space) -> tuple[np.ndarray, np.ndarray, int]:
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


def certificate_of(problem: Problem, S: Space, Y: np.ndarray, bits: int, bound: Fraction,
                   Z: np.ndarray | None = None) -> C.Certificate:
    """The :class:`mintet.certificate.Certificate` of the dual (Y, Z) / 2**bits whose bound is ``bound``.

    Only the rows with a nonzero dual are listed; the triangles of polygonal
    facets are dropped (their cell rows stand for them), and the volume row's
    dual is already folded into the triangle rows.
    """
    Y = np.asarray(Y, dtype=np.int64)
    keep = (Y[S.tcode] != 0) & ~S.ptri
    tris = S.tri[keep]
    cells = []
    if Z is not None and S.n_cells:
        facet_of = [tuple(sorted(int(v) for v in p)) for p in problem.hull.polygons if len(p) > 3
                    for _ in range(len(p))]
        for (u, w), F, z in zip(S.cell_edges, facet_of, np.asarray(Z).tolist()):
            if z:
                cells.append((F, (min(u, w), max(u, w)), int(z)))
    return C.Certificate(1 << int(bits), [tuple(t) for t in tris.tolist()], Y[S.tcode][keep].tolist(),
                         cells, bound, math.ceil(bound))
