"""The certificate check, every rejection pinned by its reason (the companion of tests/test_certificate.py).

This file pins every check of the certificate by its reason: for each
rejection path one input that only it refuses.  Those certificates are made by
hand, not by the solver, so that each is small and its bound is known exactly:

- on a simplicial hull, dual +-1 (the facet's side) on k hull facets no two
  of which share an edge gives the bound exactly k: the rows' right-hand
  sides sum to k, every tet on one chosen facet has reduced cost 0 and no tet
  holds two of them.  The octahedron's facets split into two such classes of
  four (its dual graph is the cube's, bipartite), so four alternate facets
  prove its minimum, 4, and three give exactly t - 1 = 3;
- a cell row of a square facet of the cube, dual 1, gives the bound 1.

Each broken certificate differs from a valid one in one field, and the test
asserts the reason text of the one check that refuses it -- so a check that
is dropped, loosened (`>` for `>=`) or fires on the wrong input fails here,
not only somewhere downstream.  The solver's side of the certificate (the
pricing scan, its exactness limits, the certificate it emits) is pinned in
tests/test_certificate_solver.py.
"""

from __future__ import annotations

import dataclasses
import itertools
from fractions import Fraction

import numpy as np
import pytest

from mintet import certificate as C
from mintet.exact import model as M
from mintet.initializers import pulling
from mintet.points import sphere
from mintet.predicates import orient3d_signs
from mintet.problem import prepare
from mintet.solids import solid

from certificate_cases import exact_sign, facet_side, octahedron_certificate


# ---------------------------------------------------------------------------
# every check pinned by its reason (hand-made certificates)
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def octa():
    """(problem, the 4-facet certificate's JSON with denominator 1, the facets)."""
    return octahedron_certificate()


@pytest.fixture(scope="module")
def cube():
    """(problem, a one-cell-row certificate's JSON, bound 1)."""
    pb = prepare(solid("cube"))
    G = C._Geometry(pb.points)
    F = min(G.facets)
    u, w = min(G.facets[F])
    cert = C.Certificate(1, [], [], [(F, (u, w), 1)], Fraction(0), 0)
    bound = C.lagrangian_bound(pb.points, cert, G)
    assert bound == 1
    return pb, C.to_json(C.Certificate(1, [], [], [(F, (u, w), 1)], bound, 1))


def _reason(points, obj, tetrahedra=None) -> str:
    c = C.check(points, obj, tetrahedra)
    assert not c.ok, "accepted"
    return c.reason


# ---------------------------------------------------------------------------
# the hand-made certificates are valid, and their bounds are what they say
# ---------------------------------------------------------------------------


def test_independent_facets_bound_exactly_their_number(octa):
    pb, obj, facets = octa
    c = C.check(pb.points, obj, 4)
    assert c.ok and c.reason == "" and c.bound == 4 and c.lower_bound == 4
    for k in range(5):
        part = C.Certificate(1, facets[:k], [facet_side(pb, f) for f in facets[:k]], [], Fraction(0), 0)
        assert C.lagrangian_bound(pb.points, part) == k
    # The same duals over another denominator: the same exact bound.
    scaled = dict(obj, denominator=8, triangle_duals=[8 * y for y in obj["triangle_duals"]])
    assert C.check(pb.points, scaled, 4).bound == 4
    # Two facets sharing an edge: the tet on both has reduced cost -1.
    f, g = next((f, g) for f, g in itertools.combinations([tuple(sorted(map(int, p))) for p in pb.hull.polygons], 2)
                if len(set(f) & set(g)) == 2)
    both = C.Certificate(1, sorted([f, g]), [facet_side(pb, t) for t in sorted([f, g])], [], Fraction(0), 0)
    assert C.lagrangian_bound(pb.points, both) < 2


