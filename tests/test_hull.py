"""The exact local hull check (mintet.hull._certify) and the fast verify: soundness and agreement.

Four kinds of evidence:

- an independent brute-force oracle (Fractions, all 4-subsets) on small lattice
  sets, where coplanar facets, points on edges and interior points abound: the
  hull is accepted exactly when every point is extreme, and otherwise the error
  names exactly the non-extreme points on the boundary (or, if none, inside);
- agreement with the former all-pairs check (tests/prepare_oracle.py) on
  generator sets, solids, perturbed and rotated solids and sets with one point
  pushed inside: identical Hull fields or identical error messages;
- adversarial proposals handed to the check in place of Qhull's: random
  surface edge flips, dropped or doubled triangles, a missing vertex, and the
  doubly wound bipyramids, which pass every edge-local condition (closed,
  oriented, every edge strictly convex, the centre inside every plane, Euler's
  count, three strict edges per vertex) and are caught only by the vertex
  winding condition.  No point *set* can fool the check (it is a proof, see
  mintet/hull.py); a wrong *surface* can fool an edge-local check, and one of
  the two bipyramids lies on a set that is not in convex position;
- verify() gives the same Verdict, reason string included, as the former
  implementation on valid and corrupted tetrahedralizations.
"""

from __future__ import annotations

import itertools
import math
import re
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import prepare_oracle as old
from mintet import hull as H
from mintet import initializers as I
from mintet.errors import InputError
from mintet.points import check_points, generate, sphere
from mintet.predicates import exact_coordinates
from mintet.problem import prepare
from mintet.reference.verify import edge_count, verify
from mintet.solids import SOLIDS

SLOW_OK = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def frac_orient(a, b, c, d) -> int:
    """det[b-a, c-a, d-a] with Fractions: independent of mintet's predicates."""
    A, B, C, D = ([Fraction(float(x)) for x in p] for p in (a, b, c, d))
    u = [B[i] - A[i] for i in range(3)]
    v = [C[i] - A[i] for i in range(3)]
    w = [D[i] - A[i] for i in range(3)]
    det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
    return (det > 0) - (det < 0)


def fields(h):
    return (h.facets.tolist(), h.polygons, h.edge_codes, h.degree.tolist(), h.exact_ints,
            h.shift, h.volume6, h.diagonals)


def outcome(fn, P):
    try:
        return ("ok", fields(fn(P)))
    except InputError as exc:
        return ("error", str(exc))


def canonical(h) -> tuple:
    """Order-free identity of a hull: its outward polygons up to rotation, and the exact volume."""
    polys = set()
    for p in h.polygons:
        i = p.index(min(p))
        polys.add(tuple(p[i:] + p[:i]))
    return frozenset(polys), h.volume6


def named(msg: str) -> set[int] | None:
    """The point indices an error message lists (None if the list is cut with '...')."""
    if "..." in msg:
        return None
    m = re.search(r"points? ([\d, ]+?) (?:lies?|are|is) ", msg)
    return {int(x) for x in m.group(1).split(",")} if m else set()


def brute_classes(P: np.ndarray) -> tuple[set[int], set[int]]:
    """Non-extreme points on the hull's boundary, and strictly inside, by brute force (Fractions).

    p is not extreme iff it lies in a closed non-degenerate tetrahedron of the
    others (Caratheodory); it is on the boundary iff some supporting plane
    through three points contains it.
    """
    n = len(P)
    sign = {}
    for q in itertools.combinations(range(n), 4):
        s = frac_orient(*(P[i] for i in q))
        for perm in itertools.permutations(range(4)):
            inv = sum(perm[i] > perm[j] for i in range(4) for j in range(i + 1, 4))
            sign[tuple(q[i] for i in perm)] = -s if inv % 2 else s

    def sgn(a, b, c, d):
        return sign.get((a, b, c, d), 0)

    supporting = []  # sign rows of planes (a, b, c) with every point on one closed side
    for a, b, c in itertools.combinations(range(n), 3):
        s = [sgn(a, b, c, x) for x in range(n)]
        if any(s) and (min(s) >= 0 or max(s) <= 0):
            supporting.append(s)
    boundary, inside = set(), set()
    for p in range(n):
        others = [x for x in range(n) if x != p]
        extreme = True
        for a, b, c, d in itertools.combinations(others, 4):
            if sgn(a, b, c, d) == 0:
                continue
            faces = ((b, c, d, a), (a, c, d, b), (a, b, d, c), (a, b, c, d))
            if all(sgn(x, y, z, p) * sgn(x, y, z, w) >= 0 for x, y, z, w in faces):
                extreme = False
                break
        if not extreme:
            (boundary if any(s[p] == 0 for s in supporting) else inside).add(p)
    return boundary, inside


