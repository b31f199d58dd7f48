"""The independent certificate check: it agrees with the solver, and every kind of tampering fails it.

:mod:`mintet.certificate` and :mod:`mintet.exact` compute the Lagrangian
bound with separate code (signs, hull facets, scans); equal exact bounds on
many duals are a check of both.

The second half pins every check of the certificate by its reason: for each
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
pricing scan, its exactness limits, the certificate it emits) is pinned at
the end.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
from fractions import Fraction

import numpy as np
import pytest
from click.testing import CliRunner

from mintet import certificate as C
from mintet.exact import model as M
from mintet.exact import pricing, solve_exact
from mintet.exact import reference as R
from mintet.initializers import pulling
from mintet.points import sphere, write_points
from mintet.predicates import orient3d_signs
from mintet.problem import prepare
from mintet.solids import solid


def _solved(points):
    pb = prepare(points)
    r = solve_exact(pb)
    assert r.status == "certified" and isinstance(r.certificate, C.Certificate), r.summary()
    return pb, r, C.to_json(r.certificate)


def solver_bound(pb, Y, bits, Z=None) -> Fraction:
    """The solver's own exact bound of the dense dual (Y, Z) / 2**bits (Y by triangle code, Z per cell edge)."""
    M.check_supported(pb)
    S = R.space(pb)
    Y, Z = R.check_exact(S, Y, bits, Z)
    Ye = R.effective(S, Y, Z)
    neg, _, _ = R.scan(S, Ye, bits)
    return Fraction(R.bound_numerator(S, Ye, bits, neg, Z), 1 << bits)


def certificate_of(pb, Y, bits, bound, Z=None) -> C.Certificate:
    """The solver's certificate of the dense dual (Y, Z) / 2**bits."""
    Yt = np.asarray(Y, dtype=np.int64)[R.space(pb).tcode]  # by triangle rank
    rows = np.flatnonzero(Yt)
    Mo = M.model(pb)
    Z = np.zeros(Mo.n_cells, dtype=np.int64) if Z is None else np.asarray(Z, dtype=np.int64)
    return pricing.certificate_of(Mo, pricing.ExactDual(rows, Yt[rows], Z, bits), bound)


@pytest.fixture(scope="module")
def sphere_cert():
    return _solved(sphere(14, 2))


@pytest.fixture(scope="module")
def solid_cert():
    return _solved(solid("cuboctahedron"))


@pytest.mark.parametrize("which", ["sphere_cert", "solid_cert"])
def test_the_solvers_certificate_checks(which, request):
    pb, r, obj = request.getfixturevalue(which)
    c = C.check(pb.points, obj, r.tetrahedra)
    assert c.ok, c.reason
    assert c.bound == r.certificate.bound and c.lower_bound == r.tetrahedra
    assert json.loads(json.dumps(obj)) == obj  # plain JSON: ints and strings only
    assert obj["denominator"] == r.certificate.denominator and r.certificate.denominator.bit_count() == 1
    assert C.check(pb.points, r.certificate, r.tetrahedra) == c  # the object itself checks alike
    assert all(abs(y) < 2**53 for y in obj["triangle_duals"])  # exact even for a double-based JSON reader
    assert bool(obj["cell_rows"]) == pb.hull.degenerate


