"""The solver's side of the certificate: its exactness limits, the certificate it emits, the pricing scan.

``octa`` is the hand-made certificate of tests/test_certificate_reasons.py (four
alternate facets of the octahedron, bound 4), from :mod:`certificate_cases`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from fractions import Fraction

import numpy as np
import pytest

from mintet import certificate as C
from mintet.exact import model as M
from mintet.exact import solve_exact
from mintet.exact import reference as R
from mintet.initializers import pulling
from mintet.points import sphere
from mintet.predicates import orient3d_signs
from mintet.problem import prepare
from mintet.solids import solid

from certificate_cases import (certificate_of, exact_sign, facet_side, independent_facets, octahedron_certificate,
                               solver_bound)


@pytest.fixture(scope="module")
def octa():
    """(problem, the 4-facet certificate's JSON with denominator 1, the facets)."""
    return octahedron_certificate()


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
    sides = [facet_side(pb, f) for f in facets]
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
    sides = [facet_side(pb, f) for f in facets]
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
    sides = [facet_side(pb, f) for f in facets]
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
    rhs = sum(facet_side(pb, f) * int(Y[(f[0] * pb.n + f[1]) * pb.n + f[2]]) for f in hull)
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
    facets = independent_facets(pb)
    assert len(facets) > 40
    cert = C.Certificate(1, facets, [facet_side(pb, f) for f in facets], [], Fraction(len(facets)), len(facets))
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
    want = np.array([exact_sign(P, row) for row in quads])
    assert set(want.tolist()) == {-1, 1}
    assert np.array_equal(C._signs(P, C._exact_ints(P), quads), want)
    assert np.array_equal(orient3d_signs(P, quads), want)
    fast = np.array([_core.orient_filtered(*P[row]) for row in quads])
    assert np.all((fast == 0) | (fast == want))
    assert np.array_equal([_core.orient_exact(*P[row]) for row in quads], want)