def test_numerators_beyond_int64_are_scanned_exactly(octa, cube):
    """Duals of 2**80 take the Python-integer scan; 2**40 is the last the int64 scan takes."""
    for (pb, obj), want in (((octa[0], octa[1]), 4), (cube, 1)):
        for k in (1 << 40, 1 << 80):
            big = dict(obj, denominator=k, triangle_duals=[k * y for y in obj["triangle_duals"]],
                       cell_rows=[dict(r, dual=k * r["dual"]) for r in obj["cell_rows"]])
            c = C.check(pb.points, big)
            assert c.ok and c.bound == want, c.reason


def test_a_bound_below_the_result_checks_as_a_bound(octa):
    pb, obj, facets = octa
    three = C.to_json(C.Certificate(1, facets[:3], [facet_side(pb, f) for f in facets[:3]], [], Fraction(3), 3))
    c = C.check(pb.points, three, 4)
    assert c.ok and c.lower_bound == 3


# ---------------------------------------------------------------------------
# parse: one malformed field at a time
# ---------------------------------------------------------------------------


def test_the_certificate_must_be_an_object_of_this_format(octa):
    pb, obj, _ = octa
    assert _reason(pb.points, [obj]) == "the certificate is not a JSON object"
    assert _reason(pb.points, dict(obj, format="mintet-lp-dual/3")) == (
        "unknown certificate format 'mintet-lp-dual/3' (expected 'mintet-lp-dual/1' or 'mintet-lp-dual/2')")
    no_format = {k: v for k, v in obj.items() if k != "format"}
    assert _reason(pb.points, no_format) == (
        "unknown certificate format None (expected 'mintet-lp-dual/1' or 'mintet-lp-dual/2')")
    # A /2 header is read as such: without its side file it is refused for that, not for its format.
    assert _reason(pb.points, dict(obj, format="mintet-lp-dual/2")) == (
        "a mintet-lp-dual/2 certificate needs side_file {name, bytes, sha256}")


@pytest.mark.parametrize("key", ["denominator", "triangles", "triangle_duals", "cell_rows", "volume_dual", "bound",
                                 "lower_bound"])
def test_every_field_is_required(octa, key):
    pb, obj, _ = octa
    assert _reason(pb.points, {k: v for k, v in obj.items() if k != key}) == f"the certificate has no {key!r}"


def test_the_denominator_is_a_positive_integer(octa):
    pb, obj, _ = octa
    for bad, text in ((1.0, "1.0"), (True, "True"), ("1", "'1'")):
        assert _reason(pb.points, dict(obj, denominator=bad)) == f"denominator must be an integer, got {text}"
    for bad in (0, -1):
        assert _reason(pb.points, dict(obj, denominator=bad)) == f"denominator must be positive, got {bad}"
    assert C.check(pb.points, obj).ok  # denominator 1: the smallest there is


def test_triangles_and_their_duals_are_lists_of_one_length(octa):
    pb, obj, _ = octa
    text = "triangles and triangle_duals must be lists of one length"
    assert _reason(pb.points, dict(obj, triangles=tuple(obj["triangles"]))) == text
    assert _reason(pb.points, dict(obj, triangle_duals={i: y for i, y in enumerate(obj["triangle_duals"])})) == text
    assert _reason(pb.points, dict(obj, triangle_duals=obj["triangle_duals"] + [0])) == text


def test_a_triangle_is_three_increasing_integers_listed_once(octa):
    pb, obj, _ = octa
    tris = obj["triangles"]

    def first(t):
        return dict(obj, triangles=[t] + tris[1:])

    for bad in ((0, 1, 2), [0, 1], [0, 1, 2, 3], 7):
        assert _reason(pb.points, first(bad)) == f"a triangle must be [a, b, c], got {bad!r}"
    assert _reason(pb.points, first([0, 1.0, 2])) == "a triangle's vertex must be an integer, got 1.0"
    assert _reason(pb.points, first([0, 1, False])) == "a triangle's vertex must be an integer, got False"
    for bad in ([1, 1, 2], [0, 2, 2], [0, 2, 1], [2, 1, 3]):
        assert _reason(pb.points, first(bad)) == f"a triangle's vertices must be increasing, got {bad!r}"
    twice = dict(obj, triangles=tris + [tris[0]], triangle_duals=obj["triangle_duals"] + [0])
    assert _reason(pb.points, twice) == "a triangle row is listed twice"