def test_tampered_duals_fail(sphere_cert):
    pb, r, obj = sphere_cert
    bad = copy.deepcopy(obj)
    bad["triangle_duals"][len(bad["triangle_duals"]) // 2] += obj["denominator"] // 4
    c = C.check(pb.points, bad, r.tetrahedra)
    assert not c.ok and "not the" in c.reason
    assert c.bound < r.certificate.bound  # moving off the optimum only lowers the bound: it stays valid


def test_a_dropped_row_fails(sphere_cert, solid_cert):
    pb, r, obj = sphere_cert
    bad = copy.deepcopy(obj)
    i = int(np.argmax(np.abs(bad["triangle_duals"])))
    del bad["triangles"][i], bad["triangle_duals"][i]
    assert not C.check(pb.points, bad, r.tetrahedra).ok
    pb, r, obj = solid_cert
    bad = copy.deepcopy(obj)
    del bad["cell_rows"][0]
    assert not C.check(pb.points, bad, r.tetrahedra).ok


def test_a_wrong_denominator_fails(sphere_cert):
    pb, r, obj = sphere_cert
    for D in (obj["denominator"] * 2, obj["denominator"] - 1):
        c = C.check(pb.points, dict(obj, denominator=D), r.tetrahedra)
        assert not c.ok and "not the" in c.reason
    assert "positive" in C.check(pb.points, dict(obj, denominator=0)).reason


def test_a_certificate_from_other_points_fails(sphere_cert):
    pb, r, obj = sphere_cert
    other = prepare(sphere(14, 3))
    c = C.check(other.points, obj)
    assert not c.ok


def test_claims_must_match_the_duals(sphere_cert):
    pb, r, obj = sphere_cert
    b = Fraction(obj["bound"])
    assert not C.check(pb.points, dict(obj, bound=str(b + Fraction(1, 10**6))), r.tetrahedra).ok
    assert "lower_bound" in C.check(pb.points, dict(obj, lower_bound=obj["lower_bound"] + 1), r.tetrahedra).reason
    # A genuine bound does not make a smaller tetrahedralization possible.
    assert "exceeds" in C.check(pb.points, obj, r.tetrahedra - 1).reason


def test_rows_must_exist_for_the_points(sphere_cert, solid_cert):
    pb, r, obj = solid_cert
    n = pb.n
    sq = next(sorted(map(int, p)) for p in pb.hull.polygons if len(p) == 4)
    # A triangle row inside a square facet: its tets are counted by the edge rows.
    bad = dict(obj, triangles=obj["triangles"] + [sq[:3]], triangle_duals=obj["triangle_duals"] + [1])
    assert "polygonal hull facet" in C.check(pb.points, bad).reason
    row = dict(obj["cell_rows"][0])
    assert "not a polygonal hull facet" in C.check(
        pb.points, dict(obj, cell_rows=[dict(row, facet=row["facet"][:3])] + obj["cell_rows"][1:])).reason
    # A diagonal of the square is no edge of it.
    assert "not an edge" in C.check(
        pb.points, dict(obj, cell_rows=[dict(row, facet=sq, edge=_diagonal(pb, sq))] + obj["cell_rows"][1:])).reason
    pb, r, obj = sphere_cert
    assert "outside" in C.check(pb.points, dict(obj, triangles=[[0, 1, pb.n]] + obj["triangles"][1:])).reason
    for broken in (dict(obj, format="x"), {k: v for k, v in obj.items() if k != "denominator"},
                   dict(obj, triangle_duals=obj["triangle_duals"][:-1]), dict(obj, triangles=[[2, 1, 0]] + obj["triangles"][1:]),
                   dict(obj, volume_dual=1), dict(obj, denominator=1.5), dict(obj, bound="x/y")):
        c = C.check(pb.points, broken)
        assert not c.ok and c.reason


def _diagonal(pb, sq):
    """Two corners of the square facet sq that are not joined by one of its edges."""
    edges = {tuple(sorted((p[i], p[(i + 1) % 4]))) for p in pb.hull.polygons if sorted(map(int, p)) == sq for i in range(4)}
    return next(list(e) for e in itertools.combinations(sq, 2) if e not in edges)


def test_points_not_in_convex_position_are_refused():
    P = np.vstack([sphere(10, 1), [[0.0, 0.0, 0.0]]])
    with pytest.raises(C.CertificateError, match="not on the hull"):
        C._Geometry(P)
    cube = solid("cube")
    a, b, c = prepare(cube).hull.polygons[0][:3]
    inside = 0.5 * cube[a] + 0.3 * cube[b] + 0.2 * cube[c]  # inside a square facet, exactly on its plane
    with pytest.raises(C.CertificateError, match="not one of its corners"):
        C._Geometry(np.vstack([cube, inside]))


@pytest.mark.parametrize("points", [sphere(11, 7), solid("prism", 10), solid("rhombic-dodecahedron")],
                         ids=["sphere", "pentagonal-prism", "rhombic-dodecahedron"])
def test_random_duals_give_the_solvers_bound(points):
    """Two separate implementations, one exact value -- on duals far from optimal too."""
    pb = prepare(points)
    n = pb.n
    rng = np.random.default_rng(5)
    G = C._Geometry(pb.points)
    tris = [t for t in itertools.combinations(range(n), 3) if (t[0] * n + t[1]) * n + t[2] not in G.poly_side]
    polys = [tuple(int(v) for v in p) for p in pb.hull.polygons if len(p) > 3]
    cells = [(tuple(sorted(p)), tuple(sorted((p[i], p[(i + 1) % len(p)])))) for p in polys for i in range(len(p))]
    for scale in (0.05, 0.3, 1.0):
        bits = 24
        Y = np.rint(rng.normal(size=len(tris)) * scale * (1 << bits)).astype(np.int64)
        Z = np.rint(rng.normal(size=len(cells)) * scale * (1 << bits)).astype(np.int64)
        dense = np.zeros(n**3, dtype=np.int64)
        dense[[(a * n + b) * n + c for a, b, c in tris]] = Y
        want = solver_bound(pb, dense, bits, Z if cells else None)
        cert = C.Certificate(1 << bits, tris, Y.tolist(), [(F, e, int(z)) for (F, e), z in zip(cells, Z)], want, 0)
        assert C.lagrangian_bound(pb.points, cert, G) == want
        # The same duals over a denominator too large for int64: the Python-integer scan.
        k = 1 << 30
        big = C.Certificate(cert.denominator * k, tris, [y * k for y in cert.triangle_duals],
                            [(F, e, z * k) for F, e, z in cert.cell_rows], want, 0)
        assert C.lagrangian_bound(pb.points, big, G) == want


def test_the_checkers_signs_are_exact_on_near_degenerate_points():
    # Cube corners (many coplanar quadruples) nudged by an ulp or two: signs the float filter cannot decide.
    rng = np.random.default_rng(3)
    P = solid("cube")[rng.integers(0, 8, 14)] * 3.0
    P = P + rng.integers(-2, 3, P.shape) * np.spacing(P + 1.0)
    q = np.array(list(itertools.combinations(range(len(P)), 4)), dtype=np.int64)
    got = C._signs(P, C._exact_ints(P), q)
    assert np.array_equal(got, orient3d_signs(P, q))
    assert 0 < np.count_nonzero(got == 0) < len(q) and np.count_nonzero(got) > 0


def test_verify_checks_the_certificate_in_the_file(tmp_path, sphere_cert):
    from mintet.cli.main import cli

    pts, out = tmp_path / "p.csv", tmp_path / "r.json"
    write_points(pts, sphere(13, 4))
    run = CliRunner()
    assert run.invoke(cli, ["exact", str(pts), "-o", str(out)]).exit_code == 0
    res = run.invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 0 and "optimal (certificate checks)" in res.output, res.output
    data = json.loads(out.read_text())
    head = data["certificate"]
    assert head["format"] == C.FORMAT_2 and "triangles" not in head
    side = tmp_path / head["side_file"]["name"]
    assert side == tmp_path / "r.json.dual.npz"
    with np.load(side) as z:
        tris, duals = z["triangles"], z["triangle_duals"]
    assert len(tris) == head["triangle_rows"] > 0
    # Its /1 twin (every row inline) checks to the same bound, by both scans.
    twin = C.to_json(C.parse(head, base=tmp_path))
    assert twin["format"] == C.FORMAT and twin["triangles"] == tris.tolist()
    c1, c2 = C.check(sphere(13, 4), twin), C.check(sphere(13, 4), head, base=tmp_path, bound_of=pricing.certificate_bound)
    assert c1.ok and c2.ok and c1.bound == c2.bound == Fraction(head["bound"])
    # The /1 twin in the result file: verify reads /1 as before.
    out.write_text(json.dumps(dict(data, certificate=twin)))
    assert run.invoke(cli, ["verify", str(pts), str(out)]).exit_code == 0
    twin["triangle_duals"][0] += twin["denominator"] // 4
    out.write_text(json.dumps(dict(data, certificate=twin)))
    res = run.invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 1 and "certificate does not check" in res.output
    # Another point set's certificate pasted into this result.
    out.write_text(json.dumps(dict(data, certificate=sphere_cert[2])))
    res = run.invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 1 and "certificate does not check" in res.output
    # The side file tampered with, truncated, missing: one line each, exit 1.
    out.write_text(json.dumps(data))
    good = side.read_bytes()
    bumped = duals.copy()
    bumped[0] += 1
    np.savez_compressed(side, triangles=tris, triangle_duals=bumped)
    for broken, reason in ((None, "does not match the SHA-256"), (good[:-10], "truncated or replaced"),
                           (b"", "truncated or replaced")):
        if broken is not None:
            side.write_bytes(broken)
        res = run.invoke(cli, ["verify", str(pts), str(out)])
        assert res.exit_code == 1 and reason in res.output, res.output
        assert len(res.output.strip().splitlines()) == 2  # the valid line, then the one reason
    side.unlink()
    res = run.invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 1 and "cannot read the certificate's side file" in res.output
    # The header's own claims are checked too, once the side file is intact again.
    side.write_bytes(good)
    res = run.invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 0, res.output
    for key, val, reason in (("triangle_rows", head["triangle_rows"] + 1, "triangle rows"),
                             ("side_file", dict(head["side_file"], name="../r.json.dual.npz"), "plain file name"),
                             ("side_file", "x", "side_file {name, bytes, sha256}")):
        c = C.check(sphere(13, 4), dict(head, **{key: val}), base=tmp_path)
        assert not c.ok and reason in c.reason, c.reason


def test_a_compact_certificate_with_an_altered_archive_is_refused(tmp_path, sphere_cert):
    """A side file whose bytes match its header but whose content is not the archive the format names."""
    import hashlib

    pb, r, obj = sphere_cert
    head = C.write_compact(r.certificate, tmp_path / "c.npz")
    assert C.check(pb.points, head, r.tetrahedra, base=tmp_path).ok
    for content in (b"not an archive", None):
        path = tmp_path / "c.npz"
        if content is None:  # an archive with the wrong shapes
            np.savez(path, triangles=np.zeros((3, 2), dtype=np.int64), triangle_duals=np.zeros(3, dtype=np.int64))
            content = path.read_bytes()
        path.write_bytes(content)
        forged = dict(head, side_file=dict(head["side_file"], bytes=len(content),
                                           sha256=hashlib.sha256(content).hexdigest()))
        c = C.check(pb.points, forged, base=tmp_path)
        assert not c.ok and ("not a numpy .npz" in c.reason or "(k, 3) integers" in c.reason), c.reason


def test_the_compiled_check_agrees_with_the_reference_and_refuses_the_same_rows(sphere_cert, solid_cert):
    for pb, r, obj in (sphere_cert, solid_cert):
        ref = C.check(pb.points, obj, r.tetrahedra)
        fast = C.check(pb.points, obj, r.tetrahedra, bound_of=pricing.certificate_bound)
        assert ref == fast and ref.ok
    pb, r, obj = solid_cert
    sq = next(sorted(map(int, p)) for p in pb.hull.polygons if len(p) == 4)
    row = dict(obj["cell_rows"][0])
    for bad in (dict(obj, triangles=obj["triangles"] + [sq[:3]], triangle_duals=obj["triangle_duals"] + [1]),
                dict(obj, triangles=[[0, 1, pb.n]] + obj["triangles"][1:]),
                dict(obj, cell_rows=[dict(row, facet=row["facet"][:3])] + obj["cell_rows"][1:]),
                dict(obj, cell_rows=[dict(row, facet=sq, edge=_diagonal(pb, sq))] + obj["cell_rows"][1:])):
        ref, fast = C.check(pb.points, bad), C.check(pb.points, bad, bound_of=pricing.certificate_bound)
        assert not ref.ok and ref == fast


def test_verify_reports_a_bound_below_the_result_as_a_gap(tmp_path, sphere_cert):
    """A genuine certificate beside a worse tetrahedralization: valid, with its gap, not optimal."""
    from mintet.cli.main import cli
    from mintet.initializers import pulling
    from mintet.results import result_dict, write_json

    pb, r, obj = sphere_cert
    worse = max((pulling(pb, v) for v in range(pb.n)), key=lambda T: T.tetrahedra)
    assert worse.tetrahedra > r.tetrahedra
    pts, out = tmp_path / "p.csv", tmp_path / "r.json"
    write_points(pts, pb.points)
    write_json(out, result_dict(worse, "pulling", None, certificate=obj), compact=True)
    res = CliRunner().invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 0, res.output
    assert f"lower bound {r.tetrahedra} tetrahedra (certificate checks" in res.output
    assert f"gap {worse.tetrahedra - r.tetrahedra}" in res.output and "not proven optimal" in res.output


# ---------------------------------------------------------------------------
# every check pinned by its reason (hand-made certificates)
# ---------------------------------------------------------------------------


def _side(pb, tri) -> int:
    """The side of the hull facet tri that the other points lie on (its h_t)."""
    a, b, c = tri
    o = next(v for v in range(pb.n) if v not in tri)
    return int(orient3d_signs(pb.points, np.array([[a, b, c, o]]))[0])


def _independent_facets(pb) -> list[tuple[int, int, int]]:
    """Greedily, hull facets no two of which share an edge (no 4-subset holds two of them)."""
    out: list[tuple[int, int, int]] = []
    for p in pb.hull.polygons:
        f = tuple(sorted(int(v) for v in p))
        if all(len(set(f) & set(g)) < 2 for g in out):
            out.append(f)
    return out


@pytest.fixture(scope="module")
def octa():
    """(problem, the 4-facet certificate's JSON with denominator 1, the facets)."""
    pb = prepare(solid("octahedron"))
    facets = _independent_facets(pb)
    assert len(facets) == 4
    cert = C.Certificate(1, facets, [_side(pb, f) for f in facets], [], Fraction(4), 4)
    return pb, C.to_json(cert), facets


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
        part = C.Certificate(1, facets[:k], [_side(pb, f) for f in facets[:k]], [], Fraction(0), 0)
        assert C.lagrangian_bound(pb.points, part) == k
    # The same duals over another denominator: the same exact bound.
    scaled = dict(obj, denominator=8, triangle_duals=[8 * y for y in obj["triangle_duals"]])
    assert C.check(pb.points, scaled, 4).bound == 4
    # Two facets sharing an edge: the tet on both has reduced cost -1.
    f, g = next((f, g) for f, g in itertools.combinations([tuple(sorted(map(int, p))) for p in pb.hull.polygons], 2)
                if len(set(f) & set(g)) == 2)
    both = C.Certificate(1, sorted([f, g]), [_side(pb, t) for t in sorted([f, g])], [], Fraction(0), 0)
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
    three = C.to_json(C.Certificate(1, facets[:3], [_side(pb, f) for f in facets[:3]], [], Fraction(3), 3))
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
    h = _side(pb, (a, b, c))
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
    half = C.to_json(C.Certificate(2, facets[:3], [_side(pb, f) for f in facets[:3]], [], Fraction(3, 2), 2))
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
        cert = C.to_json(C.Certificate(1, [f], [_side(pb, f)], [], Fraction(1), 1))
        c = C.check(P, cert, 1)
        assert c.ok and c.bound == 1, (f, c.reason)
        assert _reason(P, dict(cert, triangle_duals=[-_side(pb, f)], bound="1")).startswith("its duals give the bound -1 ")


def test_certificates_and_checks_are_values():
    cert = C.parse(C.to_json(C.Certificate(1, [], [], [], Fraction(0), 0)))
    c = C.check(solid("octahedron"), C.to_json(cert))
    for obj, name in ((cert, "bound"), (c, "ok")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, None)


def _brute_bound(pb, duals: dict, D: int) -> Fraction:
    """The Lagrangian bound of triangle duals {(a, b, c): Y} / D by enumeration, in Python integers."""
    hull = {tuple(sorted(map(int, p))) for p in pb.hull.polygons}
    total = sum(_side(pb, t) * y for t, y in duals.items() if t in hull)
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
    want = _brute_bound(pb, {**{f: _side(pb, f) for f in facets}, tuple(inner): k}, 1)
    assert want < -k // 2 and c.bound == want and c.reason.startswith("its duals give the bound")


def _exact_sign(P, row) -> int:
    A, B, Cc, D = ([Fraction(float(x)) for x in P[i]] for i in row)
    u, v, w = ([B[j] - A[j] for j in range(3)], [Cc[j] - A[j] for j in range(3)], [D[j] - A[j] for j in range(3)])
    e = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
    return (e > 0) - (e < 0)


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
    want = np.array([_exact_sign(P, row) for row in quads])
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


# ---------------------------------------------------------------------------
# the solver's side: its exactness limits, the certificate it emits, the pricing scan
# ---------------------------------------------------------------------------


def _dense(pb, tris, duals) -> np.ndarray:
    n = pb.n
    Y = np.zeros(n**3, dtype=np.int64)
    for (a, b, c), y in zip(tris, duals):
        Y[(a * n + b) * n + c] = y
    return Y


def test_a_bound_of_t_proves_t_and_t_minus_1_does_not(octa):
    pb, _, facets = octa
    tets = pulling(pb, 0).tet_array()
    assert len(tets) == 4
    sides = [_side(pb, f) for f in facets]
    for bits in (0, 5, 44):
        four = certificate_of(pb, _dense(pb, facets, [s << bits for s in sides]), bits, Fraction(4))
        c = C.check(pb.points, four, len(tets))
        assert c.ok and c.lower_bound == len(tets) and four.denominator == 1 << bits
    Y3 = _dense(pb, facets[:3], sides[:3])
    assert solver_bound(pb, Y3, 0) == 3
    c = C.check(pb.points, certificate_of(pb, Y3, 0, Fraction(3)), len(tets))
    assert c.ok and c.lower_bound == 3 < len(tets)  # 3 = t - 1: every tetrahedralization has > 2, not > 3
    # The smallest case: one tetrahedron, the zero dual, bound 0 = t - 1.
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    one = prepare(P)
    assert solver_bound(one, np.zeros(64, dtype=np.int64), 0) == 0
    c = C.check(P, certificate_of(one, np.zeros(64, dtype=np.int64), 0, Fraction(0)), 1)
    assert c.ok and c.lower_bound == 0


def test_wrong_claims_and_wrong_counts_are_refused_without_raising(octa):
    pb, _, facets = octa
    tets = pulling(pb, 0).tet_array()
    sides = [_side(pb, f) for f in facets]
    Y = _dense(pb, facets, sides)
    # Bits beyond the exact int64 scan: the solver refuses to evaluate the (valid) dual.
    with pytest.raises(ValueError, match="dual too large"):
        solver_bound(pb, _dense(pb, facets, [s << 45 for s in sides]), 45)
    with pytest.raises(ValueError, match="numerators must be"):
        solver_bound(pb, Y[:-1], 0)
    assert "exceeds the 3 tetrahedra" in C.check(pb.points, certificate_of(pb, Y, 0, Fraction(4)), len(tets) - 1).reason
    assert "not the 9/2" in C.check(pb.points, certificate_of(pb, Y, 0, Fraction(9, 2)), len(tets)).reason


def test_the_scans_limits_are_exactly_the_documented_ones(octa):
    pb, _, facets = octa
    n = pb.n
    f = facets[0]
    code = (f[0] * n + f[1]) * n + f[2]
    for y in (1 << 44, -(1 << 44)):
        Y = np.zeros(n**3, dtype=np.int64)
        Y[code] = y
        # The value is the independent checker's (its own scan: Python integers above 2**40).
        assert solver_bound(pb, Y, 44) == C.lagrangian_bound(pb.points, C.Certificate(1 << 44, [f], [y], [], 0, 0))
        Y[code] = y + (1 if y > 0 else -1)
        with pytest.raises(ValueError, match=r"dual too large for exact evaluation \(need \|Y\| <= 2\*\*44, "
                                             r"\|Z\| <= 2\*\*42, 0 <= bits <= 44\)"):
            solver_bound(pb, Y, 44)
    # An entry at a code that is no sorted triangle is ignored, however large.
    Y = np.zeros(n**3, dtype=np.int64)
    Y[(5 * n + 1) * n + 0] = 1 << 60
    assert solver_bound(pb, Y, 0) == 0
    for bits in (-1, 45):
        with pytest.raises(ValueError, match="dual too large"):
            solver_bound(pb, np.zeros(n**3, dtype=np.int64), bits)
    assert solver_bound(pb, np.zeros(n**3, dtype=np.int64), 0) == 0
    with pytest.raises(ValueError, match=f"numerators must be an integer vector of length n\\*\\*3 = {n**3}"):
        solver_bound(pb, np.zeros(n**3 - 1, dtype=np.int64), 0)
    with pytest.raises(ValueError, match="numerators must be an integer vector"):
        solver_bound(pb, np.zeros(n**3), 0)
    assert solver_bound(pb, np.zeros(n**3, dtype=np.uint8), 0) == 0
    # No cell rows on a simplicial hull: an empty list of them (a float array, as np.asarray([]) is) is fine.
    assert solver_bound(pb, np.zeros(n**3, dtype=np.int64), 0, np.asarray([])) == 0
    with pytest.raises(ValueError, match=r"cells must be an integer vector of length 0 \(one per polygon edge\)"):
        solver_bound(pb, np.zeros(n**3, dtype=np.int64), 0, np.zeros(1, dtype=np.int64))


def test_cell_duals_beyond_2_to_42_are_refused():
    pb = prepare(solid("cube"))
    edges = M.cell_edges(pb)
    m = len(edges)
    F = next(tuple(sorted(int(v) for v in p)) for p in pb.hull.polygons if len(p) > 3)
    assert set(edges[0]) <= set(F)  # the first cell row is an edge of the first square
    row = (F, tuple(sorted(edges[0])))
    Y = np.zeros(pb.n**3, dtype=np.int64)
    for z in (1 << 42, -(1 << 42)):
        Z = np.zeros(m, dtype=np.int64)
        Z[0] = z
        assert solver_bound(pb, Y, 42, Z) == C.lagrangian_bound(pb.points, C.Certificate(1 << 42, [], [], [(*row, z)], 0, 0))
        Z[0] = z + (1 if z > 0 else -1)
        with pytest.raises(ValueError, match="dual too large"):
            solver_bound(pb, Y, 42, Z)
    with pytest.raises(ValueError, match=f"cells must be an integer vector of length {m}"):
        solver_bound(pb, Y, 0, np.zeros(m))
    with pytest.raises(ValueError, match=f"cells must be an integer vector of length {m}"):
        solver_bound(pb, Y, 0, np.zeros(m + 1, dtype=np.int64))
    assert solver_bound(pb, Y, 0) == solver_bound(pb, Y, 0, np.zeros(m, dtype=np.int64)) == 0


def test_cell_edges_are_the_polygons_edges_in_order():
    pb = prepare(solid("cube"))
    want = [(int(p[i]), int(p[(i + 1) % len(p)])) for p in pb.hull.polygons if len(p) > 3 for i in range(len(p))]
    assert M.cell_edges(pb) == want and len(want) == 24
    assert M.cell_edges(prepare(solid("octahedron"))) == []
    mixed = prepare(solid("antiprism", 8))  # two squares and eight triangles
    assert sorted(len(p) for p in mixed.hull.polygons) == [3] * 8 + [4, 4]
    want = [(int(p[i]), int(p[(i + 1) % len(p)])) for p in mixed.hull.polygons if len(p) > 3 for i in range(len(p))]
    assert M.cell_edges(mixed) == want


def test_the_solvers_certificate_lists_exactly_the_nonzero_rows():
    pb = prepare(solid("cube"))
    n = pb.n
    edges = M.cell_edges(pb)
    facet_of = [tuple(sorted(int(v) for v in p)) for p in pb.hull.polygons if len(p) > 3 for _ in range(len(p))]
    Y = np.zeros(n**3, dtype=np.int64)
    Y[(0 * n + 1) * n + 7] = 3  # an interior triangle
    Y[(1 * n + 2) * n + 4] = -5  # another
    sq = facet_of[0]
    Y[(sq[0] * n + sq[1]) * n + sq[2]] = 99  # a triangle of a square facet: ignored, so not listed
    Z = np.zeros(len(edges), dtype=np.int64)
    Z[[1, 6, 23]] = (7, -2, 4)
    bits = 3
    bound = solver_bound(pb, Y, bits, Z)
    obj = C.to_json(certificate_of(pb, Y, bits, bound, Z))
    assert obj["denominator"] == 8 and obj["volume_dual"] == 0 and obj["format"] == C.FORMAT
    assert obj["triangles"] == [[0, 1, 7], [1, 2, 4]] and obj["triangle_duals"] == [3, -5]
    assert obj["cell_rows"] == [{"facet": list(facet_of[i]), "edge": sorted(edges[i]), "dual": int(Z[i])}
                                for i in (1, 6, 23)]
    assert Fraction(obj["bound"]) == bound and obj["lower_bound"] == math.ceil(bound)
    c = C.check(pb.points, obj)
    assert c.ok and c.bound == bound, c.reason
    # Without cell duals (None) no cell row is listed.
    assert certificate_of(pb, Y, bits, solver_bound(pb, Y, bits), None).cell_rows == []


def test_the_solvers_certificate_of_a_simplicial_hull(octa):
    pb, obj, facets = octa
    sides = [_side(pb, f) for f in facets]
    got = C.to_json(certificate_of(pb, _dense(pb, facets, [s << 6 for s in sides]), 6, Fraction(4)))
    order = sorted(range(4), key=lambda i: facets[i])
    assert got == dict(obj, denominator=64, triangles=[list(facets[i]) for i in order],
                       triangle_duals=[sides[i] << 6 for i in order])


def _reduced_costs(pb, Y, bits) -> np.ndarray:
    """D = 2**bits * d_s of every 4-subset in lexicographic order (int64 max for coplanar ones), by brute force."""
    n = pb.n
    out = []
    for s in itertools.combinations(range(n), 4):
        if orient3d_signs(pb.points, np.array([s]))[0] == 0:
            out.append(np.iinfo(np.int64).max)
            continue
        D = 1 << bits
        for t in itertools.combinations(s, 3):
            (apex,) = set(s) - set(t)
            D -= int(orient3d_signs(pb.points, np.array([[*t, apex]]))[0]) * int(Y[(t[0] * n + t[1]) * n + t[2]])
        out.append(D)
    return np.array(out, dtype=np.int64)


@pytest.mark.parametrize("points", [sphere(9, 2), solid("octahedron")], ids=["sphere", "octahedron"])
def test_the_pricing_scan_against_brute_force_reduced_costs(points):
    pb = prepare(points)
    S = R.space(pb)
    rng = np.random.default_rng(4)
    bits = 10
    Y = rng.integers(-3 << bits, 3 << bits, size=pb.n**3, dtype=np.int64)
    D = _reduced_costs(pb, Y, bits)
    valid = D != np.iinfo(np.int64).max
    assert valid.sum() == S.valid and S.N == len(D)
    neg, cand, sel = R.scan(S, Y, bits)
    assert neg == int(D[valid & (D < 0)].sum()) and neg < 0 and len(cand) == 0 and len(sel) == 0
    present = rng.random(len(D)) < 0.3
    tol = 1 << (bits - 2)
    for k in (1, 7, 40):
        neg2, cand, sel = R.scan(S, Y, bits, present=present, k_best=k, tol=tol, threshold=-tol)
        assert neg2 == neg
        eligible = np.flatnonzero(valid & ~present & (D < -tol))
        assert len(cand) == min(k, len(eligible)) and np.all(np.diff(cand) > 0)
        assert set(cand.tolist()) <= set(eligible.tolist())
        assert sorted(D[cand].tolist()) == sorted(D[eligible].tolist())[:len(cand)]
        assert sel.tolist() == np.flatnonzero(valid & (D <= -tol)).tolist()
    # Every column below a huge threshold: all non-degenerate ones, never a coplanar 4-subset.
    _, _, sel = R.scan(S, Y, bits, threshold=np.iinfo(np.int64).max - 1)
    assert sel.tolist() == np.flatnonzero(valid).tolist()
    # The bound from the scan is the brute-force one.
    hull = [tuple(sorted(map(int, p))) for p in pb.hull.polygons]
    rhs = sum(_side(pb, f) * int(Y[(f[0] * pb.n + f[1]) * pb.n + f[2]]) for f in hull)
    assert solver_bound(pb, Y, bits) == Fraction(rhs + int(D[valid & (D < 0)].sum()), 1 << bits)


def test_the_scan_on_a_small_integer_dual():
    """Denominator 1 and duals in {-1, 0, 1}: reduced costs of exactly 0 and -1 abound, so every
    strict / non-strict cut of the scan (negative total, candidates, threshold) is tested at its edge."""
    pb = prepare(sphere(9, 2))
    S = R.space(pb)
    Y = np.random.default_rng(8).integers(-1, 2, size=pb.n**3, dtype=np.int64)
    D = _reduced_costs(pb, Y, 0)
    valid = D != np.iinfo(np.int64).max
    assert {0, -1} <= set(D[valid].tolist())
    neg, cand, sel = R.scan(S, Y, 0, k_best=S.N)  # default tol 0, nothing present: every column with D < 0
    assert neg == int(D[valid & (D < 0)].sum())
    assert cand.tolist() == np.flatnonzero(valid & (D < 0)).tolist() and len(sel) == 0
    present = np.zeros(S.N, dtype=bool)
    present[::3] = True
    eligible = np.flatnonzero(valid & ~present & (D < -1))
    _, cand, _ = R.scan(S, Y, 0, present=present, k_best=len(eligible), tol=1)  # exactly as many as there are
    assert cand.tolist() == eligible.tolist()
    for threshold in (-1, 0):
        _, _, sel = R.scan(S, Y, 0, threshold=threshold)
        assert sel.tolist() == np.flatnonzero(valid & (D <= threshold)).tolist()


def test_bound_numerator_without_cell_duals():
    pb = prepare(solid("cube"))
    S = R.space(pb)
    Y = np.random.default_rng(2).integers(-4, 5, size=pb.n**3, dtype=np.int64)
    Ye = R.effective(S, Y, np.zeros(S.n_cells, dtype=np.int64))
    neg, _, _ = R.scan(S, Ye, 2)
    assert R.bound_numerator(S, Ye, 2, neg, None) == R.bound_numerator(S, Ye, 2, neg, np.zeros(S.n_cells, dtype=np.int64))
    assert R.bound_numerator(S, Ye, 2, neg, np.ones(S.n_cells, dtype=np.int64)) == R.bound_numerator(S, Ye, 2, neg) + S.n_cells


def test_the_solvers_certificates_are_frozen_values(octa):
    pb, _, facets = octa
    cert = certificate_of(pb, _dense(pb, facets, [1] * 4), 0, Fraction(0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        cert.denominator = 2
    assert cert == dataclasses.replace(cert) and cert != dataclasses.replace(cert, bound=Fraction(1))


def test_more_points_than_the_solver_supports_are_refused(monkeypatch):
    from mintet.errors import InputError

    pb = prepare(sphere(12, 1))
    monkeypatch.setattr(M, "MAX_POINTS", 11)
    for call in (lambda: M.cell_edges(pb), lambda: solver_bound(pb, np.zeros(12**3, dtype=np.int64), 0),
                 lambda: solve_exact(pb)):
        with pytest.raises(InputError, match="^exact: at most 11 points are supported \\(C\\(n, 4\\) columns\\), got 12$"):
            call()


def test_facet_duals_on_72_points_where_the_side_counts_are_flushed_in_parts():
    """n = 72: 4 C(72, 4) > 4,000,000 side-count entries, so the checker adds them up in two flushes
    (last here: it is the slowest test, about a second)."""
    pb = prepare(sphere(72, 1))
    facets = _independent_facets(pb)
    assert len(facets) > 40
    cert = C.Certificate(1, facets, [_side(pb, f) for f in facets], [], Fraction(len(facets)), len(facets))
    c = C.check(pb.points, C.to_json(cert))
    assert c.ok and c.bound == len(facets), c.reason


def test_the_filters_underflow_guard_at_tiny_coordinates():
    """At coordinates near 1e-105 the products of three differences are subnormal and the stage-A
    bound no longer holds: a filter without its underflow guard (perm > 1e-280) gets about one sign
    in seven wrong here.  The checker, the Python engine and the compiled filter must all decide
    these exactly (the compiled filter by declining: 0)."""
    from mintet import _core
    from mintet.predicates import orient3d_signs

    rng = np.random.default_rng(7)
    m = 600
    p, q, r = (rng.uniform(-1, 1, (m, 3)) * 1e-105 for _ in range(3))
    u, v = rng.uniform(-1, 2, (2, m, 1))
    P = np.stack([p, q, r, p + u * (q - p) + v * (r - p)], axis=1).reshape(-1, 3)
    quads = np.arange(4 * m).reshape(m, 4)
    want = np.array([_exact_sign(P, row) for row in quads])
    assert set(want.tolist()) == {-1, 1}
    assert np.array_equal(C._signs(P, C._exact_ints(P), quads), want)
    assert np.array_equal(orient3d_signs(P, quads), want)
    fast = np.array([_core.orient_filtered(*P[row]) for row in quads])
    assert np.all((fast == 0) | (fast == want))
    assert np.array_equal([_core.orient_exact(*P[row]) for row in quads], want)
