"""The independent certificate check: it agrees with the solver, and every kind of tampering fails it.

:mod:`mintet.certificate` and :mod:`mintet.exact` compute the Lagrangian
bound with separate code (signs, hull facets, scans); equal exact bounds on
many duals are a check of both.

Every check pinned by its reason, on hand-made certificates: tests/test_certificate_reasons.py.
"""

from __future__ import annotations

import copy
import itertools
import json
from fractions import Fraction

import numpy as np
import pytest
from click.testing import CliRunner

from mintet import certificate as C
from mintet.exact import pricing, solve_exact
from mintet.initializers import pulling
from mintet.points import sphere, write_points
from mintet.predicates import orient3d_signs
from mintet.problem import prepare
from mintet.solids import solid

from certificate_cases import solver_bound


def _solved(points):
    pb = prepare(points)
    r = solve_exact(pb)
    assert r.status == "certified" and isinstance(r.certificate, C.Certificate), r.summary()
    return pb, r, C.to_json(r.certificate)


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


@pytest.mark.parametrize("axes", [(0, 0, 0), (-30, 0, 30), (30, -30, 0), (0, 30, -30)])
def test_the_checkers_signs_are_exact_a_few_ulps_off_a_plane_and_at_any_scale(axes):
    """Points a few ulps off a triangle's plane, the axes scaled by different powers of two (every sign
    kept, the rounding errors made to differ by 2^60: an error bound from the wrong products fails),
    and the whole set at 2^1000 (products overflow: the exact integers decide)."""
    from cases import frac_orient, nearly_coplanar_cases

    P = np.ldexp(np.array([p for case in nearly_coplanar_cases(4242, 120) for p in case]), np.array(axes))
    q = np.arange(len(P)).reshape(-1, 4)
    want = np.array([frac_orient(*P[r]) for r in q])
    assert np.array_equal(C._signs(P, C._exact_ints(P), q), want)
    big = np.ldexp(P, 1000 - max(axes))
    assert np.array_equal(C._signs(big, C._exact_ints(big), q), want)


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