def test_cell_rows_are_facet_edge_dual_objects_listed_once(cube):
    pb, obj = cube
    row = obj["cell_rows"][0]

    def only(r):
        return dict(obj, cell_rows=[r])

    assert _reason(pb.points, dict(obj, cell_rows={"0": row})) == "cell_rows must be a list"
    for r in ([row["facet"], row["edge"], row["dual"]], {k: v for k, v in row.items() if k != "facet"},
              {k: v for k, v in row.items() if k != "edge"}, {k: v for k, v in row.items() if k != "dual"}):
        assert _reason(pb.points, only(r)) == f"a cell row must be {{facet, edge, dual}}, got {r!r}"
    for r in (dict(row, facet=tuple(row["facet"])), dict(row, edge=tuple(row["edge"])), dict(row, edge=row["edge"][:1]),
              dict(row, edge=row["edge"] + [row["facet"][0]])):
        assert _reason(pb.points, only(r)) == (
            f"a cell row's facet is a list of corners and its edge [u, w], got {r!r}")
    assert _reason(pb.points, only(dict(row, facet=row["facet"][:3] + [1.5]))) == (
        "a facet corner must be an integer, got 1.5")
    assert _reason(pb.points, only(dict(row, edge=[row["edge"][0], "3"]))) == "an edge end must be an integer, got '3'"
    assert _reason(pb.points, only(dict(row, dual=0.5))) == "a cell dual must be an integer, got 0.5"
    # The same row again, with its edge and corners in another order, is the same row.
    again = dict(row, edge=row["edge"][::-1], facet=row["facet"][::-1], dual=0)
    assert _reason(pb.points, dict(obj, cell_rows=[row, again])) == "a cell row is listed twice"


def test_the_scalar_fields(octa):
    pb, obj, _ = octa
    assert _reason(pb.points, dict(obj, volume_dual=1)).startswith("a nonzero volume_dual is not supported: fold it")
    assert _reason(pb.points, dict(obj, volume_dual=0.0)) == "volume_dual must be an integer, got 0.0"
    for bad in ("x/y", "1/0", "4.0.0"):
        assert _reason(pb.points, dict(obj, bound=bad)) == f"bound must be an exact rational 'p/q', got {bad!r}"
    assert _reason(pb.points, dict(obj, triangle_duals=[0.5] + obj["triangle_duals"][1:])) == (
        "a triangle dual must be an integer, got 0.5")
    assert _reason(pb.points, dict(obj, lower_bound=4.0)) == "lower_bound must be an integer, got 4.0"
    assert C.check(pb.points, dict(obj, bound="4")).ok and C.check(pb.points, dict(obj, bound="8/2")).ok


# ---------------------------------------------------------------------------
# rows that do not exist for these points
# ---------------------------------------------------------------------------


def test_a_triangle_row_must_name_points_of_the_set(octa):
    pb, obj, facets = octa
    n = pb.n
    extra = dict(obj, triangle_duals=obj["triangle_duals"] + [0])
    assert C.check(pb.points, dict(extra, triangles=obj["triangles"] + [[1, 2, n - 1]])).ok
    for bad in ([1, 2, n], [-1, 0, 1]):
        assert _reason(pb.points, dict(extra, triangles=obj["triangles"] + [bad])) == (
            f"triangle {bad} refers to a point outside 0..{n - 1}")