BB_MSG = "is not a vertex of the hull (it lies inside or on the hull of the others)"


def check_against_brute(P: np.ndarray) -> None:
    boundary, inside = brute_classes(P)
    try:
        h = prepare(P).hull
    except InputError as exc:
        msg = str(exc)
        assert "\n" not in msg
        got = named(msg)
        event("exact fallback named a point" if BB_MSG in msg else "facet/edge" if boundary else "inside")
        if BB_MSG in msg:  # the exact fallback names the first non-vertex it meets
            assert len(got) == 1 and got <= boundary | inside, (msg, boundary, inside)
        elif boundary:
            assert "on a hull facet or edge" in msg and got == boundary, (msg, boundary, inside)
        else:
            one = len(inside) == 1
            assert (f"point{'' if one else 's'} " in msg and f"{'it lies' if one else 'they lie'} inside the hull" in msg
                    and got == inside), (msg, boundary, inside)
        return
    assert not boundary and not inside
    event("accepted, polygonal facets" if h.degenerate else "accepted, simplicial")
    # Accepted: every polygon is an exact, strictly convex, supporting facet.
    for poly in h.polygons:
        a, b, c = poly[:3]
        s = [frac_orient(P[a], P[b], P[c], P[x]) for x in range(len(P))]
        assert max(s) == 0 and all(s[x] == 0 for x in poly) and min(s) < 0
        k = len(poly)
        for i in range(k):
            # consecutive corners turn strictly (seen against a point off the plane)
            off = next(x for x in range(len(P)) if s[x] != 0)
            assert frac_orient(P[poly[i]], P[poly[(i + 1) % k]], P[poly[(i + 2) % k]], P[off]) < 0


# ---------------------------------------------------------------------------
# independent oracle: small lattice sets (many degeneracies)
# ---------------------------------------------------------------------------

lattice_point = st.tuples(*[st.integers(-2, 2)] * 3)


@settings(max_examples=150, **SLOW_OK)
@given(pts=st.lists(lattice_point, min_size=5, max_size=10, unique=True))
def test_lattice_sets_against_brute_force(pts):
    P = np.array(pts, dtype=float)
    try:
        P = check_points(P)
    except InputError:
        assume(False)
    check_against_brute(P)


@settings(max_examples=60, **SLOW_OK)
@given(pts=st.lists(st.tuples(*[st.integers(-1, 1)] * 3), min_size=6, max_size=11, unique=True),
       scale=st.sampled_from([1.0, 3.0, 2.0**-30, 2.0**40]), shift=st.sampled_from([0.0, 0.5, 1e6]))
def test_cube_lattice_subsets_against_brute_force(pts, scale, shift):
    """Subsets of the 27 points of a 3x3x3 grid: squares, points on edges and face centres, scaled."""
    P = np.array(pts, dtype=float) * scale + shift
    try:
        P = check_points(P)
    except InputError:
        assume(False)
    check_against_brute(P)


# ---------------------------------------------------------------------------
# agreement with the former all-pairs check
# ---------------------------------------------------------------------------


def _cases():
    out = []
    for kind in ("sphere", "stacked", "bi-umbrella"):
        for n in (5, 6, 9, 40, 150):
            out.append((kind, n, n))
    for name, (_, sized) in SOLIDS.items():
        for n in ((6, 8, 14, 40) if sized else (None,)):
            out.append((name, n, 0))
    return out


@pytest.mark.parametrize("kind,n,seed", _cases())
def test_same_hull_as_all_pairs_check(kind, n, seed):
    P = generate(kind, n, seed)
    assert outcome(H.convex_hull, P) == outcome(old.convex_hull, P)


