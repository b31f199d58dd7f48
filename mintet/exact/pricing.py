"""Pricing: exact reduced costs of all C(n, 4) columns for a dual, and the Lagrangian bound they give.

A dual lives on the rows it uses: :class:`Dual` holds float values on sorted
triangle ranks (every other triangle row has dual 0) and one value per cell
row.  :func:`round_dual` makes it exact, integers over 2**bits
(:class:`ExactDual`); :func:`price` folds the cell duals onto the facets'
triangles and runs the compiled scan (``mintet._core.price``: orientation
signs on the fly, exact integer reduced costs, threads, sound pruning; see
mintet/core/pricing.hpp), in this process or split by first vertex over
Ray workers (:mod:`mintet.exact.distributed`).  :func:`price_combinations`
prices many exact combinations of two duals (:class:`CombinedDual`) in one
pass that reads each dual's table once; :func:`round_plan` names the ones a
column-generation round prices.  It returns the exact bound
y.b + sum_s min(0, d_s) -- the bound of
:func:`mintet.certificate.lagrangian_bound` --, the most negative new
columns and the columns below a threshold (reduced-cost fixing).
:func:`certificate_of` writes the dual as a
:class:`mintet.certificate.Certificate` (README "Certificates").
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .. import certificate as C
from .model import Model

__all__ = ["Dual", "ExactDual", "CombinedDual", "Priced", "round_dual", "effective", "price", "price_many",
           "price_combinations", "RoundPlan", "round_plan", "dual_bits", "certificate_of",
           "certificate_bound",
           "default_threads", "blocks"]

_I64 = np.iinfo(np.int64)


@dataclass(frozen=True, eq=False)
class Dual:
    """A float dual: ``y`` on the triangle ranks ``rows`` (sorted, no repeats; 0 elsewhere), ``z`` per cell row."""

    rows: np.ndarray
    y: np.ndarray
    z: np.ndarray

    def scaled(self, theta: float) -> "Dual":
        return Dual(self.rows, theta * self.y, theta * self.z)

    def toward(self, other: "Dual", lam: float) -> "Dual":
        """self + lam (other - self), on the union of both supports."""
        return self.segment(other, (lam,))[0]

    def segment(self, other: "Dual", lams) -> list["Dual"]:
        """[self.toward(other, lam) for lam in lams], the union of the supports formed once."""
        if np.array_equal(self.rows, other.rows):
            rows, a, b = self.rows, self.y, other.y
        else:
            rows = np.union1d(self.rows, other.rows)
            a = np.zeros(len(rows))
            b = np.zeros(len(rows))
            a[np.searchsorted(rows, self.rows)] = self.y
            b[np.searchsorted(rows, other.rows)] = other.y
        return [Dual(rows, a + lam * (b - a), self.z + lam * (other.z - self.z)) for lam in lams]


@dataclass(frozen=True, eq=False)
class ExactDual:
    """An exact dual: integers ``Y`` on ``rows`` and ``Z`` per cell row, over the denominator 2**bits
    (or over ``denominator`` when given: a certificate's may be any positive integer)."""

    rows: np.ndarray
    Y: np.ndarray
    Z: np.ndarray
    bits: int
    denominator: int | None = None

    @property
    def one(self) -> int:
        return self.denominator if self.denominator is not None else 1 << self.bits


class CombinedDual:
    """The exact dual (sum_b coefs[b] bases[b]) / 2**(bits + shift) of exact duals with one ``bits``:
    :class:`ExactDual`'s fields, formed on first use (a round prices ten such duals and keeps one or two,
    and at n = 1000 each has millions of rows)."""

    def __init__(self, bases: list[ExactDual], coefs: tuple[int, ...], shift: int):
        self.bases, self.coefs = list(bases), tuple(int(c) for c in coefs)
        self.bits = bases[0].bits + int(shift)
        self.denominator = None
        self._made: ExactDual | None = None

    @property
    def one(self) -> int:
        return 1 << self.bits

    def exact(self) -> ExactDual:
        """The combination as an :class:`ExactDual` (on the union of the bases' rows, zeros dropped)."""
        if self._made is None:
            used = [(c, e) for c, e in zip(self.coefs, self.bases) if c]
            rows = used[0][1].rows
            for _, e in used[1:]:
                rows = np.union1d(rows, e.rows)
            Y = np.zeros(len(rows), dtype=np.int64)
            Z = np.zeros(len(self.bases[0].Z), dtype=np.int64)
            for c, e in used:
                Y[np.searchsorted(rows, e.rows)] += c * np.asarray(e.Y, dtype=np.int64)
                Z += c * np.asarray(e.Z, dtype=np.int64)
            keep = Y != 0
            self._made = ExactDual(rows[keep], Y[keep], Z, self.bits)
        return self._made

    rows = property(lambda self: self.exact().rows)
    Y = property(lambda self: self.exact().Y)
    Z = property(lambda self: self.exact().Z)


@dataclass(frozen=True, eq=False)
class Priced:
    """What :func:`price` found: 2**bits times the bound (``numerator``), the candidates, the selection."""

    dual: ExactDual
    numerator: int
    best: np.ndarray  # sorted columns: the k most negative new ones
    below: np.ndarray  # sorted columns with D <= threshold
    columns: int  # non-degenerate columns whose reduced cost was computed (the rest were pruned)

    @property
    def bound(self) -> Fraction:
        return Fraction(self.numerator, self.dual.one)


def default_threads() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _clean(v: np.ndarray) -> np.ndarray:
    return np.clip(np.nan_to_num(v, nan=0.0, posinf=0.0, neginf=0.0), -(2.0**36), 2.0**36)


def dual_bits(d: Dual) -> int:
    """The most bits :func:`round_dual` may give d: |Y|, |Z| <= 2**40 / 4 after rounding."""
    m = max(float(np.abs(_clean(d.y)).max(initial=0.0)), float(np.abs(_clean(d.z)).max(initial=0.0)))
    return int(min(40, max(0, math.floor(40 - math.log2(4.0 * m + 1.0)))))


def round_dual(d: Dual, bits: int | None = None) -> ExactDual:
    """Dyadic rounding (Y, Z) / 2**bits of a float dual, with bits as large as exactness allows
    (:func:`dual_bits`), or the ``bits`` given (at most that: duals rounded alike can be combined).

    Non-finite entries become 0 and huge ones are clipped: any dual gives a
    valid bound, so this only keeps the exact evaluation in range (|Y|, |Z|
    <= 2**40 / 4 after rounding; the scan is exact up to 2**60).
    """
    top = dual_bits(d)
    bits = top if bits is None else int(bits)
    if not 0 <= bits <= top:
        raise ValueError(f"bits must be in 0..{top} for this dual")
    Y = np.rint(_clean(d.y) * float(1 << bits)).astype(np.int64)
    Z = np.rint(_clean(d.z) * float(1 << bits)).astype(np.int64)
    keep = Y != 0
    return ExactDual(d.rows[keep], Y[keep], Z, bits)


def effective(M: Model, e: ExactDual) -> tuple[np.ndarray, np.ndarray]:
    """(rows, W): Y with each polygonal-facet triangle t set to h_t * (sum of its polygon edges' cell duals).

    A cell row's dual enters the reduced cost of every tet on one of its
    triangles with coefficient 1 = A[t, s] h_t, so this folds the cell rows
    into the triangle-indexed scan (a polygon triangle's own entry, which is
    no row, is replaced).  Exact integers in, exact integers out.
    """
    if not M.n_cells:
        return e.rows, e.Y
    Zp = np.concatenate([np.asarray(e.Z, dtype=np.int64), np.zeros(1, dtype=np.int64)])
    keep = ~np.isin(e.rows, M.ptri_rank)
    rows = np.concatenate([e.rows[keep], M.ptri_rank])
    W = np.concatenate([e.Y[keep], M.ptri_sign * Zp[M.ptri_cells].sum(axis=1)])
    order = np.argsort(rows, kind="stable")
    return rows[order], W[order]


def blocks(M: Model, k: int) -> list[tuple[int, int]]:
    """k ranges [lo, hi) of first vertices with about equal numbers of columns (a split of the scan)."""
    n = M.n
    work = np.diff(M.t4)  # columns with first vertex a
    cum = np.cumsum(work)
    cuts = [0] + [int(np.searchsorted(cum, cum[-1] * i / k)) + 1 for i in range(1, k)] + [n]
    cuts = sorted(set(min(max(c, 0), n) for c in cuts))
    return [(lo, hi) for lo, hi in zip(cuts[:-1], cuts[1:]) if lo < hi]


def _k_smallest(cost: np.ndarray, cols: np.ndarray, k: int) -> np.ndarray:
    """The columns of the k smallest (cost, column) pairs, in no order: by D, ties by column, as the
    scan chooses (a partition, not a sort: the blocks of a split scan bring k each)."""
    kth = np.partition(cost, k - 1)[k - 1]
    below = cost < kth
    tied = np.flatnonzero(cost == kth)
    tied = tied[np.argsort(cols[tied], kind="stable")[:k - int(np.count_nonzero(below))]]
    return np.concatenate([cols[below], cols[tied]])


def price(M: Model, e: ExactDual, present: np.ndarray | None = None, k_best: int = 0, tol: int = 0,
          threshold: int | None = None, *, threads: int | None = None, prune: bool = True,
          executor=None) -> Priced:
    """Price every column at the exact dual e: the bound, the k_best most negative columns with
    D < -tol not in ``present`` (sorted), and every column with D <= ``threshold``.

    D = 2**bits * d_s is exact; ties between equal D are broken by column
    index, so the answer does not depend on the threads or the split.
    ``executor`` (a :class:`mintet.exact.distributed.RayPricing`) spreads the
    scan over Ray workers: the same answer.
    """
    return price_many(M, [e], present, [k_best], [tol], threshold, threads=threads, prune=prune,
                      executor=executor)[0]


def price_many(M: Model, duals: list[ExactDual], present: np.ndarray | None = None, k_best=None, tol=None,
               threshold: int | None = None, *, threads: int | None = None, prune: bool = True,
               executor=None) -> list[Priced]:
    """:func:`price` for several duals in one pass over the columns (each sign is computed once).

    ``k_best`` and ``tol`` are per dual (default 0); ``threshold`` selects for the first dual only.
    """
    folded = [effective(M, e) for e in duals]
    linear = [_linear(M, r, w, e.Z) for (r, w), e in zip(folded, duals)]
    return _scan(M, duals, folded, None, linear, present, k_best, tol, threshold, threads, prune, executor)


def price_combinations(M: Model, bases: list[ExactDual], coefs: list[tuple[int, ...]], shift: int,
                       present: np.ndarray | None = None, k_best=None, tol=None, threshold: int | None = None, *,
                       threads: int | None = None, prune: bool = True, executor=None) -> list[Priced]:
    """:func:`price_many` for the duals (sum_b coefs[j][b] bases[b]) / 2**(bits + shift), each with one or
    two nonzero coefficients: one pass that reads each base's table once, whatever the number of duals.

    The bases share ``bits``; each result's ``dual`` is a :class:`CombinedDual` (exact, formed on first
    use).  The bound is linear in the dual but for the negative sum, which the scan computes per dual.
    """
    if len({e.bits for e in bases}) != 1 or any(e.denominator is not None for e in bases):
        raise ValueError("the bases of combinations must share bits and have no other denominator")
    combos = []
    for c in coefs:
        nz = [(b, int(x)) for b, x in enumerate(c) if x]
        if len(c) != len(bases) or not 1 <= len(nz) <= 2:
            raise ValueError("a combination has one coefficient per base, one or two of them nonzero")
        combos.append((*nz[0], *(nz[1] if len(nz) == 2 else (-1, 0))))
    duals = [CombinedDual(bases, c, shift) for c in coefs]
    folded = [effective(M, e) for e in bases]
    base_linear = [_linear(M, r, w, e.Z) for (r, w), e in zip(folded, bases)]
    linear = [sum(int(x) * L for x, L in zip(c, base_linear)) for c in coefs]
    return _scan(M, duals, folded, combos, linear, present, k_best, tol, threshold, threads, prune, executor)


@dataclass(frozen=True, eq=False)
class RoundPlan:
    """A column-generation round's duals as combinations of two tables (:func:`round_plan`): the
    ``bases``, ``coefs``, ``k_best`` and ``tol`` arguments of :func:`price_combinations`."""

    bases: list[ExactDual]
    coefs: list[tuple[int, ...]]
    k_best: list[int]
    tol: list[int]


def round_plan(dual: Dual, k: int, thetas, shift: int, centre: Dual | None = None, lams=()) -> RoundPlan:
    """The duals one round prices, as exact combinations over 2**shift of ``dual`` and ``centre`` rounded
    alike: theta * dual for each theta (the k most negative columns at the first; with no centre, k // 2 at
    each other), then (1 - lam) centre + lam dual for each lam and the centre itself (k // 2 columns).

    >>> plan = round_plan(y, 1000, (1.0, 0.5), 10, centre=c, lams=(0.25,))
    >>> plan.coefs, plan.k_best
    ([(1024, 0), (512, 0), (256, 768), (0, 1024)], [1000, 0, 0, 500])
    """
    one = 1 << shift
    scales = [round(t * one) for t in thetas]
    steps = [round(lam * one) for lam in lams] if centre is not None else []
    tables = [dual] + ([centre] if centre is not None else [])
    # The combinations then have bits + shift, the precision (and range) of one dual rounded alone.
    bits = max(0, min(dual_bits(d) for d in tables) - shift)
    bases = [round_dual(d, bits) for d in tables]
    pad = (0,) * (len(bases) - 1)
    coefs = [(t, *pad) for t in scales] + [(s, one - s) for s in steps]
    ks = [k] + [0 if centre is not None else k // 2] * (len(scales) - 1) + [0] * len(steps)
    if centre is not None:
        coefs.append((0, one))
        ks.append(k // 2)
    return RoundPlan(bases, coefs, ks, [max(1, int((1 << (bits + shift)) * 1e-9))] * len(coefs))


def _linear(M: Model, r: np.ndarray, w: np.ndarray, Z) -> int:
    """The bound's numerator but for the negative sum: y.b over the hull triangles plus the cell duals."""
    at = np.minimum(np.searchsorted(r, M.hull_rank), max(len(r) - 1, 0))
    on = (r[at] == M.hull_rank) if len(r) else np.zeros(len(M.hull_rank), dtype=bool)
    rhs = int(np.sum(M.hull_sign[on] * w[at[on]]))  # |rhs| < 2**40 * 2n: exact in int64
    return rhs + int(np.asarray(Z, dtype=np.int64).sum())


def _scan(M, duals, folded, combos, linear, present, k_best, tol, threshold, threads, prune, executor):
    m = len(duals)
    k_best = [0] * m if k_best is None else [int(k) for k in k_best]
    tol = [0] * m if tol is None else [int(t) for t in tol]
    rows = [np.ascontiguousarray(r, dtype=np.int64) for r, _ in folded]
    W = [np.ascontiguousarray(w, dtype=np.int64) for _, w in folded]
    present = np.zeros(0, dtype=np.int64) if present is None else np.ascontiguousarray(present, dtype=np.int64)
    if threshold is not None:
        threshold = int(min(max(threshold, _I64.min), _I64.max))
    args = dict(ones=[e.one for e in duals], k_best=k_best, tol=tol, threshold=threshold, prune=prune)
    if combos is not None:
        args["combos"] = combos
    if executor is not None:
        parts = executor.scan(M, rows, W, present, args)
    else:
        from .. import _core

        parts = [_core.price_many(M.points, rows, W, present=present, threads=threads or default_threads(), **args)]
    below = np.sort(np.concatenate([np.asarray(p["below"], dtype=np.int64) for p in parts]))
    columns = sum(int(p["columns"]) for p in parts)
    out = []
    for j, e in enumerate(duals):
        neg = sum((int(p["neg_hi"][j]) << 64) + int(p["neg_lo"][j]) for p in parts)
        best = np.concatenate([np.asarray(p["best"][j], dtype=np.int64) for p in parts])
        if len(parts) > 1 and len(best) > k_best[j]:
            cost = np.concatenate([np.asarray(p["best_cost"][j], dtype=np.int64) for p in parts])
            best = _k_smallest(cost, best, k_best[j])
        out.append(Priced(e, linear[j] + neg, np.sort(best), below if j == 0 else below[:0], columns))
    return out


def reduced_costs(M: Model, e: ExactDual, g: np.ndarray) -> np.ndarray:
    """D = one * d_s of the columns g at the exact dual e (int64, exact; int64 max for coplanar 4-subsets)."""
    rows, W = effective(M, e)
    Q = M.quads(g)
    v = np.zeros(len(Q), dtype=np.int64)
    for cols, sign in (([0, 1, 2], 1), ([0, 1, 3], -1), ([0, 2, 3], 1), ([1, 2, 3], -1)):
        r = M.triangle_rank(Q[:, cols])
        at = np.minimum(np.searchsorted(rows, r), max(len(rows) - 1, 0))
        w = np.where(rows[at] == r, W[at], 0) if len(rows) else np.zeros(len(r), dtype=np.int64)
        v += sign * w
    s = M.signs(g).astype(np.int64)
    return np.where(s != 0, e.one - s * v, _I64.max)


def certificate_of(M: Model, e: ExactDual, bound: Fraction) -> C.Certificate:
    """The :class:`mintet.certificate.Certificate` of the exact dual e whose bound is ``bound``.

    Only the rows with a nonzero dual are listed; the triangles of polygonal
    facets are no rows (their cell rows stand for them).
    """
    keep = (e.Y != 0) & ~np.isin(e.rows, M.ptri_rank)
    tris = M.triangles(e.rows[keep])
    cells = [(F, (min(u, w), max(u, w)), int(z))
             for (u, w), F, z in zip(M.cell_edges, M.cell_facets, np.asarray(e.Z).tolist()) if z]
    return C.Certificate(1 << int(e.bits), [tuple(t) for t in tris.tolist()], e.Y[keep].tolist(),
                         cells, bound, math.ceil(bound))


_SCAN_LIMIT = 1 << 60  # the compiled scan's exactness range for numerators and the denominator


def certificate_bound(points, cert: C.Certificate) -> Fraction:
    """The Lagrangian bound of a certificate on ``points`` by the compiled scan (the fast side of
    ``mintet verify``; :func:`mintet.certificate.lagrangian_bound` is the independent reference).

    The rows are checked against mintet's own hull: CertificateError (with the
    reference checker's reasons) for a triangle outside the points or inside a
    polygonal facet, a cell row of a facet or edge the hull does not have, or
    points the model does not cover.  Numerators beyond 2**60 take the
    reference scan (exact either way).
    """
    from ..errors import InputError
    from ..problem import prepare
    from .model import check_supported, model

    D = int(cert.denominator)
    big = max([D] + [abs(int(y)) for y in cert.triangle_duals] + [abs(int(z)) for _, _, z in cert.cell_rows])
    if big > _SCAN_LIMIT:
        return C.lagrangian_bound(points, cert)
    try:
        problem = prepare(points)
        check_supported(problem)
    except InputError as exc:
        raise C.CertificateError(f"the points do not fit the model: {exc}") from None
    M = model(problem)
    n = M.n
    tris = np.asarray(cert.triangles, dtype=np.int64).reshape(-1, 3)
    bad = np.flatnonzero((tris[:, 0] < 0) | (tris[:, 2] >= n))
    if len(bad):
        raise C.CertificateError(f"triangle {tris[bad[0]].tolist()} refers to a point outside 0..{n - 1}")
    ranks = M.triangle_rank(tris)
    inside = np.flatnonzero(np.isin(ranks, M.ptri_rank))
    if len(inside):
        raise C.CertificateError(f"triangle {tris[inside[0]].tolist()} lies in a polygonal hull facet, whose tets "
                                 f"are counted by its edge rows, not by triangle rows")
    where = {(F, (min(u, w), max(u, w))): i for i, ((u, w), F) in enumerate(zip(M.cell_edges, M.cell_facets))}
    facets = {F for F, _ in where}
    Z = np.zeros(M.n_cells, dtype=np.int64)
    for F, (u, w), z in cert.cell_rows:
        if F not in facets:
            raise C.CertificateError(f"{list(F)} is not a polygonal hull facet of these points")
        if (F, (u, w)) not in where:
            raise C.CertificateError(f"[{u}, {w}] is not an edge of the facet {list(F)}")
        Z[where[F, (u, w)]] = z
    order = np.argsort(ranks)
    e = ExactDual(ranks[order], np.asarray(cert.triangle_duals, dtype=np.int64).reshape(-1)[order], Z, 0, D)
    return price(M, e).bound