def test_a_negative_index_cannot_alias_a_facet_and_forge_a_bound():
    """[a - n, b, c] once wrapped onto the facet abc's scan entry without its right-hand side,
    which let a certificate 'prove' a non-optimal tetrahedralization optimal (found by these pins)."""
    pb = prepare(sphere(10, 3))
    n = pb.n
    worse = max((pulling(pb, v) for v in range(n)), key=lambda T: T.tetrahedra)
    assert worse.tetrahedra == 12  # the minimum is 9 (tests/test_exact.py's brute force agrees)
    a, b, c = next(tuple(sorted(map(int, p))) for p in pb.hull.polygons)
    h = facet_side(pb, (a, b, c))
    forged = C.to_json(C.Certificate(1, [(a, b, c), (a - n, b, c)], [h * 12, 0], [], Fraction(12), 12))
    assert _reason(pb.points, forged, worse.tetrahedra) == (
        f"triangle {[a - n, b, c]} refers to a point outside 0..{n - 1}")


def test_rows_of_facets_and_edges_the_hull_does_not_have(cube, octa):
    pb, obj = cube
    row = obj["cell_rows"][0]
    F = row["facet"]
    # A triangle of a square facet has no row of its own: its tets are counted by the edge rows.
    tri = dict(obj, triangles=[F[:3]], triangle_duals=[0])
    assert _reason(pb.points, tri) == (f"triangle {F[:3]} lies in a polygonal hull facet, whose tets are "
                                       "counted by its edge rows, not by triangle rows")
    # Three corners of a square are no facet; nor is an interior quadrilateral.
    for bad in (F[:3], [0, 1, 6, 7]):
        assert _reason(pb.points, dict(obj, cell_rows=[dict(row, facet=bad)])) == (
            f"{sorted(bad)} is not a polygonal hull facet of these points")
    # The square's diagonals are no edges of it, nor is an edge of the cube off this facet.
    diagonal = next(list(e) for e in itertools.combinations(F, 2)
                    if sorted(e) not in [sorted(r["edge"]) for r in _all_cell_rows(pb) if r["facet"] == F])
    off = next(v for v in range(pb.n) if v not in F)
    for bad in (diagonal, [F[0], off]):
        assert _reason(pb.points, dict(obj, cell_rows=[dict(row, edge=bad)])) == (
            f"{sorted(bad)} is not an edge of the facet {F}")
    # Cell rows on a simplicial hull: no polygonal facet at all.
    pbo, objo, _ = octa
    assert _reason(pbo.points, dict(objo, cell_rows=[{"facet": [0, 1, 2, 3], "edge": [0, 1], "dual": 0}])) == (
        "[0, 1, 2, 3] is not a polygonal hull facet of these points")


def _all_cell_rows(pb) -> list[dict]:
    G = C._Geometry(pb.points)
    return [{"facet": list(F), "edge": list(e), "dual": 0} for F, es in sorted(G.facets.items()) for e in sorted(es)]


def test_every_edge_of_every_square_is_a_row(cube):
    pb, obj = cube
    rows = _all_cell_rows(pb)
    assert len(rows) == 6 * 4
    c = C.check(pb.points, dict(obj, cell_rows=rows, bound="0", lower_bound=0))
    assert c.ok and c.bound == 0


# ---------------------------------------------------------------------------
# the claims: bound, lower_bound, and the result they are compared with
# ---------------------------------------------------------------------------


def test_the_claimed_bound_must_be_the_duals_bound(octa, cube):
    pb, obj, _ = octa
    for claim in ("41/10", "399999/100000", "3"):
        b = Fraction(claim)
        assert _reason(pb.points, dict(obj, bound=claim)) == (
            f"its duals give the bound 4 (4.000000), not the {b} ({float(b):.6f}) it claims")
    # A wrong denominator, a dropped row: the duals no longer give the claimed bound.
    c = C.check(pb.points, dict(obj, denominator=2))
    assert not c.ok and c.reason.startswith("its duals give the bound 2 ") and c.bound == 2 and c.lower_bound == 2
    dropped = dict(obj, triangles=obj["triangles"][1:], triangle_duals=obj["triangle_duals"][1:])
    assert _reason(pb.points, dropped).startswith("its duals give the bound 3 (3.000000), not the 4 ")
    pbc, objc = cube
    assert _reason(pbc.points, dict(objc, cell_rows=[])).startswith("its duals give the bound 0 (0.000000), not the 1 ")