@pytest.mark.parametrize("kind,n", [("sphere", 12), ("stacked", 9), ("cube", None), ("prism", 14), ("antiprism", 10),
                                    ("truncated-octahedron", None), ("cuboctahedron", None), ("dodecahedron", None)])
def test_on_facet_is_every_triangle_on_one_facets_corners(kind, n):
    """``on_facet`` against its definition, on all C(n, 3) triangles (in random order, and none)."""
    h = H.convex_hull(generate(kind, n))
    N = h.n
    tris = np.array(list(itertools.combinations(range(N), 3)), dtype=np.int64)
    codes = np.random.default_rng(N).permutation((tris[:, 0] * N + tris[:, 1]) * N + tris[:, 2])
    want = {(a * N + b) * N + c for p in h.polygons for a, b, c in itertools.combinations(sorted(p), 3)}
    got = h.on_facet(codes)
    assert got.dtype == bool and got.tolist() == [int(c) in want for c in codes]
    assert int(got.sum()) == len(want) >= 2 * N - 4
    assert h.on_facet([]).tolist() == []


@settings(max_examples=40, **SLOW_OK)
@given(name=st.sampled_from(sorted(SOLIDS)), k=st.integers(3, 9), eps=st.sampled_from([1e-15, 1e-12, 1e-9, 1e-4]),
       seed=st.integers(0, 2**16), rotate=st.booleans())
def test_same_hull_on_perturbed_and_rotated_solids(name, k, eps, seed, rotate):
    P = generate(name, 2 * k if SOLIDS[name][1] else None)
    if rotate:  # rounding makes facets nearly (not exactly) coplanar
        Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
        P = P @ Q.T
    else:
        P = generate(name, 2 * k if SOLIDS[name][1] else None, seed, perturb=eps)
    P = check_points(P)
    assert outcome(H.convex_hull, P) == outcome(old.convex_hull, P)


@settings(max_examples=40, **SLOW_OK)
@given(n=st.integers(8, 60), seed=st.integers(0, 2**16), data=st.data())
def test_one_point_pushed_slightly_inside(n, seed, data):
    """Move one point towards the centre by 2**-k of its distance (k up to 52: a few ulps).

    Whether it stays a vertex is decided by brute force against the others'
    hull; prepare must agree, name it when it is not, and match the old check.
    """
    P = sphere(n, seed)
    i = data.draw(st.integers(0, n - 1))
    k = data.draw(st.integers(1, 52))
    c = P.mean(axis=0)
    Q = P.copy()
    Q[i] = P[i] + (c - P[i]) * 2.0**-k
    assume(not (Q[i] == P[i]).all())
    Q = check_points(Q)
    others = [x for x in range(n) if x != i]
    # Q[i] is extreme iff some hull facet of the others has it strictly beyond.
    oh = old.convex_hull(Q[others])
    beyond = [frac_orient(*(Q[others[v]] for v in f), Q[i]) for f in oh.facets.tolist()]
    new, was = outcome(H.convex_hull, Q), outcome(old.convex_hull, Q)
    event("still a vertex" if max(beyond) > 0 else "on a facet" if max(beyond) == 0 else "inside")
    assert new == was
    if max(beyond) > 0:
        assert new[0] == "ok"
    else:
        assert new[0] == "error" and re.search(rf"\b{i}\b", new[1])
        assert ("on a hull facet" in new[1]) == (max(beyond) == 0)


@pytest.mark.parametrize("where", ["facet", "edge", "diagonal"])
def test_point_exactly_on_a_polygonal_facet_or_edge(where):
    cube = np.array([[x, y, z] for x in (0, 4) for y in (0, 4) for z in (0, 4)], dtype=float)
    p = {"facet": (1.0, 3.0, 0.0), "edge": (2.0, 0.0, 0.0), "diagonal": (1.0, 1.0, 0.0)}[where]
    for pos in (0, 3, 8):
        P = np.insert(cube, pos, p, axis=0)
        msg = outcome(H.convex_hull, check_points(P))
        assert msg == outcome(old.convex_hull, check_points(P))
        assert msg[0] == "error" and named(msg[1]) == {pos} and "on a hull facet or edge" in msg[1]


