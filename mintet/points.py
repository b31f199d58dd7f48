"""Point sets: validation and deterministic generators (files: :mod:`mintet.formats`).

Every entry point that accepts points funnels them through :func:`check_points`,
which rejects malformed or degenerate input with a one-line :class:`InputError`.
Degeneracy (all points collinear or coplanar) is decided exactly with the
orientation predicates, never with an epsilon.  Convex position and coplanar
hull facets are the hull module's business, not this one's.

Generators are pure functions of ``(n, seed)``: all randomness comes from
``np.random.default_rng(seed)``, so the same seed always gives the same array.

:func:`read_points` and :func:`write_points` (every file format) live in
:mod:`mintet.formats` and are importable from here too.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Callable

import numpy as np

from mintet.errors import InputError
from mintet.predicates import orient3d, orient3d_signs, plane_signs

if TYPE_CHECKING:
    from mintet.formats import FORMATS, READ_FORMATS, read_points, write_points  # noqa: F401

__all__ = [
    "check_points",
    "sphere",
    "stacked",
    "bi_umbrella",
    "GENERATORS",
    "MIN_POINTS",
    "MAX_GENERATED",
    "generate",
    "read_points",
    "write_points",
    "FORMATS",
]

# How many offending indices / pairs an error message lists before "...".
_MAX_LISTED = 10


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------


def _listing(items: list[str]) -> str:
    return ", ".join(items[:_MAX_LISTED]) + (", ..." if len(items) > _MAX_LISTED else "")


def _as_float_array(points) -> np.ndarray:
    shape_msg = "points must be an (n, 3) array of numbers"
    try:
        arr = np.asarray(points)
    except (ValueError, TypeError):
        # numpy refuses ragged nested sequences outright.
        raise InputError(f"{shape_msg}, got a ragged or unconvertible sequence") from None
    if arr.dtype.kind == "O":
        # Object arrays arise from e.g. Fractions, Decimals or a stray None;
        # accept them only if every entry is a real number (astype would
        # silently turn None into NaN).
        flat = arr.ravel().tolist()
        if not all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in flat):
            raise InputError(f"{shape_msg}, got non-numeric entries")
        try:
            arr = arr.astype(np.float64)
        except (ValueError, TypeError, OverflowError):
            raise InputError(f"{shape_msg}, got entries too large for float64") from None
    elif arr.dtype.kind not in "iuf":
        # Booleans, strings, complex, datetimes: never meant as coordinates.
        what = {"b": "booleans", "U": "text", "S": "bytes", "c": "complex numbers"}
        raise InputError(f"{shape_msg}, got {what.get(arr.dtype.kind, f'dtype {arr.dtype}')}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{shape_msg}, got shape {arr.shape}")
    with np.errstate(invalid="ignore"):  # a float32 signalling NaN: refused by name in check_points
        return np.ascontiguousarray(arr, dtype=np.float64)


def _duplicate_groups(P: np.ndarray) -> list[list[int]]:
    """Groups (sorted, size >= 2) of indices of equal rows, ordered by first index."""
    # lexsort compares with <, so -0.0 and 0.0 count as the same coordinate,
    # which is the geometric truth.
    order = np.lexsort((P[:, 2], P[:, 1], P[:, 0]))
    S = P[order]
    same = np.all(S[1:] == S[:-1], axis=1)
    if not same.any():
        return []
    groups: list[list[int]] = []
    run: list[int] = [int(order[0])]
    for k in range(1, len(order)):
        if same[k - 1]:
            run.append(int(order[k]))
        else:
            if len(run) > 1:
                groups.append(sorted(run))
            run = [int(order[k])]
    if len(run) > 1:
        groups.append(sorted(run))
    groups.sort()
    return groups


def _collinear_mask(P: np.ndarray, i: int, j: int) -> np.ndarray:
    """Exact mask of the points collinear with P[i], P[j] (distinct)."""
    # Three points are collinear iff all three components of the cross product
    # vanish, i.e. iff their projections to the xy, yz and zx planes are
    # collinear.  A 2D orientation is an orient3d with the dropped coordinate
    # zeroed and a fourth point one unit along it; zeroing a coordinate is
    # exact, so this stays exact and reuses the vectorised predicate.
    n = len(P)
    mask = np.ones(n, dtype=bool)
    quads = np.column_stack(
        [np.full(n, i), np.full(n, j), np.arange(n), np.full(n, n)]
    )
    for c in range(3):
        Q = np.zeros((n + 1, 3))
        Q[:n] = P
        Q[:n, c] = 0.0
        Q[n, c] = 1.0
        mask &= orient3d_signs(Q, quads) == 0
    return mask


def check_points(points) -> np.ndarray:
    """Validate a point set and return it as a C-contiguous float64 (n, 3) array.

    Raises InputError (one line) for a non-(n, 3) or non-numeric array, fewer
    than 4 points, NaN/infinite coordinates, duplicate points, or all points
    collinear / coplanar (decided exactly).
    """
    P = _as_float_array(points)
    n = len(P)
    if n < 4:
        raise InputError(f"need at least 4 points, got {n}")

    bad = np.flatnonzero(~np.isfinite(P).all(axis=1))
    if len(bad):
        many = f" ({len(bad)} points)" if len(bad) > _MAX_LISTED else ""
        raise InputError(
            f"non-finite coordinates (NaN or infinity) at point"
            f"{'s' if len(bad) > 1 else ''} {_listing([str(i) for i in bad])}{many}"
        )

    groups = _duplicate_groups(P)
    if groups:
        items = [" = ".join(map(str, g[:_MAX_LISTED])) + (" = ..." if len(g) > _MAX_LISTED else "") for g in groups]
        raise InputError("duplicate points: " + _listing(items))

    # Huge coordinates may overflow the float filter; the predicates then fall
    # back to exact arithmetic, so the warnings are noise.
    with np.errstate(over="ignore", invalid="ignore"):
        return _check_not_flat(P)


def _check_not_flat(P: np.ndarray) -> np.ndarray:
    """Raise unless the distinct points P span 3D (exact); return P."""
    n = len(P)
    # Distinct points, so 0 and 1 span a line; look for a point off it, then
    # for a point off the plane of the three.
    off_line = np.flatnonzero(~_collinear_mask(P, 0, 1))
    if len(off_line) == 0:
        raise InputError(f"all {n} points are collinear")
    k = int(off_line[0])
    quads = np.column_stack(
        [np.zeros(n, dtype=np.int64), np.ones(n, dtype=np.int64), np.full(n, k), np.arange(n)]
    )
    if not orient3d_signs(P, quads).any():
        raise InputError(f"all {n} points are coplanar")
    return P


# ---------------------------------------------------------------------------
# generators
# ---------------------------------------------------------------------------


# The most points a generator makes: 2.4 GB of coordinates, far past what a search takes, and
# within the int32 counts of a run folder's tables (a 10**10 sphere was a numpy MemoryError).
MAX_GENERATED = 10**8


def _check_count(name: str, n, minimum: int, var: str = "n") -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise InputError(f"{name}: {var} must be an integer, got {n!r}")
    n = int(n)
    if n < minimum:
        raise InputError(f"{name} needs {var} >= {minimum}, got {var} = {n}")
    if n > MAX_GENERATED:
        raise InputError(f"{name}: {var} = {n} is more than the {MAX_GENERATED:,} points a generator makes")
    return n


def sphere(n: int, seed: int | np.random.SeedSequence | None = 0) -> np.ndarray:
    """n points uniform on the unit sphere (normalised Gaussians), float64 (n, 3)."""
    n = _check_count("sphere", n, 1)
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, 3))
    return X / np.linalg.norm(X, axis=1, keepdims=True)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((3, 3)))
    Q = Q * np.sign(np.diag(R))  # make the QR factor Haar-distributed
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


class _Fenwick:
    """Prefix sums of non-negative weights with point updates and inverse lookup, O(log m) each."""

    def __init__(self, size: int):
        self.tree = [0.0] * (size + 1)
        self.total = 0.0
        self.top = 1 << max(size, 1).bit_length()

    def add(self, i: int, delta: float) -> None:
        self.total += delta
        tree, i = self.tree, i + 1
        while i < len(tree):
            tree[i] += delta
            i += i & -i

    def find(self, x: float) -> int:
        """The smallest index whose prefix sum exceeds x (x in [0, total))."""
        tree, pos, step = self.tree, 0, self.top
        while step:
            nxt = pos + step
            if nxt < len(tree) and tree[nxt] <= x:
                pos = nxt
                x -= tree[nxt]
            step >>= 1
        return pos


def stacked(n: int, seed: int | np.random.SeedSequence | None = 0) -> np.ndarray:
    """A stacked polytope on n >= 4 points (minimum tetrahedralization: n - 3 tets).

    Starts from a jittered, randomly rotated regular tetrahedron and n - 4 times
    adds a point p beyond exactly one hull facet f (chosen with probability
    proportional to its area) and strictly beneath all others.  Then the tets
    (p, f) of the steps tetrahedralize the result with no internal edge.

    Example::

        >>> P = stacked(1000, seed=1)
        >>> P.shape
        (1000, 3)

    Why checking f and its three edge-neighbours suffices (all signs exact:
    :func:`mintet.predicates.orient3d`, a float filter with an exact fallback).
    Let K be the current polytope, every edge strictly convex, and p beyond f
    and strictly beneath f's neighbours.  A projective map sending p to
    infinity in direction d (admissible: p is outside K) keeps incidences and
    the sides of planes; the facets p sees strictly become those with outward
    normal . d > 0, the upper hull, which projects one to one onto the convex
    shadow of K.  Their projections tile that convex polygon, so any two are
    joined by a chain of tiles crossing edges: the strictly visible facets are
    edge-connected, and since f's neighbours are not visible, f is the only
    one.  A facet g with p on its plane is vertical there: its projection is a
    segment of the shadow's boundary, which f's projection covers, so g meets f
    in a segment, i.e. g is a neighbour of f, which the check excludes.  So
    conv(K + p) has the facets of K but f, and (p, a, b), (p, b, c), (p, c, a)
    for f = (a, b, c); its new edges are strictly convex (p strictly beneath
    each old neighbour, and the three new facets bound the proper tetrahedron
    p, a, b, c).  By induction the stacking tets tile the final hull.  Each
    step costs O(log n) (a Fenwick tree of facet areas, a directed-edge map
    for the neighbours); the tests certify the final hull exactly
    (:func:`mintet.hull.convex_hull`, which this module may not import: the
    hull uses it) against the stacked facets.
    """
    return _stack(_check_count("stacked", n, 4), seed)[0]


def _stack(n: int, seed) -> tuple[np.ndarray, np.ndarray]:
    """The points of :func:`stacked` and its stacking tets ((n - 3, 4) int64, the minimum)."""
    rng = np.random.default_rng(seed)
    base = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])
    P0 = base @ _random_rotation(rng).T + 0.05 * rng.standard_normal((4, 3))
    pts: list[tuple[float, float, float]] = [tuple(map(float, P0[i])) for i in range(4)]

    # Facets are oriented outward: orient3d(a, b, c, x) = -1 for every other
    # point x ("beneath"), +1 means x is beyond.  owner[(u, v)] is the facet
    # holding the directed edge u -> v; its neighbour across it owns (v, u).
    m_max = 2 * n - 4
    F: list[tuple[int, int, int]] = []
    for a, b, c, v in [(1, 2, 3, 0), (0, 3, 2, 1), (0, 1, 3, 2), (0, 2, 1, 3)]:
        s = orient3d(pts[a], pts[b], pts[c], pts[v])
        if s == 0:  # a 0.05 jitter of a regular tetrahedron cannot get this flat
            raise RuntimeError("stacked: degenerate initial tetrahedron")
        F.append((a, b, c) if s < 0 else (a, c, b))
    tets = [(0, *F[0])]
    owner: dict[tuple[int, int], int] = {}
    for f, (a, b, c) in enumerate(F):
        owner[a, b] = owner[b, c] = owner[c, a] = f
    # Per facet: its unit outward normal, centroid and area (floats: they only
    # propose a point, the exact signs decide).
    frame: list[tuple[tuple, tuple, float]] = [_frame(pts, t) for t in F]
    areas = _Fenwick(m_max)
    for f in range(4):
        areas.add(f, frame[f][2])

    for p in range(4, n):
        for _attempt in range(100):
            # Area-proportional choice keeps facets comparable in size, so the
            # nesting depth (and with it the flatness) grows only like log n.
            f = min(areas.find(rng.random() * areas.total), len(F) - 1)
            a, b, c = F[f]
            (ux, uy, uz), (gx, gy, gz), area = frame[f]
            nbrs = [owner[b, a], owner[c, b], owner[a, c]]
            # Along g + t u, a neighbour's plane is crossed at t = r / s (s > 0);
            # going half way to the nearest crossing keeps the polytope as
            # round as the stacking allows.  The exact test below decides.
            t = math.sqrt(area)
            for j in nbrs:
                (vx, vy, vz), (hx, hy, hz), _ = frame[j]
                s_ = vx * ux + vy * uy + vz * uz
                if s_ > 0:
                    t = min(t, 0.5 * (vx * (hx - gx) + vy * (hy - gy) + vz * (hz - gz)) / s_)
            if not t > 0:
                continue
            for _halving in range(60):
                q = (gx + t * ux, gy + t * uy, gz + t * uz)
                if orient3d(pts[a], pts[b], pts[c], q) > 0 and all(
                    orient3d(*(pts[i] for i in F[j]), q) < 0 for j in nbrs
                ):
                    break
                t *= 0.5
            else:
                continue  # this facet is too flat to stack on; pick another
            break
        else:
            raise RuntimeError(f"stacked: could not place point {p} of {n}")
        pts.append(q)
        tets.append((p, a, b, c))
        # Replace facet abc by pab, pbc, pca: same orientation as abc.
        new = [(p, a, b), (p, b, c), (p, c, a)]
        for k, tri in zip((f, len(F), len(F) + 1), new):
            x0, x1, x2 = tri
            owner[x0, x1] = owner[x1, x2] = owner[x2, x0] = k
            fr = _frame(pts, tri)
            if k == f:
                F[f], frame[f] = tri, fr
                areas.add(f, fr[2] - area)
            else:
                F.append(tri)
                frame.append(fr)
                areas.add(k, fr[2])
    P = np.array(pts, dtype=np.float64)
    return P, np.array(tets, dtype=np.int64)


def _frame(pts: list[tuple], tri: tuple[int, int, int]) -> tuple[tuple, tuple, float]:
    """Unit outward normal, centroid and area of the triangle ``tri`` of pts (floats, scalar code:
    numpy's per-call overhead would dominate on 3-vectors)."""
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = pts[tri[0]], pts[tri[1]], pts[tri[2]]
    vx, vy, vz, wx, wy, wz = bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az
    nx, ny, nz = vy * wz - vz * wy, vz * wx - vx * wz, vx * wy - vy * wx
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    return (nx / norm, ny / norm, nz / norm), ((ax + bx + cx) / 3, (ay + by + cy) / 3, (az + bz + cz) / 3), 0.5 * norm


def bi_umbrella(k: int, seed: int | np.random.SeedSequence | None = 0) -> np.ndarray:
    """k + 2 points: apexes 0 (north) and 1 (south) on the z axis, rim 2..k+1 in cyclic order.

    The hull is exactly the 2k triangles (apex, rim_i, rim_i+1), so the k tets
    (north, south, rim_i, rim_i+1) tetrahedralize it with one internal edge.
    Verified exactly; raises InputError if floating point cannot realise it.
    For k >= 4 that is optimal (no vertex has degree 3, so it is not stacked);
    k = 3 is a stacked bipyramid whose optimum is 2 tets and 0 internal edges.
    """
    k = _check_count("bi-umbrella", k, 3, var="k")
    rng = np.random.default_rng(seed)
    step = 2.0 * math.pi / k
    theta = step * (np.arange(k) + rng.uniform(-0.05, 0.05, k))
    # Rim point i+2 lies about 4 (pi/k)^2 inside the chord (i, i+1) and a
    # zig-zag of amplitude eps tilts that chord by about 3 eps there, so
    # eps < (pi/k)^2 keeps every umbrella facet convex; a quarter leaves room.
    # The zig-zag breaks the planar rim and the jitter breaks the remaining
    # exact coplanarities (e.g. the even rim points).
    eps = 0.25 * (math.pi / k) ** 2
    sign = np.where(np.arange(k) % 2 == 0, 1.0, -1.0)
    z = eps * (sign + rng.uniform(-0.1, 0.1, k))
    P = np.empty((k + 2, 3))
    P[0] = (0.0, 0.0, 1.0 + rng.uniform(-0.05, 0.05))
    P[1] = (0.0, 0.0, -1.0 + rng.uniform(-0.05, 0.05))
    P[2:, 0] = np.cos(theta)
    P[2:, 1] = np.sin(theta)
    P[2:, 2] = z

    rim = np.arange(2, k + 2)
    nxt = np.roll(rim, -1)
    # Outward orientation (interior points give -1): rim counter-clockwise
    # seen from above.
    tris = np.concatenate(
        [
            np.column_stack([np.zeros(k, dtype=np.int64), rim, nxt]),
            np.column_stack([np.ones(k, dtype=np.int64), nxt, rim]),
        ]
    )
    fail = f"cannot build a bi-umbrella with k = {k}: floating point too coarse"
    rows = np.arange(2 * k)
    for s in range(0, 2 * k, 512):  # blocks bound the sign matrix's memory
        blk = plane_signs(P, tris[s : s + 512])
        own = np.zeros_like(blk, dtype=bool)
        r = rows[: len(blk)]
        for col in range(3):
            own[r, tris[s : s + 512, col]] = True
        if not (np.all(blk[own] == 0) and np.all(blk[~own] == -1)):
            raise InputError(f"{fail} (a facet plane is not strictly supporting)")
    axis = orient3d_signs(P, np.column_stack([np.zeros(k, dtype=np.int64), np.ones(k, dtype=np.int64), rim, nxt]))
    if not (np.all(axis == axis[0]) and axis[0] != 0):
        raise InputError(f"{fail} (the axis tetrahedra do not wind once)")
    return P


def _bi_umbrella_n(n: int, seed: int | np.random.SeedSequence | None = 0) -> np.ndarray:
    return bi_umbrella(n - 2, seed)


_bi_umbrella_n.__doc__ = "bi_umbrella with n = k + 2 points in total (k = n - 2 rim points)."

# CLI kind name -> function of (n, seed) returning float64 (n, 3).
GENERATORS: dict[str, Callable[[int, int], np.ndarray]] = {
    "sphere": sphere,
    "stacked": stacked,
    "bi-umbrella": _bi_umbrella_n,
}

# Smallest n each kind accepts (4 for a 3D point set; a bi-umbrella needs k >= 3).
MIN_POINTS: dict[str, int] = {"sphere": 4, "stacked": 4, "bi-umbrella": 5}


def generate(kind: str, n: int | None = None, seed: int | np.random.SeedSequence | None = 0, perturb: float | None = None) -> np.ndarray:
    """Points of generator ``kind`` (GENERATORS or a solid of mintet.solids), validated.

    ``perturb`` moves every coordinate by up to that fraction of the set's size
    (seeded): a nearby general-position variant of any generator.
    """
    from . import solids

    if kind in GENERATORS:
        if n is None:
            raise InputError(f"generator {kind!r} needs a number of points (--n)")
        n = _check_count(kind, n, MIN_POINTS.get(kind, 4))
        pts = GENERATORS[kind](n, seed)
    elif kind in solids.SOLIDS:
        pts = solids.solid(kind, n)
    else:
        raise InputError(f"unknown generator {kind!r}; choose from: {', '.join(list(GENERATORS) + list(solids.SOLIDS))}")
    if perturb is not None:
        pts = solids.perturb(pts, perturb, seed)
    return check_points(pts)


def __getattr__(name: str):
    # The readers and writers live in mintet.formats (which imports this module);
    # they stay importable from here, loaded on first use.
    if name in ("read_points", "write_points", "FORMATS", "READ_FORMATS"):
        from mintet import formats

        return getattr(formats, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