def test_lower_bound_must_be_the_ceiling_of_the_bound(octa):
    pb, obj, facets = octa
    for claim in (3, 5):
        c = C.check(pb.points, dict(obj, lower_bound=claim))
        assert not c.ok and c.reason == f"it claims lower_bound {claim}, but ceil(4) = 4"
        assert (c.bound, c.lower_bound) == (4, 4)
    # A fractional bound: the ceiling, not the floor or the bound rounded.
    half = C.to_json(C.Certificate(2, facets[:3], [facet_side(pb, f) for f in facets[:3]], [], Fraction(3, 2), 2))
    assert C.check(pb.points, half).ok
    assert _reason(pb.points, dict(half, lower_bound=1)) == "it claims lower_bound 1, but ceil(3/2) = 2"


def test_a_bound_cannot_exceed_the_result(octa):
    pb, obj, _ = octa
    assert C.check(pb.points, obj, 4).ok  # bound 4 = 4 tetrahedra: a proof of optimality
    c = C.check(pb.points, obj, 3)
    assert not c.ok and c.reason == "its bound 4 exceeds the 3 tetrahedra of the result (impossible)"
    assert C.check(pb.points, obj, None).ok


# ---------------------------------------------------------------------------
# the points: what the checker's own geometry refuses
# ---------------------------------------------------------------------------


def test_points_the_checker_refuses(octa):
    _, obj, _ = octa
    text = "the points must be n >= 4 finite 3-vectors"
    P = solid("octahedron")
    for bad in (P[:, :2], P.ravel(), P[:3], np.where(np.arange(18).reshape(6, 3) == 4, np.nan, P),
                np.where(np.arange(18).reshape(6, 3) == 4, np.inf, P)):
        assert _reason(bad, obj) == text
    collinear = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    assert _reason(collinear, obj) == "three of the points are collinear (not in convex position)"
    assert _reason(np.vstack([P, [[0.1, 0.1, 0.1]]]), obj) == "point 6 is not on the hull (not in convex position)"
    cube = solid("cube")
    a, b, c = (int(v) for v in prepare(cube).hull.polygons[0][:3])
    inside = 0.5 * cube[a] + 0.3 * cube[b] + 0.2 * cube[c]
    assert _reason(np.vstack([cube, inside]), obj).startswith("point 8 lies on the facet [")


def test_four_points_have_no_polygonal_facet_and_bound_zero():
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    empty = C.to_json(C.Certificate(1, [], [], [], Fraction(0), 0))
    c = C.check(P, empty, 1)
    assert c.ok and c.bound == 0


def test_the_first_point_off_the_hull_is_named():
    P = solid("octahedron")
    c = C.check(np.vstack([P, [[0.1, 0.1, 0.1], [-0.1, 0.0, 0.2]]]), C.to_json(C.Certificate(1, [], [], [], 0, 0)))
    assert c.reason == "point 6 is not on the hull (not in convex position)"


def test_a_facet_row_on_four_points():
    """n = 4: each facet has one point on its side (p = 1), and its dual counts the one tet."""
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    pb = prepare(P)
    for f in itertools.combinations(range(4), 3):
        cert = C.to_json(C.Certificate(1, [f], [facet_side(pb, f)], [], Fraction(1), 1))
        c = C.check(P, cert, 1)
        assert c.ok and c.bound == 1, (f, c.reason)
        assert _reason(P, dict(cert, triangle_duals=[-facet_side(pb, f)], bound="1")).startswith("its duals give the bound -1 ")


def test_certificates_and_checks_are_values():
    cert = C.parse(C.to_json(C.Certificate(1, [], [], [], Fraction(0), 0)))
    c = C.check(solid("octahedron"), C.to_json(cert))
    for obj, name in ((cert, "bound"), (c, "ok")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, None)