def test_many_interior_points_are_listed_like_before():
    rng = np.random.default_rng(5)
    P = np.vstack([sphere(200, 1), 0.5 * sphere(30, 2) * rng.uniform(0.1, 1, (30, 1))])
    P = check_points(rng.permutation(P))
    new = outcome(H.convex_hull, P)
    assert new == outcome(old.convex_hull, P)
    assert new[0] == "error" and "inside the hull" in new[1] and ", ..." in new[1]


# ---------------------------------------------------------------------------
# adversarial proposals
# ---------------------------------------------------------------------------


def _centre(P):
    return H._Centre(P, exact_coordinates(P)[0])


def _accepts(P, tris) -> bool:
    try:
        res = H._certify(P, np.array(tris, dtype=np.int64), _centre(P))
    except H._Rejected:
        return False
    return not isinstance(res[0], str)


def _old_accepts(P, tris) -> bool:
    try:
        res = old._checked(P, np.array(tris, dtype=np.int64))
    except IndexError:  # the former check assumed Qhull-like triangles; a degenerate one broke it
        return False
    return not isinstance(res, (str, tuple))


def _surface_flip(tris: list, rng) -> list | None:
    """Flip a random edge of the triangle surface: abc, abd -> acd, bcd (unoriented)."""
    edges = {}
    for i, t in enumerate(tris):
        for e in itertools.combinations(sorted(t), 2):
            edges.setdefault(e, []).append(i)
    keys = sorted(edges)
    for _ in range(20):
        (a, b) = keys[rng.integers(len(keys))]
        if len(edges[(a, b)]) != 2:
            continue
        i, j = edges[(a, b)]
        c = next(v for v in tris[i] if v not in (a, b))
        d = next(v for v in tris[j] if v not in (a, b))
        if c == d or tuple(sorted((c, d))) in edges:
            continue
        out = [t for k, t in enumerate(tris) if k not in (i, j)]
        return out + [(a, c, d), (b, c, d)]
    return None


@settings(max_examples=60, **SLOW_OK)
@given(n=st.integers(6, 40), seed=st.integers(0, 2**16), kind=st.sampled_from(["sphere", "stacked"]),
       mutation=st.sampled_from(["none", "shuffle", "flip", "flip2", "drop", "double", "relabel"]))
def test_mutated_proposals_rejected_like_all_pairs(n, seed, kind, mutation):
    """In general position a proposal is right iff it is the hull's triangle set: both checks agree."""
    P = generate(kind, n, seed)
    rng = np.random.default_rng(seed)
    truth = [tuple(t) for t in H._qhull_facets(P).tolist()]
    tris = list(truth)
    if mutation == "shuffle":  # triangle order and corner order do not matter
        tris = [tuple(rng.permutation(t)) for t in rng.permutation(tris)]
    elif mutation in ("flip", "flip2"):
        for _ in range(1 if mutation == "flip" else 2):
            tris = _surface_flip(tris, rng) or tris
    elif mutation == "drop":
        tris.pop(int(rng.integers(len(tris))))
    elif mutation == "double":
        tris.append(tris[int(rng.integers(len(tris)))])
    else:
        k = int(rng.integers(len(tris)))
        t = list(tris[k])
        t[int(rng.integers(3))] = int(rng.integers(n))
        tris[k] = tuple(t)
    right = sorted(tuple(sorted(t)) for t in tris) == sorted(tuple(sorted(t)) for t in truth)
    event("proposal right" if right else "proposal wrong")
    assert _accepts(P, tris) == _old_accepts(P, tris) == right


@pytest.mark.parametrize("name,k", [("cube", None), ("prism", 10), ("cuboctahedron", None), ("antiprism", 12),
                                    ("rhombic-dodecahedron", None)])
def test_wrong_proposals_on_solids_end_in_the_same_hull(name, k, monkeypatch):
    """Bad proposals (flipped, dropped) make both checks fall back to the exact construction."""
    P = generate(name, k)
    truth = [tuple(t) for t in H._qhull_facets(P).tolist()]
    ref = canonical(H.convex_hull(P))
    rng = np.random.default_rng(1)
    for trial in range(6):
        tris = _surface_flip(list(truth), rng) if trial % 2 == 0 else truth[1:]
        monkeypatch.setattr(H, "_qhull_facets", lambda P, t=tris: np.array(t, dtype=np.int64))
        monkeypatch.setattr(old, "_qhull_facets", lambda P, t=tris: np.array(t, dtype=np.int64))
        assert canonical(H.convex_hull(P)) == canonical(old.convex_hull(P)) == ref


