"""Exact orientation predicates: a floating-point filter with an exact fallback.

``orient(a, b, c, d)`` is the sign of det[b - a, c - a, d - a]: +1 when d lies on
the side of plane abc from which a, b, c appear counter-clockwise, -1 on the
other side, 0 when the four points are coplanar.  Every sign is decided either
by a float evaluation whose rigorous error bound (Shewchuk's orient3d stage A)
is smaller than its magnitude, or by exact integer arithmetic on the floats'
exact binary values.  No epsilon ever decides a sign.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import chain, combinations, islice
from math import lcm

import numpy as np

__all__ = [
    "orient3d",
    "orient3d_exact",
    "orient3d_signs",
    "plane_signs",
    "has_coplanar_quadruple",
    "SignCache",
    "exact_coordinates",
    "det6_exact",
    "int_array",
    "det6_array",
]

_EPS = 2.0**-53
# Shewchuk, "Adaptive precision floating-point arithmetic", orient3d stage A.
_O3D_ERRBOUND_A = (7.0 + 56.0 * _EPS) * _EPS
# Below this permanent the stage-A bound may be invalidated by underflow.
_TINY = 1e-280


def orient3d_exact(a, b, c, d) -> int:
    """Exact sign of det[b-a, c-a, d-a] for float (or rational) 3-vectors.

    Each coordinate is an exact rational (a float's binary value); scaled to a
    common denominator they become Python integers, whose determinant is exact.
    """
    ratios = [Fraction(x).as_integer_ratio() for x in (*a, *b, *c, *d)]
    den = lcm(*(q for _, q in ratios))
    v = [p * (den // q) for p, q in ratios]
    det = _det_int(v[0:3], v[3:6], v[6:9], v[9:12])
    return (det > 0) - (det < 0)


def _det_int(pa, pb, pc, pd) -> int:
    """det[b-a, c-a, d-a] on integer 3-tuples (exact, Python ints)."""
    ax, ay, az = pa
    bx, by, bz = pb[0] - ax, pb[1] - ay, pb[2] - az
    cx, cy, cz = pc[0] - ax, pc[1] - ay, pc[2] - az
    dx, dy, dz = pd[0] - ax, pd[1] - ay, pd[2] - az
    return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx)


def _filtered(a, b, c, d) -> int | None:
    """The orientation sign when the float evaluation certifies it, else None."""
    adx, ady, adz = a[0] - d[0], a[1] - d[1], a[2] - d[2]
    bdx, bdy, bdz = b[0] - d[0], b[1] - d[1], b[2] - d[2]
    cdx, cdy, cdz = c[0] - d[0], c[1] - d[1], c[2] - d[2]
    bc = bdy * cdz - bdz * cdy
    ca = cdy * adz - cdz * ady
    ab = ady * bdz - adz * bdy
    det = adx * bc + bdx * ca + cdx * ab
    perm = (
        (abs(bdy * cdz) + abs(bdz * cdy)) * abs(adx)
        + (abs(cdy * adz) + abs(cdz * ady)) * abs(bdx)
        + (abs(ady * bdz) + abs(adz * bdy)) * abs(cdx)
    )
    bound = _O3D_ERRBOUND_A * perm
    # Shewchuk's det is det[a-d, b-d, c-d] = -det[b-a, c-a, d-a].
    if perm > _TINY:
        if det > bound:
            return -1
        if -det > bound:
            return 1
    return None


def orient3d(a, b, c, d) -> int:
    """Filtered exact orientation sign of four points given as float 3-sequences."""
    s = _filtered(a, b, c, d)
    return orient3d_exact(a, b, c, d) if s is None else s


def orient3d_signs(points: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Exact orientation signs (int8) of many index quadruples (k x 4) of ``points``."""
    quads = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    out = np.zeros(len(quads), dtype=np.int8)
    if len(quads) == 0:
        return out
    P = points
    a, b, c, d = (P[quads[:, i]] for i in range(4))
    # An overflow makes det or perm inf or NaN, and the comparisons below False: exact fallback.
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        ad, bd, cd = a - d, b - d, c - d
        adx, ady, adz = ad[:, 0], ad[:, 1], ad[:, 2]
        bdx, bdy, bdz = bd[:, 0], bd[:, 1], bd[:, 2]
        cdx, cdy, cdz = cd[:, 0], cd[:, 1], cd[:, 2]
        det = adx * (bdy * cdz - bdz * cdy) + bdx * (cdy * adz - cdz * ady) + cdx * (ady * bdz - adz * bdy)
        perm = (
            (np.abs(bdy * cdz) + np.abs(bdz * cdy)) * np.abs(adx)
            + (np.abs(cdy * adz) + np.abs(cdz * ady)) * np.abs(bdx)
            + (np.abs(ady * bdz) + np.abs(adz * bdy)) * np.abs(cdx)
        )
        bound = _O3D_ERRBOUND_A * perm
        sure = (np.abs(det) > bound) & (perm > _TINY)
    out[sure & (det > 0)] = -1
    out[sure & (det < 0)] = 1
    qs = np.sort(quads, axis=1)
    repeated = (qs[:, 1:] == qs[:, :-1]).any(axis=1)
    for i in np.flatnonzero(~sure & ~repeated):
        q = quads[i]
        out[i] = orient3d_exact(P[q[0]], P[q[1]], P[q[2]], P[q[3]])
    return out


def has_coplanar_quadruple(points: np.ndarray, chunk: int = 65536) -> bool:
    """Are some four of ``points`` coplanar?  Exact, over all C(n, 4) quadruples, in chunks.

    The pure-Python twin of ``mintet._core.Problem.has_coplanar_quadruple`` (which
    the tool uses; this one is for running without the extension).
    """
    quads = combinations(range(len(points)), 4)
    while True:
        block = np.fromiter(chain.from_iterable(islice(quads, chunk)), dtype=np.int64).reshape(-1, 4)
        if len(block) == 0:
            return False
        if (orient3d_signs(points, block) == 0).any():
            return True


def plane_signs(points: np.ndarray, tris: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
    """Exact signs orient(t0, t1, t2, p) for every triangle t (rows) and point p (columns).

    A BLAS filter evaluates every plane at every point; only entries within a
    (generous, first-order rigorous) error bound of zero are recomputed by
    :func:`orient3d_signs`.  Used for the all-pairs checks (hull, convexity).
    """
    P = points
    idx = np.arange(len(P)) if idx is None else np.asarray(idx)
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    A, B, C = P[tris[:, 0]], P[tris[:, 1]], P[tris[:, 2]]
    # Coordinates near the float range overflow here; such entries fail the filter below.
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        v, w = B - A, C - A
        nrm = np.cross(v, w)
        # |N_i| bounds |n_i| including its rounding: |v_j w_k| + |v_k w_j|.
        absn = np.stack(
            [
                np.abs(v[:, 1] * w[:, 2]) + np.abs(v[:, 2] * w[:, 1]),
                np.abs(v[:, 2] * w[:, 0]) + np.abs(v[:, 0] * w[:, 2]),
                np.abs(v[:, 0] * w[:, 1]) + np.abs(v[:, 1] * w[:, 0]),
            ],
            axis=1,
        )
        off = np.einsum("ij,ij->i", nrm, A)
        absoff = np.einsum("ij,ij->i", absn, np.abs(A))
    Q = P[idx]
    out = np.empty((len(tris), len(idx)), dtype=np.int8)
    chunk = max(1, 4_000_000 // max(1, len(idx)))
    for s in range(0, len(tris), chunk):
        e = min(len(tris), s + chunk)
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            val = nrm[s:e] @ Q.T - off[s:e, None]
            bound = 64.0 * _EPS * (absn[s:e] @ np.abs(Q).T + absoff[s:e, None]) + 1e-300
            # ~(|val| > bound), not |val| <= bound: an overflowed (inf or NaN) value is unsure.
            unsure = ~(np.abs(val) > bound)
        blk = np.sign(np.where(unsure, 0.0, val)).astype(np.int8)
        # A triangle's own vertices are on its plane: sign 0 without arithmetic.
        own = (tris[s:e, :, None] == idx[None, None, :]).any(axis=1)
        blk[own] = 0
        unsure = np.argwhere(unsure & ~own)
        if len(unsure):
            quads = np.column_stack([tris[s + unsure[:, 0]], idx[unsure[:, 1]]])
            blk[unsure[:, 0], unsure[:, 1]] = orient3d_signs(P, quads)
        out[s:e] = blk
    return out


def _mantissas(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """(M, s, k) with point coordinate * 2**k = M * 2**s exactly: M int64 (|M| < 2**53), s >= 0.

    k is the smallest shift that makes every coordinate an integer.  From
    x = m * 2**e (frexp), M0 = m * 2**53 is an exact int64 and x * 2**k =
    M0 * 2**(e - 53 + k); a negative exponent is absorbed by M0's trailing
    zeros (k covers every fractional bit), so the right shift is exact.
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    m, e = np.frexp(P)
    M = (m * 2.0**53).astype(np.int64)  # |m| in [0.5, 1) has at most 53 bits: exact
    e = e.astype(np.int64)
    nz = M != 0
    low = np.where(nz, M & -M, 1)  # lowest set bit, a power of two <= 2**53
    tz = np.frexp(low.astype(np.float64))[1].astype(np.int64) - 1
    k = max(0, int(np.where(nz, 53 - e - tz, 0).max())) if P.size else 0
    s = np.where(nz, e - 53 + k, 0)
    M = np.where(s < 0, M >> np.maximum(-s, 0), M)
    return M, np.maximum(s, 0), k


def exact_coordinates(points: np.ndarray) -> tuple[list[tuple[int, int, int]], int]:
    """Points as exact integer triples and the shift k with point = ints / 2**k (vectorised)."""
    M, s, k = _mantissas(points)
    flat = [v << t for v, t in zip(M.ravel().tolist(), s.ravel().tolist())]
    it = iter(flat)
    return list(zip(it, it, it)), k


def det6_exact(ints: list[tuple[int, int, int]], quads) -> list[int]:
    """Exact 6x-volume determinants (integers, scaled by 2**(3k)) of index quadruples."""
    return [_det_int(ints[a], ints[b], ints[c], ints[d]) for a, b, c, d in quads]


def int_array(ints: list[tuple[int, int, int]]) -> np.ndarray:
    """Exact integer coordinates as an (n, 3) numpy object array (for det6_array)."""
    A = np.empty((len(ints), 3), dtype=object)
    if len(ints):
        A[:] = ints
    return A


def det6_array(I: np.ndarray, quads) -> np.ndarray:
    """det[b-a, c-a, d-a] of many index quadruples, exactly: an object array of Python ints.

    ``I`` is :func:`int_array` of the exact coordinates.  Object arrays run the
    integer arithmetic elementwise in C loops, several times faster than
    :func:`det6_exact`'s Python loop, with the same exact values.
    """
    q = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    a = I[q[:, 0]]
    b, c, d = I[q[:, 1]] - a, I[q[:, 2]] - a, I[q[:, 3]] - a
    bx, by, bz = b[:, 0], b[:, 1], b[:, 2]
    cx, cy, cz = c[:, 0], c[:, 1], c[:, 2]
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx)


# Parity of the permutation that sorts a 4-tuple, by counting inversions.
def _sort4(a: int, b: int, c: int, d: int) -> tuple[tuple[int, int, int, int], int]:
    inv = (a > b) + (a > c) + (a > d) + (b > c) + (b > d) + (c > d)
    s = sorted((a, b, c, d))
    return (s[0], s[1], s[2], s[3]), (-1 if inv & 1 else 1)


class SignCache:
    """Orientation signs of one point set, memoised: a quadruple's sign is computed once.

    Signs never change during a run, so one cache is shared by every
    tetrahedralization of the point set.  Keys are integer codes of ordered
    quadruples; a miss consults the sorted quadruple before computing.
    """

    # Up to this n every sign is precomputed (vectorised, exact) into an n**4 byte table.
    TABLE_MAX_N = 40

    def __init__(self, points: np.ndarray, max_entries: int = 8_000_000):
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.n = len(self.points)
        self._xyz = [tuple(p) for p in self.points.tolist()]
        self.memo: dict[int, int] = {}
        self.cross_memo: dict[int, bool] = {}
        self.overlap_memo: dict[int, bool] = {}  # pairs of tets (crossover)
        self.max_entries = max_entries
        self.computed = 0
        self._table: bytes | None = None
        self._table_tried = False
        self._ints: list | None = None  # exact integer coordinates, made on the first hard case

    def _o(self, i: int, j: int, k: int, l: int) -> int:
        """orient of four point indices: float filter, then integers (no Fractions)."""
        X = self._xyz
        s = _filtered(X[i], X[j], X[k], X[l])
        if s is None:
            if self._ints is None:
                self._ints = exact_coordinates(self.points)[0]
            I = self._ints
            det = _det_int(I[i], I[j], I[k], I[l])
            s = (det > 0) - (det < 0)
        return s

    @property
    def table(self) -> bytes | None:
        """sign + 1 of every ordered quadruple, indexed by its code (small n only)."""
        if not self._table_tried:
            self._table_tried = True
            n = self.n
            if n <= self.TABLE_MAX_N:
                from itertools import combinations, permutations

                quads = np.array(list(combinations(range(n), 4)), dtype=np.int64)
                sg = orient3d_signs(self.points, quads).astype(np.int64)
                self.computed += len(quads)
                tab = np.ones(n**4, dtype=np.uint8)  # repeated indices: sign 0
                for perm in permutations(range(4)):
                    inv = sum(perm[i] > perm[j] for i in range(4) for j in range(i + 1, 4))
                    q = quads[:, perm]
                    code = ((q[:, 0] * n + q[:, 1]) * n + q[:, 2]) * n + q[:, 3]
                    tab[code] = (sg * (-1 if inv & 1 else 1) + 1).astype(np.uint8)
                self._table = tab.tobytes()
        return self._table

    def orient(self, a: int, b: int, c: int, d: int) -> int:
        n = self.n
        key = ((a * n + b) * n + c) * n + d
        tbl = self._table if self._table_tried else self.table
        if tbl is not None:
            return tbl[key] - 1
        s = self.memo.get(key)
        if s is None:
            s = self._miss(a, b, c, d, key)
        return s

    def _miss(self, a: int, b: int, c: int, d: int, key: int) -> int:
        memo = self.memo
        if len(memo) >= self.max_entries:
            memo.clear()  # bound memory on very long runs; signs are recomputable
        (p, q, r, s_), par = _sort4(a, b, c, d)
        n = self.n
        ckey = ((p * n + q) * n + r) * n + s_
        cs = memo.get(ckey)
        if cs is None:
            cs = self._o(p, q, r, s_)
            memo[ckey] = cs
            self.computed += 1
        s = cs * par
        memo[key] = s
        return s

    def crosses(self, a: int, b: int, c: int, d: int, e: int) -> bool:
        """Does segment de cross the interior of triangle abc?  (Memoised, exact.)

        This (2,3) Radon test is the legality of both flips -- a 2-3 flip on
        face abc with apexes d, e and a 3-2 flip of edge de with link abc --
        and the overlap test of crossover.  abc must be given sorted.
        """
        n = self.n
        key = (((a * n + b) * n + c) * n + (d if d < e else e)) * n + (e if d < e else d)
        r = self.cross_memo.get(key)
        if r is None:
            if len(self.cross_memo) >= self.max_entries:
                self.cross_memo.clear()
            tbl = self._table if self._table_tried else self.table
            r = False
            if tbl is not None:
                o = self.orient
                if o(a, b, c, d) * o(a, b, c, e) < 0:
                    t = o(d, e, a, b)
                    r = t != 0 and o(d, e, b, c) == t and o(d, e, c, a) == t
            else:
                # Straight from the coordinates: the crossing memo is the cache here,
                # so the five signs need not be memoised one by one as well.
                o = self._o
                if o(a, b, c, d) * o(a, b, c, e) < 0:
                    t = o(d, e, a, b)
                    r = t != 0 and o(d, e, b, c) == t and o(d, e, c, a) == t
                self.computed += 1
            self.cross_memo[key] = r
        return r

    # Inside a valid tetrahedralization half of the crossing test is known, so the
    # flip upkeep computes only the other half and records the full answer.
    def crosses_face(self, a: int, b: int, c: int, d: int, e: int) -> bool:
        """``crosses`` for the apexes d, e of an interior face abc (known to be on opposite sides)."""
        n = self.n
        key = (((a * n + b) * n + c) * n + (d if d < e else e)) * n + (e if d < e else d)
        tbl = self._table if self._table_tried else self.table
        if tbl is not None:
            de = (d * n + e) * n
            t = tbl[(de + a) * n + b]
            r = t != 1 and tbl[(de + b) * n + c] == t and tbl[(de + c) * n + a] == t
        else:
            o = self._o
            t = o(d, e, a, b)
            r = t != 0 and o(d, e, b, c) == t and o(d, e, c, a) == t
            self.computed += 1
        self.cross_memo[key] = r
        return r

    def crosses_link(self, a: int, b: int, c: int, d: int, e: int) -> bool:
        """``crosses`` for an edge de whose link is the triangle abc (the line de meets its interior)."""
        n = self.n
        key = (((a * n + b) * n + c) * n + (d if d < e else e)) * n + (e if d < e else d)
        tbl = self._table if self._table_tried else self.table
        if tbl is not None:
            abc = ((a * n + b) * n + c) * n
            r = (tbl[abc + d] - 1) * (tbl[abc + e] - 1) < 0
        else:
            o = self._o
            r = o(a, b, c, d) * o(a, b, c, e) < 0
            self.computed += 1
        self.cross_memo[key] = r
        return r