def _brute_bound(pb, duals: dict, D: int) -> Fraction:
    """The Lagrangian bound of triangle duals {(a, b, c): Y} / D by enumeration, in Python integers."""
    hull = {tuple(sorted(map(int, p))) for p in pb.hull.polygons}
    total = sum(facet_side(pb, t) * y for t, y in duals.items() if t in hull)
    for s in itertools.combinations(range(pb.n), 4):
        if orient3d_signs(pb.points, np.array([s]))[0] == 0:
            continue
        d = D
        for t in itertools.combinations(s, 3):
            (apex,) = set(s) - set(t)
            d -= int(orient3d_signs(pb.points, np.array([[*t, apex]]))[0]) * duals.get(t, 0)
        total += min(0, d)
    return Fraction(total, D)


def test_the_largest_number_picks_the_scan(octa):
    """One huge dual beside small ones (denominator 1, duals +-1): the Python-integer scan, exactly."""
    pb, obj, facets = octa
    k = 1 << 80
    inner = [0, 1, 5]  # no hull facet: an interior triangle
    assert tuple(inner) not in {tuple(sorted(map(int, p))) for p in pb.hull.polygons}
    big = dict(obj, triangles=obj["triangles"] + [inner], triangle_duals=obj["triangle_duals"] + [k])
    c = C.check(pb.points, big)
    want = _brute_bound(pb, {**{f: facet_side(pb, f) for f in facets}, tuple(inner): k}, 1)
    assert want < -k // 2 and c.bound == want and c.reason.startswith("its duals give the bound")


@pytest.mark.parametrize("scale", [(1.0, 1.0, 1.0), (1e3, 1e3, 1e3), (1e-3, 1e-3, 1e-3), (1e3, 1.0, 1e-3)],
                         ids=["unit", "large", "small", "anisotropic"])
def test_the_checkers_signs_where_the_float_determinant_is_wrong(scale):
    """Quads with a fourth point rounded onto the others' plane: the naive float determinant
    has the wrong sign on about a third of them; the filter must send every one of those to
    the exact fallback (a loosened error bound or a smaller permanent accepts some)."""
    rng = np.random.default_rng(7)
    m = 1500
    p, q, r = (rng.uniform(-1, 1, (m, 3)) * scale for _ in range(3))
    u, v = rng.uniform(-1, 2, (2, m, 1))
    P = np.stack([p, q, r, p + u * (q - p) + v * (r - p)], axis=1).reshape(-1, 3)
    quads = np.arange(4 * m).reshape(m, 4)
    quads[1::2] = quads[1::2][:, [1, 0, 2, 3]]  # both orientations
    want = np.array([exact_sign(P, row) for row in quads])
    a, b, c, d = (P[quads[:, i]] for i in range(4))
    x1, y1, z1 = (a - d).T
    x2, y2, z2 = (b - d).T
    x3, y3, z3 = (c - d).T
    naive = -np.sign(x1 * (y2 * z3 - z2 * y3) + x2 * (y3 * z1 - z3 * y1) + x3 * (y1 * z2 - z1 * y2))
    assert (naive != want).sum() > m // 5 and set(want.tolist()) == {-1, 1}
    assert np.array_equal(C._signs(P, C._exact_ints(P), quads), want)


def test_the_exact_fallback_on_determinants_of_one():
    """A unimodular matrix with entries near 2**41: the float determinant is 0, the exact one +-1."""
    N = 1 << 20
    L = [[1, 0, 0], [N, 1, 0], [N, N, 1]]
    U = [[1, N, N], [0, 1, N], [0, 0, 1]]
    M = [[sum(L[i][k] * U[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    P = np.array([[0, 0, 0]] + M, dtype=float)
    assert np.array_equal(C._signs(P, C._exact_ints(P), np.array([[0, 1, 2, 3], [0, 2, 1, 3], [1, 0, 2, 3]])), [1, -1, -1])