def test_missing_vertex_is_found_and_repaired(monkeypatch):
    """Qhull leaving out a true vertex: the point is located outside, and the exact construction takes over."""
    P = sphere(30, 3)
    sub = H._qhull_facets(P[1:]) + 1  # the hull of all but point 0, as a proposal for all
    with pytest.raises(H._Rejected, match="outside"):
        H._certify(P, sub, _centre(P))
    monkeypatch.setattr(H, "_qhull_facets", lambda Q: sub)
    assert canonical(H.convex_hull(P)) == canonical(old.convex_hull(P))


def _doubly_wound_bipyramid(k: int, inner: float | None = None):
    """Apexes 0, 1 and a rim 2..k+1 on a regular k-gon, joined in the order of the star {k/2}.

    The triangles (N, w_i, w_i+1), (S, w_i+1, w_i) along the star form a closed
    surface that winds twice around the axis.  With ``inner``, rim point 2 is
    moved to that radius: inside the hull of the others, yet every edge stays
    strictly convex.
    """
    ang = 2 * math.pi * np.arange(k) / k
    rim = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(k)])
    if inner is not None:
        rim[0] *= inner
    P = np.vstack([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], rim])
    star = [2 + (2 * i) % k for i in range(k)]  # 0, 2, 4, ..., wraps twice for odd k
    tris = []
    for i in range(k):
        a, b = star[i], star[(i + 1) % k]
        tris += [(0, a, b), (1, b, a)]
    return P, tris


@pytest.mark.parametrize("k,inner", [(5, None), (7, None), (7, 0.5), (9, 0.55)])
def test_doubly_wound_bipyramid_is_caught_by_the_winding_condition(k, inner):
    P, tris = _doubly_wound_bipyramid(k, inner)
    n = len(P)
    T = np.array(tris)
    o = np.zeros(3)  # the axis centre
    # Every condition but the vertex winding holds (checked here with Fractions):
    s = [frac_orient(*P[list(t)], o) for t in tris]
    assert len(set(s)) == 1 and s[0] != 0  # o strictly inside every plane, one orientation
    if s[0] > 0:
        T = T[:, [0, 2, 1]]
    third = {}  # directed edge -> the triangle's third corner
    for a, b, c in T.tolist():
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            assert (u, v) not in third
            third[(u, v)] = w
    assert all((v, u) in third for u, v in third)  # closed and consistently oriented
    assert len(T) == 2 * n - 4
    strict_edges = {}
    for (u, v), w in third.items():
        assert frac_orient(P[u], P[v], P[w], P[third[(v, u)]]) < 0  # every edge strictly convex
        strict_edges.setdefault(u, set()).add(v)
    assert min(len(e) for e in strict_edges.values()) >= 3
    # ... and yet the surface covers the sphere twice: the winding condition rejects it.
    with pytest.raises(H._Rejected, match="wind"):
        H._certify(P, T, _centre(P))
    assert not _old_accepts(P, T)
    if inner is None:
        assert prepare(P).hull.n == n  # the set itself is in convex position
    else:
        msg = outcome(H.convex_hull, check_points(P))
        assert msg[0] == "error" and named(msg[1]) == {2} and "inside the hull" in msg[1]


def test_exact_centre_when_no_float_lies_inside():
    """Points within one ulp of a plane: no float is strictly inside, the exact centroid is used."""
    base = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, -0.25), (-0.25, 0.5)]
    P = np.array([(x, y, 1.0) for x, y in base] + [(0.25, 0.25, 1.0 + 2.0**-52), (0.5, 0.5, 1.0 - 2.0**-53)])
    P = check_points(P)
    c = _centre(P)
    assert c.Pe is None
    new = outcome(H.convex_hull, P)
    assert new == outcome(old.convex_hull, P)


