"""An independent check of a lower bound on the size of every tetrahedralization.

This module re-derives, from the points alone and with exact arithmetic, the
lower bound that an LP dual (a "certificate", as ``mintet exact`` writes it
into a result file) proves.  It shares nothing with the solver
(:mod:`mintet.exact`): its own orientation signs (a float filter with an exact
integer fallback), its own hull facets (found from those signs), its own scan
over every 4-subset.  It is meant to be read by someone who trusts neither.

The equations (valid for every tetrahedralization of points in convex position)
-----------------------------------------------------------------------------
x_s in {0, 1} says whether the 4-subset s = abcd (a < b < c < d, not coplanar)
is a tetrahedron.  orient(p, q, r, u) is the sign of det[q - p, r - p, u - p].

- triangle row t = abc (a < b < c), t not inside a polygonal hull facet:
      sum over u of orient(a, b, c, u) x_{t+u} = rhs_t,
  rhs_t = the common sign orient(a, b, c, u) of all other points when t is a
  (triangular) hull facet -- it is covered once --, and 0 otherwise: a
  triangle inside the hull has as many tets on one side as on the other.
- cell row (F, uw), for each edge uw of a hull facet F with four or more
  corners: the tets on the triangles uwz (z a corner of F) number exactly one
  (the facet's triangulation has one triangle on its edge uw);
      sum over z in F, s containing uwz of x_s = 1.
- the volume row (sum vol(s) x_s = vol(hull)) is implied by the others; its
  dual folds exactly into the triangle rows (vol(s)/V = sum_t A[t, s]
  det(t, o)/(6V) for any point o), so a certificate carries it as 0.

Writing the rows as A x = b and a dual y, every tetrahedralization x has

    #tets = sum_s x_s = y.b + sum_s d_s x_s >= y.b + sum_s min(0, d_s),
    d_s = 1 - (A^T y)_s                                  (0 <= x_s <= 1),

the Lagrangian bound, for *any* y.  Since #tets is an integer, it is at least
ceil(bound); a tetrahedralization with ceil(bound) tets is a minimum.

The certificate
---------------
Its fields (denominator D, the triangle rows with nonzero duals and their
integer numerators, the cell rows, the claimed bound and its ceiling) and
their JSON form are described once, in README "Certificates";
:class:`Certificate` holds them parsed, :func:`parse` / :func:`to_json`
convert, and :func:`check` re-derives the bound.  The exact solver
(:mod:`mintet.exact`) emits :class:`Certificate` objects.

Exactness of the scan
---------------------
The reduced costs are evaluated as integers, D d_s = D - sum_t A[t, s] W_t,
with W the triangle duals plus the cell duals folded onto the facet's
triangles (W_t = h_t * sum of the duals of t's polygon edges; h_t = the side
the facet's tets lie on, so A[t, s] W_t is that sum).  A tet has four
triangles and a facet triangle at most two polygon edges, so with D and every
|Y|, |Z| at most 2**40, |D d_s| <= 2**40 (1 + 4 + 8) < 2**44 fits int64.  The
sum of the negative ones over a chunk of at most C(n-1, 3) < 2**21 subsets
(n <= 200) is split as hi * 2**22 + lo with |hi|, lo < 2**22, whose sums stay
below 2**43; they are joined in Python integers.  Larger numbers, or n > 200,
take the same scan in Python integers (object arrays): exact, only slower.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np

__all__ = ["FORMAT", "FORMAT_2", "CertificateError", "Certificate", "parse", "to_json", "write_compact",
           "lagrangian_bound", "check", "Check"]

FORMAT = "mintet-lp-dual/1"  # every row inline in the JSON
FORMAT_2 = "mintet-lp-dual/2"  # a JSON header; the triangle rows in a numpy .npz side file
_INT64_LIMIT = 1 << 40  # see "Exactness of the scan"
_INT64_MAX_N = 200
_SPLIT = 22


class CertificateError(ValueError):
    """A certificate that is malformed or does not fit the points (the message says why)."""


@dataclass(frozen=True)
class Certificate:
    """A parsed certificate: exact integers over ``denominator`` (see the module docstring)."""

    denominator: int
    triangles: list[tuple[int, int, int]]
    triangle_duals: list[int]
    cell_rows: list[tuple[tuple[int, ...], tuple[int, int], int]]  # (sorted facet corners, (u, w), dual)
    bound: Fraction
    lower_bound: int


@dataclass(frozen=True)
class Check:
    """What :func:`check` found: ``ok`` and ``reason``; ``bound`` / ``lower_bound`` when the duals could be scanned."""

    ok: bool
    reason: str
    bound: Fraction | None = None
    lower_bound: int | None = None


# ---------------------------------------------------------------------------
# exact orientation signs
# ---------------------------------------------------------------------------

_EPS = 2.0**-53
_ERRBOUND = (7.0 + 56.0 * _EPS) * _EPS  # Shewchuk's orient3d stage-A bound
_TINY = 1e-280  # below it underflow could void that bound: decide exactly


def _exact_ints(P: np.ndarray) -> list[tuple[int, int, int]]:
    """The points as integers: every float is m / 2**k exactly; all scaled by one 2**k."""
    ratios = [[float(x).as_integer_ratio() for x in row] for row in P]
    k = max(q.bit_length() - 1 for row in ratios for _, q in row)
    return [tuple(p << (k - (q.bit_length() - 1)) for p, q in row) for row in ratios]


def _signs(P: np.ndarray, ints, q: np.ndarray) -> np.ndarray:
    """sign det[b - a, c - a, d - a] for the rows (a, b, c, d) of q: float filter, exact fallback."""
    a, b, c, d = (P[q[:, i]] for i in range(4))
    # An overflow makes det or perm inf or NaN, and `sure` False: the exact integers decide.
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        ad, bd, cd = a - d, b - d, c - d
        x1, y1, z1 = ad[:, 0], ad[:, 1], ad[:, 2]
        x2, y2, z2 = bd[:, 0], bd[:, 1], bd[:, 2]
        x3, y3, z3 = cd[:, 0], cd[:, 1], cd[:, 2]
        det = x1 * (y2 * z3 - z2 * y3) + x2 * (y3 * z1 - z3 * y1) + x3 * (y1 * z2 - z1 * y2)
        perm = ((np.abs(y2 * z3) + np.abs(z2 * y3)) * np.abs(x1) + (np.abs(y3 * z1) + np.abs(z3 * y1)) * np.abs(x2)
                + (np.abs(y1 * z2) + np.abs(z1 * y2)) * np.abs(x3))
        sure = (np.abs(det) > _ERRBOUND * perm) & (perm > _TINY)
    # det[a - d, b - d, c - d] = -det[b - a, c - a, d - a]
    out = np.where(sure, -np.sign(np.where(sure, det, 0.0)), 0).astype(np.int8)
    for i in np.flatnonzero(~sure):
        pa, pb, pc, pd = (ints[int(v)] for v in q[i])
        u = [pb[j] - pa[j] for j in range(3)]
        v = [pc[j] - pa[j] for j in range(3)]
        w = [pd[j] - pa[j] for j in range(3)]
        e = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
        out[i] = (e > 0) - (e < 0)
    return out


# ---------------------------------------------------------------------------
# the geometry the rows need: every sign, the hull's facets
# ---------------------------------------------------------------------------


class _Geometry:
    """All C(n, 4) signs (chunk a: the subsets with smallest index a) and the hull read off them."""

    def __init__(self, points):
        P = np.ascontiguousarray(points, dtype=np.float64)
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 4 or not np.isfinite(P).all():
            raise CertificateError("the points must be n >= 4 finite 3-vectors")
        n = self.n = len(P)
        self.P, ints = P, _exact_ints(P)
        tri = np.array(list(combinations(range(n), 3)), dtype=np.int64)
        self.tri = tri
        self.start = np.searchsorted(tri[:, 0], np.arange(n), side="right")  # chunk a uses tri[start[a]:]
        b, c, d = tri[:, 0], tri[:, 1], tri[:, 2]
        self.bc, self.bd, self.cd = b * n + c, b * n + d, c * n + d
        self.bcd = (b * n + c) * n + d
        # Side counts per triangle code: how many other points lie on its + / - side.
        pos = np.zeros(n**3, dtype=np.int64)
        neg = np.zeros(n**3, dtype=np.int64)
        pending: list[tuple[np.ndarray, np.ndarray]] = []

        def flush() -> None:
            if pending:
                codes = np.concatenate([c for c, _ in pending])
                sign = np.concatenate([g for _, g in pending])
                pos[:] += np.bincount(codes[sign > 0], minlength=n**3)
                neg[:] += np.bincount(codes[sign < 0], minlength=n**3)
                pending.clear()

        self.chunks = []
        size = 0
        for a in range(n - 3):
            k = self.start[a]
            T = tri[k:]
            s = _signs(P, ints, np.column_stack([np.full(len(T), a), T]))
            self.chunks.append(s)
            base = a * n * n
            # each triangle of abcd, oriented as written, towards the fourth point: abc->d: s, abd->c: -s,
            # acd->b: s, bcd->a: -s
            pending += [(base + self.bc[k:], s), (base + self.bd[k:], -s), (base + self.cd[k:], s), (self.bcd[k:], -s)]
            size += 4 * len(s)
            if size > 4_000_000:
                flush()
                size = 0
        flush()
        codes = (tri[:, 0] * n + tri[:, 1]) * n + tri[:, 2]
        p, m = pos[codes], neg[codes]
        z = (n - 3) - p - m
        if (z == n - 3).any():
            raise CertificateError("three of the points are collinear (not in convex position)")
        boundary = (p == 0) | (m == 0)
        facet = boundary & (z == 0)
        self.hull_tri = codes[facet]  # triangular hull facets ...
        self.hull_side = np.where(p[facet] > 0, 1, -1)  # ... and the side their tets lie on
        on = np.zeros(n, dtype=bool)
        on[tri[boundary].ravel()] = True
        if not on.all():
            raise CertificateError(f"point {int(np.flatnonzero(~on)[0])} is not on the hull (not in convex position)")
        self._ints = ints
        # Polygonal facets: a boundary triangle with more points on its plane spans one.
        self.facets: dict[tuple[int, ...], set[tuple[int, int]]] = {}
        self.poly_side: dict[int, int] = {}  # code of a triangle of facet corners -> the side of its tets
        for t in tri[boundary & (z > 0)].tolist():
            if (t[0] * n + t[1]) * n + t[2] in self.poly_side:
                continue
            others = np.array([u for u in range(n) if u not in t], dtype=np.int64)
            on_plane = self.signs(np.column_stack([np.tile(t, (len(others), 1)), others])) == 0
            F = tuple(sorted(t + others[on_plane].tolist()))
            x = int(others[~on_plane][0])
            # uw is an edge of the convex polygon F when all other corners lie on one side of it,
            # i.e. orient(u, w, v, x) has one sign for every other corner v (x is off the plane).
            edges = set()
            for u, w in combinations(F, 2):
                rest = [v for v in F if v not in (u, w)]
                sg = self.signs(np.array([[u, w, v, x] for v in rest], dtype=np.int64))
                if abs(int(sg.sum())) == len(rest):
                    edges.add((u, w))
            for v in F:
                if sum(v in e for e in edges) != 2:
                    raise CertificateError(f"point {v} lies on the facet {list(F)} but is not one of its corners")
            self.facets[F] = edges
            R = np.array(list(combinations(F, 3)), dtype=np.int64)
            h = self.signs(np.column_stack([R, np.full(len(R), x)]))
            for r, side in zip(R.tolist(), h.tolist()):
                self.poly_side[(r[0] * n + r[1]) * n + r[2]] = int(side)

    def signs(self, q: np.ndarray) -> np.ndarray:
        return _signs(self.P, self._ints, np.asarray(q, dtype=np.int64).reshape(-1, 4))


# ---------------------------------------------------------------------------
# the certificate
# ---------------------------------------------------------------------------


def _int(v, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise CertificateError(f"{what} must be an integer, got {v!r}")
    return v


def parse(obj, base=None) -> Certificate:
    """A :class:`Certificate` from its JSON object; CertificateError saying what is malformed.

    A ``mintet-lp-dual/2`` header names its side file relative to ``base``
    (the result file's folder; default: the current one).
    """
    if not isinstance(obj, dict):
        raise CertificateError("the certificate is not a JSON object")
    if obj.get("format") == FORMAT_2:
        obj = _inline(obj, base)
    if obj.get("format") != FORMAT:
        raise CertificateError(f"unknown certificate format {obj.get('format')!r} (expected {FORMAT!r} or {FORMAT_2!r})")
    for key in ("denominator", "triangles", "triangle_duals", "cell_rows", "volume_dual", "bound", "lower_bound"):
        if key not in obj:
            raise CertificateError(f"the certificate has no {key!r}")
    D = _int(obj["denominator"], "denominator")
    if D <= 0:
        raise CertificateError(f"denominator must be positive, got {D}")
    tris, duals = obj["triangles"], obj["triangle_duals"]
    if not isinstance(tris, list) or not isinstance(duals, list) or len(tris) != len(duals):
        raise CertificateError("triangles and triangle_duals must be lists of one length")
    triangles = []
    for t in tris:
        if not isinstance(t, list) or len(t) != 3:
            raise CertificateError(f"a triangle must be [a, b, c], got {t!r}")
        a, b, c = (_int(v, "a triangle's vertex") for v in t)
        if not a < b < c:
            raise CertificateError(f"a triangle's vertices must be increasing, got {t!r}")
        triangles.append((a, b, c))
    if len(set(triangles)) != len(triangles):
        raise CertificateError("a triangle row is listed twice")
    cells = []
    if not isinstance(obj["cell_rows"], list):
        raise CertificateError("cell_rows must be a list")
    for r in obj["cell_rows"]:
        if not isinstance(r, dict) or not {"facet", "edge", "dual"} <= set(r):
            raise CertificateError(f"a cell row must be {{facet, edge, dual}}, got {r!r}")
        if not isinstance(r["facet"], list) or not isinstance(r["edge"], list) or len(r["edge"]) != 2:
            raise CertificateError(f"a cell row's facet is a list of corners and its edge [u, w], got {r!r}")
        F = tuple(sorted(_int(v, "a facet corner") for v in r["facet"]))
        u, w = sorted(_int(v, "an edge end") for v in r["edge"])
        cells.append((F, (u, w), _int(r["dual"], "a cell dual")))
    if len({(F, e) for F, e, _ in cells}) != len(cells):
        raise CertificateError("a cell row is listed twice")
    if _int(obj["volume_dual"], "volume_dual") != 0:
        raise CertificateError("a nonzero volume_dual is not supported: fold it into the triangle rows "
                               "(vol(s)/V = sum_t A[t, s] det(t, o) / 6V)")
    try:
        bound = Fraction(str(obj["bound"]))
    except (ValueError, ZeroDivisionError):
        raise CertificateError(f"bound must be an exact rational 'p/q', got {obj['bound']!r}") from None
    return Certificate(D, triangles, [_int(y, "a triangle dual") for y in duals], cells, bound,
                       _int(obj["lower_bound"], "lower_bound"))


def to_json(cert: Certificate) -> dict:
    """The JSON object of a certificate (the inverse of :func:`parse`)."""
    return {
        "format": FORMAT,
        "denominator": int(cert.denominator),
        "triangles": [list(map(int, t)) for t in cert.triangles],
        "triangle_duals": [int(y) for y in cert.triangle_duals],
        "cell_rows": [{"facet": list(F), "edge": list(e), "dual": int(z)} for F, e, z in cert.cell_rows],
        "volume_dual": 0,
        "bound": f"{cert.bound.numerator}/{cert.bound.denominator}",
        "lower_bound": int(cert.lower_bound),
    }


_SIDE_KEYS = ("triangles", "triangle_duals")


def _inline(obj: dict, base) -> dict:
    """The /1 form of a /2 header: its side file read, checked against the header's size and SHA-256."""
    import hashlib
    import io
    from pathlib import Path

    side = obj.get("side_file")
    if not isinstance(side, dict) or not {"name", "bytes", "sha256"} <= set(side):
        raise CertificateError("a mintet-lp-dual/2 certificate needs side_file {name, bytes, sha256}")
    name = side["name"]
    if not isinstance(name, str) or Path(name).name != name:
        raise CertificateError(f"the side file must be a plain file name beside the result, got {name!r}")
    path = Path(base or ".") / name
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CertificateError(f"cannot read the certificate's side file {str(path)!r}: {exc.strerror}") from None
    if len(data) != side["bytes"]:
        raise CertificateError(f"the side file {str(path)!r} has {len(data)} bytes, not the {side['bytes']} "
                               f"its header records (truncated or replaced)")
    if hashlib.sha256(data).hexdigest() != side["sha256"]:
        raise CertificateError(f"the side file {str(path)!r} does not match the SHA-256 its header records (altered)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            tris, duals = (np.asarray(z[k]) for k in _SIDE_KEYS)
    except Exception as exc:  # noqa: BLE001 -- any unreadable archive is one reason
        raise CertificateError(f"the side file {str(path)!r} is not a numpy .npz with {list(_SIDE_KEYS)}: "
                               f"{type(exc).__name__}") from None
    if tris.ndim != 2 or tris.shape[1:] != (3,) or duals.shape != (len(tris),) or tris.dtype.kind not in "iu" \
            or duals.dtype.kind != "i":
        raise CertificateError("the side file's triangles must be (k, 3) integers and its duals k integers")
    out = {k: v for k, v in obj.items() if k not in ("side_file", "triangle_rows")}
    if obj.get("triangle_rows") != len(tris):
        raise CertificateError(f"the header records {obj.get('triangle_rows')!r} triangle rows, the side file has {len(tris)}")
    out.update(format=FORMAT, triangles=tris.tolist(), triangle_duals=duals.tolist())
    return out


def write_compact(cert: Certificate, side_path) -> dict:
    """Write the triangle rows to ``side_path`` (.npz: triangles (k, 3) uint16, triangle_duals (k,) int64)
    and return the ``mintet-lp-dual/2`` header that names it (format: README "Certificates").

    The side file is written atomically (a temporary file, then a rename).
    Raises CertificateError if a dual does not fit int64.
    """
    import hashlib
    import io
    from pathlib import Path

    from .atomic import replacing

    if any(abs(int(y)) >= 1 << 63 for y in cert.triangle_duals):
        raise CertificateError("a triangle dual does not fit int64: write the certificate as mintet-lp-dual/1")
    tris = np.asarray(cert.triangles, dtype=np.uint16).reshape(-1, 3)
    buf = io.BytesIO()
    np.savez_compressed(buf, triangles=tris, triangle_duals=np.asarray(cert.triangle_duals, dtype=np.int64))
    data = buf.getvalue()
    side = Path(side_path)
    with replacing(side) as f:
        f.write(data)
    head = to_json(Certificate(cert.denominator, [], [], cert.cell_rows, cert.bound, cert.lower_bound))
    del head["triangles"], head["triangle_duals"]
    head.update(format=FORMAT_2, triangle_rows=len(tris),
                side_file=dict(name=side.name, bytes=len(data), sha256=hashlib.sha256(data).hexdigest()))
    return head


def lagrangian_bound(points, cert: Certificate, geometry: _Geometry | None = None) -> Fraction:
    """The exact bound y.b + sum_s min(0, d_s) of the certificate's duals on these points.

    Raises CertificateError when a row does not exist for these points (an
    index out of range, a triangle inside a polygonal facet, a cell row of a
    facet or edge the hull does not have).
    """
    G = geometry if geometry is not None else _Geometry(points)
    n = G.n
    D = cert.denominator
    big = max([D] + [abs(y) for y in cert.triangle_duals] + [abs(z) for _, _, z in cert.cell_rows])
    fast = big <= _INT64_LIMIT and n <= _INT64_MAX_N
    W = np.zeros(n**3, dtype=np.int64 if fast else object)
    for (a, b, c), y in zip(cert.triangles, cert.triangle_duals):
        # a < 0 too: numpy would wrap a negative code onto another triangle's entry
        # (e.g. [a - n, b, c] onto the facet abc, leaving its right-hand side out).
        if a < 0 or c >= n:
            raise CertificateError(f"triangle {[a, b, c]} refers to a point outside 0..{n - 1}")
        code = (a * n + b) * n + c
        if code in G.poly_side:
            raise CertificateError(f"triangle {[a, b, c]} lies in a polygonal hull facet, whose tets are "
                                   f"counted by its edge rows, not by triangle rows")
        W[code] = y
    rhs = 0
    hull_side = dict(zip(G.hull_tri.tolist(), G.hull_side.tolist()))
    for (a, b, c), y in zip(cert.triangles, cert.triangle_duals):
        rhs += hull_side.get((a * n + b) * n + c, 0) * y
    for F, (u, w), z in cert.cell_rows:
        if F not in G.facets:
            raise CertificateError(f"{list(F)} is not a polygonal hull facet of these points")
        if (u, w) not in G.facets[F]:
            raise CertificateError(f"[{u}, {w}] is not an edge of the facet {list(F)}")
        rhs += z  # a cell row's right-hand side is 1
        for v in F:
            if v not in (u, w):
                r = sorted((u, w, v))
                code = (r[0] * n + r[1]) * n + r[2]
                W[code] += G.poly_side[code] * z
    one = D if fast else int(D)
    neg = 0
    nn = n * n
    for a, s in enumerate(G.chunks):
        k = G.start[a]
        base = a * nn
        v = W[base + G.bc[k:]] - W[base + G.bd[k:]] + W[base + G.cd[k:]] - W[G.bcd[k:]]
        s = s.astype(np.int64) if fast else s.astype(object)
        dD = one - s * v
        dD = dD[(s != 0) & (dD < 0)]  # coplanar 4-subsets are no tets
        if fast:
            hi, lo = dD >> _SPLIT, dD & ((1 << _SPLIT) - 1)
            neg += (int(hi.sum()) << _SPLIT) + int(lo.sum())
        else:
            neg += int(sum(dD.tolist()))
    return Fraction(rhs + neg, D)


def check(points, obj, tetrahedra: int | None = None, *, base=None, bound_of=None) -> Check:
    """Parse a certificate (its JSON object, or a :class:`Certificate`) and re-derive its bound on ``points``.

    ``ok`` when the certificate is well formed, its rows exist for these
    points, its duals give exactly the bound it claims, and lower_bound =
    ceil(bound) (and, given ``tetrahedra``, lower_bound <= tetrahedra: a
    certificate cannot prove more than a tetrahedralization reaches).
    It proves a tetrahedralization of t tets minimal when ``ok`` and
    ``lower_bound == t``.  ``base``: the folder of a /2 certificate's side
    file.  ``bound_of(points, cert)`` replaces :func:`lagrangian_bound`
    (e.g. the compiled scan, :func:`mintet.exact.pricing.certificate_bound`;
    it raises CertificateError for rows these points do not have).

    >>> from fractions import Fraction
    >>> from mintet.solids import solid
    >>> check(solid("octahedron"), Certificate(1, [], [], [], Fraction(0), 0)).ok
    True
    """
    try:
        cert = parse(to_json(obj) if isinstance(obj, Certificate) else obj, base)  # one path of checks for all
        bound = (bound_of or lagrangian_bound)(points, cert)
    except CertificateError as exc:
        return Check(False, str(exc))
    lb = math.ceil(bound)
    if bound != cert.bound:
        return Check(False, f"its duals give the bound {bound} ({float(bound):.6f}), not the {cert.bound} "
                            f"({float(cert.bound):.6f}) it claims", bound, lb)
    if cert.lower_bound != lb:
        return Check(False, f"it claims lower_bound {cert.lower_bound}, but ceil({bound}) = {lb}", bound, lb)
    if tetrahedra is not None and lb > tetrahedra:
        return Check(False, f"its bound {lb} exceeds the {tetrahedra} tetrahedra of the result (impossible)", bound, lb)
    return Check(True, "", bound, lb)