@settings(max_examples=15, **SLOW_OK)
@given(n=st.integers(5, 80), seed=st.integers(0, 2**16), kind=st.sampled_from(["sphere", "stacked", "bi-umbrella"]))
def test_exact_centre_path_agrees_with_float_path(n, seed, kind):
    P = generate(kind, n, seed)
    ints = exact_coordinates(P)[0]
    T = H._qhull_facets(P)
    a = H._certify(P, T.copy(), H._Centre(P, ints))
    b = H._certify(P, T.copy(), H._Centre(P, ints, exact_only=True))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


# ---------------------------------------------------------------------------
# predicates helpers and verify
# ---------------------------------------------------------------------------

any_float = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=200, deadline=None)
@given(rows=st.lists(st.tuples(any_float, any_float, any_float), min_size=1, max_size=12))
def test_exact_coordinates_match_the_former_construction(rows):
    P = np.array(rows, dtype=float)
    assert exact_coordinates(P) == old.exact_coordinates(P)


def _tets_and_corruptions(pr, rng):
    base = [sorted(t) for t in I.pulling(pr).tet_array().tolist()]
    yield base
    yield [sorted(t) for t in I.random_peeling(pr, rng).tet_array().tolist()]
    yield base[1:]  # a gap
    yield base + [base[0]]  # a face shared three times
    yield base + [[0, 0, 1, 2]]
    yield [[t[0], t[1], t[2], pr.n] if i == 0 else t for i, t in enumerate(base)]
    t0 = base[0]
    yield base[:-1] + [[t0[0], t0[1], t0[2], (t0[3] + 1) % pr.n]]
    yield base + [list(rng.choice(pr.n, 4, replace=False))]
    # a duplicate covering: the pulling cone from two different apexes
    yield base + [sorted(t) for t in I.pulling(pr, 1).tet_array().tolist()]


@pytest.mark.parametrize("kind,n", [("sphere", 12), ("sphere", 60), ("stacked", 30), ("cube", None),
                                    ("prism", 10), ("cuboctahedron", None), ("bi-umbrella", 9)])
def test_verify_verdicts_identical_to_former(kind, n):
    pr = prepare(generate(kind, n, 0))
    rng = np.random.default_rng(0)
    seen = set()
    for tets in _tets_and_corruptions(pr, rng):
        new, was = verify(pr, tets), old.verify(pr, tets)
        assert (new.ok, new.reason) == (was.ok, was.reason)
        seen.add(new.reason)
        if new.ok:
            T = np.array(tets)
            assert edge_count(T) == len({(min(a, b), max(a, b)) for t in T.tolist() for a in t for b in t if a != b})
    assert "" in seen and len(seen) >= 4  # valid ones, and several distinct failures


def test_verify_overlap_and_volume_reasons_identical():
    pr = prepare(sphere(20, 4))
    T = [sorted(t) for t in I.pulling(pr, 0).tet_array().tolist()]
    U = [sorted(t) for t in I.pulling(pr, 5).tet_array().tolist()]
    for tets in (T + U, [T[0], T[0][:3] + [T[1][3]]], T[:2] + T[:2]):
        new, was = verify(pr, tets), old.verify(pr, tets)
        assert (new.ok, new.reason) == (was.ok, was.reason)


@pytest.mark.parametrize("scale", [1e150, 1e200, 1e300, 1e-150, 1e-200, 2.0**-1040])
@pytest.mark.filterwarnings("error")  # overflow in a float filter must stay silent (signs go exact)
def test_extreme_scales_give_the_unit_scale_answer(scale):
    """Qhull fails near 1e200 and the float filters overflow or underflow: the answer must not change."""
    sets = [sphere(40, 1), generate("cube"), generate("cuboctahedron"), np.vstack([sphere(30, 2), [[0.1, 0, 0]]])]
    for P in sets:
        want = outcome(H.convex_hull, check_points(P))
        Q = check_points(P * scale)
        got = outcome(H.convex_hull, Q)
        assert got[0] == want[0]
        if got[0] == "error":
            assert got[1] == want[1]
        else:
            pr, pr1 = prepare(Q), prepare(P)
            assert canonical(pr.hull)[0] == canonical(pr1.hull)[0]
            assert verify(pr, I.pulling(pr).tet_array()).ok
