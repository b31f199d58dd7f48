"""The exact solver: known minima, an independent brute force, sound certificates, honest statuses.

The brute force below shares nothing with :mod:`mintet.exact` but the sign
cache: it enumerates every tetrahedralization by exact recursive search, so an
answer of the integer program is checked against the true minimum.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from click.testing import CliRunner

from mintet.errors import InputError
from mintet import certificate as C
from mintet.exact import STATUSES, solve_exact
from mintet.exact import lp as LP
from mintet.exact import model as M
from mintet.exact import pricing
from mintet.exact import solve as SOLVE
from mintet.initializers import pulling
from mintet.points import bi_umbrella, sphere, stacked, write_points
from mintet.problem import prepare
from mintet.solids import solid
from mintet.reference.verify import verify

from cases import facet_codes
from certificate_cases import solver_bound

PROVEN = STATUSES[:2]  # ("certified", "optimal")


# ---------------------------------------------------------------------------
# the test-only brute force
# ---------------------------------------------------------------------------


def proves(pb, cert, tets) -> bool:
    """Does the certificate prove that tets is a minimum tetrahedralization (checked independently)?"""
    tets = np.asarray(tets)
    if not verify(pb, tets):
        return False
    c = C.check(pb.points, cert, len(tets))
    return c.ok and c.lower_bound == len(tets)


def dense(pb, cert):
    """(Y over triangle codes, Z per cell edge, bits) of a solver certificate (denominator 2**bits)."""
    n = pb.n
    Y = np.zeros(n**3, dtype=np.int64)
    for (a, b, c), y in zip(cert.triangles, cert.triangle_duals):
        Y[(a * n + b) * n + c] = y
    edges = M.cell_edges(pb)
    where = {(min(e), max(e)): i for i, e in enumerate(edges)}
    Z = np.zeros(len(edges), dtype=np.int64)
    for _, e, z in cert.cell_rows:
        Z[where[e]] = z
    return Y, Z, cert.denominator.bit_length() - 1


def _faces(t):
    a, b, c, d = t
    return (((a, b, c), d), ((a, b, d), c), ((a, c, d), b), ((b, c, d), a))


def enumerate_tetrahedralizations(problem, prune: bool = False, facets=None):
    """(minimum size, one minimum tet list, number of tetrahedralizations found).

    Exact recursive search for points in convex general position: take the
    smallest open face -- a hull facet not yet covered, or an interior face
    with a tet on one side only -- and branch over every apex on its open
    side whose tet closes it without overlapping a chosen tet (an edge of one
    crossing a triangle of the other) and without covering a face twice from
    one side.  Every tetrahedralization is reached exactly once (the tet on
    the open side of the smallest open face is determined by it), so without
    ``prune`` the count is the number of all tetrahedralizations.  With
    ``prune`` branches that cannot beat the best found are cut (still exact).
    ``facets`` fixes the boundary triangles (default: the hull's facets); a
    polygonal hull's other triangles are never covered.
    """
    n = problem.n
    sc = problem.signs
    hull = facet_codes(problem.hull)

    def code(a, b, c):
        return (a * n + b) * n + c

    def overlap(s, r):
        for x, y in ((s, r), (r, s)):
            for (p, q, w), _ in _faces(y):
                for u, v in itertools.combinations(x, 2):
                    if sc.crosses(p, q, w, u, v):
                        return True
        return False

    open_ = {}
    for f in (problem.hull.facets if facets is None else facets).tolist():
        a, b, c = sorted(f)
        p = next(v for v in range(n) if v not in (a, b, c) and sc.orient(a, b, c, v) != 0)
        open_[code(a, b, c)] = ((a, b, c), sc.orient(a, b, c, p))  # the side a tet must lie on
    closed: set[int] = set()
    tets: list[tuple] = []
    best = [10**9, None]
    count = [0]

    def rec():
        if not open_:
            count[0] += 1
            assert verify(problem, tets), "the brute force built an invalid tetrahedralization"
            if len(tets) < best[0]:
                best[0], best[1] = len(tets), list(tets)
            return
        if prune and len(tets) + 1 >= best[0]:
            return
        (a, b, c), side = open_[min(open_)]
        for p in range(n):
            if p in (a, b, c) or sc.orient(a, b, c, p) != side:
                continue
            t = tuple(sorted((a, b, c, p)))
            changes = []
            for (x, y, z), apex in _faces(t):
                f = code(x, y, z)
                s = sc.orient(x, y, z, apex)
                if f in closed or (f in open_ and open_[f][1] != s) or (f in hull and f not in open_):
                    break
                changes.append((f, None if f in open_ else ((x, y, z), -s)))
            else:
                if any(overlap(t, r) for r in tets):
                    continue
                undo = []
                for f, opened in changes:
                    if opened is None:
                        undo.append((f, open_.pop(f)))
                        closed.add(f)
                    else:
                        open_[f] = opened
                        undo.append((f, None))
                tets.append(t)
                rec()
                tets.pop()
                for f, old in undo:
                    if old is None:
                        del open_[f]
                    else:
                        closed.discard(f)
                        open_[f] = old

    rec()
    return best[0], best[1], count[0]


def brute_force_minimum(problem) -> int:
    """The minimum over every triangulation of the polygonal hull facets (each searched as above)."""
    if not problem.hull.degenerate:
        return enumerate_tetrahedralizations(problem, prune=True)[0]
    return min(enumerate_tetrahedralizations(problem, prune=True, facets=np.array(F))[0]
               for F in _boundary_triangulations(problem))


def _polygon_triangulations(p):
    """Every triangulation of the convex polygon p (a vertex tuple) as a list of triangles."""
    if len(p) == 3:
        return [[tuple(p)]]
    out = []
    a, b = p[0], p[-1]  # the triangle on the edge (a, b) has some apex p[i]
    for i in range(1, len(p) - 1):
        for left in _polygon_triangulations(p[: i + 1]) if i >= 2 else [[]]:
            for right in _polygon_triangulations(p[i:]) if len(p) - i >= 3 else [[]]:
                out.append([(a, p[i], b)] + left + right)
    return out


def _boundary_triangulations(problem):
    for choice in itertools.product(*(_polygon_triangulations(tuple(p)) for p in problem.hull.polygons)):
        yield [t for tris in choice for t in tris]


def test_the_brute_force_finds_known_minima_and_counts():
    # A stacked polytope: n - 3; a bi-umbrella with k rim points: k.
    assert brute_force_minimum(prepare(stacked(8, 1))) == 5
    assert brute_force_minimum(prepare(bi_umbrella(5, 1))) == 5
    # The triangular bipyramid (n = 5) has exactly two tetrahedralizations: 2 or 3 tets.
    pb = prepare(bi_umbrella(3, 0))
    best, T, count = enumerate_tetrahedralizations(pb)
    assert (best, count) == (2, 2) and verify(pb, T)
    # Full enumeration agrees with the pruned search.
    pb = prepare(sphere(7, 3))
    assert enumerate_tetrahedralizations(pb)[0] == brute_force_minimum(pb)


# ---------------------------------------------------------------------------
# known minima
# ---------------------------------------------------------------------------


def _check(problem, r):
    assert r.status in PROVEN, r.summary()
    assert verify(problem, r.tets)
    assert r.tetrahedra == len(r.tets) == r.lower_bound
    assert r.internal_edges == r.tetrahedra - problem.n + 3


@pytest.mark.parametrize("n", [8, 12, 20])
def test_stacked_polytopes_need_n_minus_3(n):
    pb = prepare(stacked(n, n))
    r = solve_exact(pb)
    _check(pb, r)
    assert r.tetrahedra == n - 3


@pytest.mark.parametrize("k", [4, 5, 6, 7, 8])
def test_bi_umbrellas_need_k(k):
    pb = prepare(bi_umbrella(k, k))
    r = solve_exact(pb)
    _check(pb, r)
    assert r.tetrahedra == k and r.internal_edges == 1


@pytest.mark.parametrize("n,seed", [(6, 0), (6, 1), (7, 0), (7, 1), (7, 2), (8, 0), (8, 1), (8, 2), (9, 0), (9, 1), (9, 2), (9, 3)])
def test_small_sphere_sets_match_the_brute_force(n, seed):
    pb = prepare(sphere(n, seed))
    r = solve_exact(pb)
    _check(pb, r)
    assert r.tetrahedra == brute_force_minimum(pb)


@pytest.mark.parametrize("points", [sphere(14, 3), solid("rhombic-dodecahedron"), solid("prism", 12)],
                         ids=["sphere", "rhombic-dodecahedron", "hexagonal-prism"])
def test_column_generation_agrees_with_the_full_master(points):
    pb = prepare(points)
    full = solve_exact(pb, columns="full")
    cg = solve_exact(pb, columns="cg")
    _check(pb, full)
    _check(pb, cg)
    assert cg.tetrahedra == full.tetrahedra


def test_a_warm_started_master_reaches_the_cold_optimum():
    """PDLP from a start (the master's own solution, placed by column and row id) solves the same LP."""
    pb = prepare(sphere(16, 2))
    Mo = M.model(pb)
    g = Mo.all_columns()
    g = g[Mo.signs(g) != 0]
    gk, cold = LP.solve_master(Mo, g, None)
    # A start over other ids: every other column and row of the solution, plus ids the master lacks.
    start = LP.Start(np.append(gk[::2], Mo.N + 5), np.append(cold.x[::2], 1.0),
                     np.append(cold.rows[::2], 10**9), np.append(cold.y[::2], 3.0))
    _, warm = LP.solve_master(Mo, g, None, start=start)
    assert warm.status == cold.status == "optimal"
    assert abs(warm.objective - cold.objective) < 1e-2
    placed = LP._placed(np.array([1, 4, 7, 9]), np.array([4, 9, 11]), np.array([0.5, 2.0, 3.0]))
    assert placed.tolist() == [0.0, 0.5, 0.0, 2.0]


def test_a_capped_master_stops_at_its_cap_and_its_dual_still_bounds(monkeypatch, capsys):
    """PDLP capped at k iterations: status "iteration limit", at most k iterations, and a dual of the whole
    master whose exact bound is below the optimum; column generation with every early master capped
    hard still certifies the same optimum (the cap only changes which dual a round starts from)."""
    pb = prepare(sphere(16, 2))
    Mo = M.model(pb)
    g = Mo.all_columns()
    g = g[Mo.signs(g) != 0]
    _, full = LP.solve_master(Mo, g, None)
    _, capped = LP.solve_master(Mo, g, None, iterations=3)
    assert full.status == "optimal" and capped.status == "iteration limit"
    assert 0 < capped.iterations <= 3 < full.iterations and capped.y is not None
    bound = pricing.price(Mo, pricing.round_dual(LP.dual_of(Mo, capped))).bound
    assert bound <= full.objective + 1e-6
    pb = prepare(sphere(18, 5))
    plain = solve_exact(pb, columns="cg")
    monkeypatch.setattr(SOLVE, "_EARLY_ITERATIONS", 2)
    capsys.readouterr()
    hard = solve_exact(pb, columns="cg", verbose=True)
    assert "(iteration limit)" in capsys.readouterr().out  # the early masters were capped
    _check(pb, hard)
    assert hard.status == plain.status == "certified" and hard.tetrahedra == plain.tetrahedra


@pytest.mark.parametrize("old", [dict(warm=False), dict(reduce=False)], ids=["cold-masters", "whole-masters"])
def test_the_old_column_generation_paths_agree(old):
    pb = prepare(sphere(18, 5))
    new = solve_exact(pb, columns="cg")
    was = solve_exact(pb, columns="cg", **old)
    _check(pb, new)
    _check(pb, was)
    assert new.tetrahedra == was.tetrahedra and new.status == was.status == "certified"


def test_implied_zero_follows_one_sided_rows_to_the_end():
    # Rows: r0 = x0 + x1 (rhs 0) is one-sided at once; then r1 = x1 - x2 (rhs 0) is one-sided in pass 1;
    # r2 = x2 + x3 = 1 keeps x3 (a row with a right-hand side is never one-sided).
    indptr = np.array([0, 1, 3, 5, 6])
    indices = np.array([0, 0, 1, 1, 2, 2])
    data = np.array([1.0, 1.0, 1.0, -1.0, 1.0, 1.0])
    rhs = np.array([0.0, 0.0, 1.0])
    cpass, rpass = LP.implied_zero(indptr, indices, data, rhs)
    assert cpass.tolist() == [0, 0, 1, -1] and rpass.tolist() == [0, 1, -1]
    y = LP._dual_postsolve(indptr, indices, data, np.array([5.0, -5.0, 0.25]), cpass, rpass)
    A = np.zeros((3, 4))
    A[indices, np.repeat(np.arange(4), np.diff(indptr))] = data
    d = 1 - A.T @ y
    assert np.all(d[:3] >= -1e-12) and y[2] == 0.25  # the kept row's dual is not touched
    # A zero entry (a coplanar 4-subset's) is on no side: r1 stays one-sided, and the zero column stays.
    cpass, rpass = LP.implied_zero(np.append(indptr, 7), np.append(indices, 1), np.append(data, 0.0), rhs)
    assert cpass.tolist() == [0, 0, 1, -1, -1] and rpass.tolist() == [0, 1, -1]


def test_the_reduced_master_is_the_whole_master():
    """PDLP on the master without its implied-zero columns: the same optimum, and the dual, completed on the
    one-sided rows, prices every removed column >= 0 (a dual of the whole master)."""
    pb = prepare(sphere(16, 2))
    Mo = M.model(pb)
    g = Mo.all_columns()
    g = g[Mo.signs(g) != 0]
    g = np.union1d(g[np.random.default_rng(1).random(len(g)) < 0.3], Mo.rich_columns(3))
    g = np.union1d(g, Mo.quad_rank(np.sort(pulling(pb, 0).tet_array(), axis=1)))
    gg, indptr, indices, data, rhs, rows = LP.build(Mo, g)
    cpass, rpass = LP.implied_zero(indptr, indices, data, rhs)
    dead = cpass >= 0
    assert 0 < dead.sum() < len(g)
    _, whole = LP.solve_master(Mo, g, None, reduce=False)
    _, red = LP.solve_master(Mo, g, None, reduce=True)
    assert whole.status == red.status == "optimal"
    assert abs(whole.objective - red.objective) < 1e-2
    assert np.all(red.x[dead] == 0) and np.all(whole.x[dead] < 1e-3)
    assert np.array_equal(red.rows, rows)
    A = np.zeros((len(rows), len(g)))
    A[indices, np.repeat(np.arange(len(g)), np.diff(indptr))] = data
    d = 1 - A.T @ red.y
    assert d[dead].min() >= -1e-9


@pytest.mark.parametrize("points", [sphere(12, 4), solid("cuboctahedron")], ids=["sphere", "cuboctahedron"])
def test_the_public_linprog_fallback_gives_the_same_answer(monkeypatch, points):
    pb = prepare(points)
    want = solve_exact(pb).tetrahedra
    monkeypatch.setattr(LP, "_highs_pdlp", lambda *a, **k: None)  # as if highspy were missing
    r = solve_exact(pb)
    _check(pb, r)
    assert r.tetrahedra == want


def test_a_seed_is_used_and_a_bad_seed_is_refused(monkeypatch):
    pb = prepare(sphere(12, 1))
    pulls = sorted((pulling(pb, v) for v in range(pb.n)), key=lambda T: T.tetrahedra)
    T, worst = pulls[0], pulls[-1]
    assert T.tetrahedra < worst.tetrahedra
    # The seed joins the default incumbents: better than them, it is the incumbent.
    monkeypatch.setattr(SOLVE, "best_seed", lambda problem, *a, **k: (worst.tet_array(), sorted(map(tuple, worst.tet_array().tolist()))))
    r = solve_exact(pb, seed_tets=T.tet_array())
    _check(pb, r)
    assert r.seed_tetrahedra == T.tetrahedra
    monkeypatch.undo()
    with pytest.raises(InputError, match="seed_tets"):
        solve_exact(pb, seed_tets=T.tet_array()[1:])


# ---------------------------------------------------------------------------
# certificates
# ---------------------------------------------------------------------------


def test_certificates_are_exact_and_tampering_is_caught():
    pb = prepare(sphere(12, 2))
    r = solve_exact(pb)
    cert = r.certificate
    assert r.status == "certified" and isinstance(cert, C.Certificate)
    assert isinstance(cert.bound, Fraction) and cert.bound > r.tetrahedra - 1
    assert proves(pb, cert, r.tets)
    Y, Z, bits = dense(pb, cert)
    assert solver_bound(pb, Y, bits) == cert.bound == C.lagrangian_bound(pb.points, cert)
    # A claimed bound the dual does not give.
    assert not proves(pb, replace(cert, bound=cert.bound + Fraction(1, 2)), r.tets)
    # A perturbed dual claiming the old bound.
    duals = list(cert.triangle_duals)
    for i in range(0, len(duals), 7):
        duals[i] += 1 << max(bits - 2, 0)
    assert not proves(pb, replace(cert, triangle_duals=duals), r.tets)
    # ... whose honest bound is still sound (any dual gives a valid bound).
    assert C.lagrangian_bound(pb.points, replace(cert, triangle_duals=duals)) <= r.tetrahedra
    # A genuine certificate does not vouch for a worse tetrahedralization.
    worse = max((pulling(pb, v) for v in range(pb.n)), key=lambda T: T.tetrahedra)
    assert worse.tetrahedra > r.tetrahedra
    assert not proves(pb, cert, worse.tet_array())
    # Nor for tets that are not a tetrahedralization.
    assert not proves(pb, cert, r.tets[1:])


def test_random_duals_never_bound_above_the_optimum():
    pb = prepare(sphere(9, 4))
    opt = brute_force_minimum(pb)
    rng = np.random.default_rng(0)
    n = pb.n
    for scale in (0.1, 0.5, 1.0, 3.0):
        y = rng.normal(size=n**3) * scale
        bits = 20
        Y = np.rint(y * (1 << bits)).astype(np.int64)
        assert solver_bound(pb, Y, bits) <= opt
    # The LP-optimal dual itself, pushed by a multiple, stays sound.
    cert = solve_exact(pb).certificate
    if cert is not None:
        for k in (2, 3):
            assert C.lagrangian_bound(pb.points, replace(cert, triangle_duals=[k * y for y in cert.triangle_duals])) <= opt
    with pytest.raises(ValueError):
        solver_bound(pb, np.full(n**3, 1 << 50, dtype=np.int64), 10)


# ---------------------------------------------------------------------------
# honesty under a time limit, degenerate and unsupported input
# ---------------------------------------------------------------------------


def test_time_limited_runs_never_claim_too_much():
    pb = prepare(sphere(30, 5))
    full = solve_exact(pb, time_limit=None)
    assert full.status in PROVEN and verify(pb, full.tets)
    opt = full.tetrahedra
    for limit in (0.0, 0.05, 0.5):
        r = solve_exact(pb, time_limit=limit)
        assert verify(pb, r.tets)
        assert r.lower_bound <= opt <= r.tetrahedra
        assert r.exact_lower_bound <= opt
        if r.status in PROVEN:
            assert r.tetrahedra == opt
        else:
            assert r.status == "time limit"
    assert solve_exact(pb, time_limit=0.0).status == "time limit"


def test_interior_coplanar_points_are_handled():
    # The octahedron's four equatorial points are coplanar through the interior:
    # 4-subsets of them are no columns, and every triangle keeps its equation.
    pb = prepare(np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float))
    r = solve_exact(pb)
    _check(pb, r)
    assert r.tetrahedra == 4  # not stacked (every vertex has degree 4), so more than n - 3 = 3
    assert r.total_columns == 15 - 3  # three coplanar quadruples (the three squares)


# Solids with polygonal facets: (name, size) -> minimum number of tetrahedra.  The
# first five are the literature's (cube 5, octahedron 4, triangular prism 3,
# pentagonal prism 8, cuboctahedron 13); the brute force below confirms the small
# ones (and the square prism and 8-point antiprism).  The rest are this solver's
# certified values, which the GA also reaches (test_degenerate, results/polytopes):
# a regression guard rather than an independent check.
SOLID_MINIMA = {
    ("cube", None): 5, ("octahedron", None): 4, ("prism", 6): 3, ("prism", 10): 8, ("cuboctahedron", None): 13,
    ("prism", 8): 5, ("prism", 12): 10, ("antiprism", 8): 7, ("antiprism", 12): 13,
    ("truncated-tetrahedron", None): 10, ("rhombic-dodecahedron", None): 12,
}


@pytest.mark.parametrize("name,size", list(SOLID_MINIMA))
def test_solids_with_polygonal_facets_are_solved_exactly(name, size):
    pb = prepare(solid(name, size))
    r = solve_exact(pb)
    _check(pb, r)
    assert r.tetrahedra == SOLID_MINIMA[name, size]
    if r.certificate is not None:  # (None when Euler alone certifies: no internal edge)
        assert proves(pb, r.certificate, r.tets)
        assert bool(r.certificate.cell_rows) == pb.hull.degenerate


@pytest.mark.parametrize("name,size", [("cube", None), ("octahedron", None), ("prism", 6), ("prism", 8),
                                       ("antiprism", 8), ("prism", 10)])
def test_solids_match_the_brute_force_over_every_facet_triangulation(name, size):
    pb = prepare(solid(name, size))
    assert brute_force_minimum(pb) == SOLID_MINIMA[name, size] == solve_exact(pb).tetrahedra


def test_the_brute_force_enumerates_facet_triangulations():
    assert [len(_polygon_triangulations(tuple(range(k)))) for k in range(3, 9)] == [1, 2, 5, 14, 42, 132]  # Catalan
    pb = prepare(solid("cube"))
    assert len(list(_boundary_triangulations(pb))) == 2**6


def test_cell_row_certificates_are_exact_and_tampering_is_caught():
    pb = prepare(solid("cuboctahedron"))
    r = solve_exact(pb)
    cert = r.certificate
    assert r.status == "certified" and cert is not None and cert.cell_rows
    edges = M.cell_edges(pb)
    assert len(edges) == 6 * 4  # six square facets
    assert proves(pb, cert, r.tets)
    Y, Z, bits = dense(pb, cert)
    assert solver_bound(pb, Y, bits, Z) == cert.bound
    # The polygon triangles' own entries are ignored by the solver's scan: the cell duals stand for them
    # (the certificate has no such rows: the checker refuses them).
    n = pb.n
    for p in pb.hull.polygons:
        if len(p) == 4:
            a, b, c = sorted(p[:3])
            Y[(a * n + b) * n + c] += 12345
    assert solver_bound(pb, Y, bits, Z) == cert.bound
    # Cell duals do matter: pushed up, the bound they claim is no longer theirs, and stays sound.
    up = replace(cert, cell_rows=[(F, e, z + (1 << max(bits - 1, 0))) for F, e, z in cert.cell_rows])
    assert not proves(pb, up, r.tets)
    assert C.lagrangian_bound(pb.points, up) <= r.tetrahedra
    with pytest.raises(ValueError):
        solver_bound(pb, Y, bits, Z[:-1])


def test_random_duals_never_bound_above_a_solids_optimum():
    pb = prepare(solid("prism", 10))
    opt = SOLID_MINIMA["prism", 10]
    rng = np.random.default_rng(1)
    m = len(M.cell_edges(pb))
    for scale in (0.1, 0.5, 1.0, 3.0):
        bits = 20
        Y = np.rint(rng.normal(size=pb.n**3) * scale * (1 << bits)).astype(np.int64)
        Z = np.rint(rng.normal(size=m) * scale * (1 << bits)).astype(np.int64)
        assert solver_bound(pb, Y, bits, Z) <= opt
    cert = solve_exact(pb).certificate
    for k in (2, 3):
        big = replace(cert, triangle_duals=[k * y for y in cert.triangle_duals],
                      cell_rows=[(F, e, k * z) for F, e, z in cert.cell_rows])
        assert C.lagrangian_bound(pb.points, big) <= opt


def test_polygonal_solids_under_a_time_limit_stay_honest():
    pb = prepare(solid("cuboctahedron"))
    r = solve_exact(pb, time_limit=0.0)
    assert r.status == "time limit" and verify(pb, r.tets)
    assert r.lower_bound <= 13 <= r.tetrahedra


def test_bad_options_are_input_errors():
    with pytest.raises(InputError):
        solve_exact(sphere(8, 0), time_limit=-1)
    with pytest.raises(InputError):
        solve_exact(sphere(8, 0), columns="some")


# ---------------------------------------------------------------------------
# the command
# ---------------------------------------------------------------------------


def test_the_exact_command(tmp_path):
    from mintet.cli.main import cli

    pts = tmp_path / "p.csv"
    out = tmp_path / "r.json"
    write_points(pts, sphere(11, 1))
    res = CliRunner().invoke(cli, ["exact", str(pts), "--time-limit", "30", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "exact: " in res.output and "lower_bound=" in res.output
    data = json.loads(out.read_text())
    assert data["method"] == "exact" and data["status"] in PROVEN
    assert data["tetrahedra"] == len(data["tets"]) == data["lower_bound"]
    pb = prepare(np.array(data["points"]))
    assert verify(pb, data["tets"])
    res = CliRunner().invoke(cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 0, res.output


def test_bad_input_to_exact_and_solve_bound_is_one_line(tmp_path, capsys):
    from mintet.cli.main import main

    pts = tmp_path / "p.csv"
    write_points(pts, sphere(45, 1))
    for args, want in ((["exact", str(pts), "--time-limit", "-1"], "--time-limit"),
                       (["exact", str(tmp_path / "none.csv")], "cannot read points"),
                       (["solve", str(pts), "--bound"], "--bound needs a time budget")):
        with pytest.raises(SystemExit) as exc:
            main(args)
        err = capsys.readouterr().err.strip().splitlines()
        assert exc.value.code == 2 and want in err[-1] and "Traceback" not in "".join(err)


def test_solve_leaves_the_bound_out_above_what_the_exact_model_takes(tmp_path, capfd):
    """Above MAX_POINTS the default --time run starts no bound (its child used to die with a traceback and
    the gap was printed against Euler's n - 3), and an explicit --bound is one error line."""
    from mintet.cli.main import main
    from mintet.exact import MAX_POINTS

    pts = tmp_path / "p.npy"
    write_points(pts, sphere(MAX_POINTS + 1, 2))
    main(["solve", str(pts), "--time", "1", "--prove", "no"])
    out, err = capfd.readouterr()
    assert "tetrahedra=" in out and "lower bound" not in out and "Traceback" not in err
    with pytest.raises(SystemExit) as exc:
        main(["solve", str(pts), "--time", "1", "--bound"])
    out, err = capfd.readouterr()
    assert exc.value.code == 2 and "Traceback" not in err
    assert err.strip().splitlines()[-1].endswith(f"--bound: exact: at most {MAX_POINTS} points are supported "
                                                 f"(C(n, 4) columns), got {MAX_POINTS + 1}")


def test_exact_refuses_facets_too_large_for_its_model_in_one_line(tmp_path, capfd):
    """A prism over a 65-gon: exact is one error line (it used to run far past its time limit and out of
    memory from about 100 corners on), and solve --time runs without the bound."""
    from mintet.cli.main import main
    from mintet.exact import solve_exact
    from mintet.exact.model import MAX_FACET_CORNERS
    from mintet.solids import prism

    k = MAX_FACET_CORNERS + 1
    with pytest.raises(InputError, match=f"facets of at most {MAX_FACET_CORNERS} corners .* got one of {k}$"):
        solve_exact(prism(k), time_limit=1)
    solve_exact(prism(MAX_FACET_CORNERS // 4), time_limit=1)  # a 16-gon is taken
    pts = tmp_path / "p.csv"
    write_points(pts, prism(k))
    main(["solve", str(pts), "--time", "1"])
    out, err = capfd.readouterr()
    assert "tetrahedra=" in out and "lower bound" not in out and "Traceback" not in err


def test_solve_bound_prints_the_gap_and_writes_a_checkable_certificate(tmp_path):
    from mintet.cli.main import cli

    pts, out = tmp_path / "p.csv", tmp_path / "r.json"
    write_points(pts, sphere(44, 3))
    res = CliRunner().invoke(cli, ["solve", str(pts), "--time", "6", "-o", str(out)])  # n > 40: on by default
    assert res.exit_code == 0, res.output
    line = next(x for x in res.output.splitlines() if x.startswith("lower bound "))
    data = json.loads(out.read_text())
    L, t = data["bound"]["lower_bound"], data["tetrahedra"]
    assert line.startswith(f"lower bound {L}, gap {t - L} ({100 * (t - L) / L:.2f} %)")
    assert 44 - 3 <= L <= t
    if "certificate" in data:  # a bound above Euler's came with its dual
        res = CliRunner().invoke(cli, ["verify", str(pts), str(out)])
        # The bound may reach the result's count (then verify calls it optimal) or stop below it.
        said = (f"every tetrahedralization has at least {L} tetrahedra" if L >= t
                else f"lower bound {L} tetrahedra (certificate checks")
        assert res.exit_code == 0 and "certificate checks" in res.output and said in res.output, res.output
    res = CliRunner().invoke(cli, ["solve", str(pts), "--time", "1", "--no-bound"])
    assert res.exit_code == 0 and "lower bound " not in res.output


def test_ctrl_c_on_exact_still_writes_the_best_bound(tmp_path):
    import signal
    import subprocess
    import sys

    pts, out = tmp_path / "p.csv", tmp_path / "r.json"
    # Large enough that round 1's bound is still below the incumbent (warm-started masters certify
    # n = 70 in round 2).  SIGINT as a terminal delivers it: a suite started in the background of a
    # shell (`&`) passes SIGINT on ignored, and Python then installs no KeyboardInterrupt at all.
    write_points(pts, sphere(110, 2))
    proc = subprocess.Popen([sys.executable, "-m", "mintet.cli.main", "exact", str(pts), "--time-limit", "600",
                             "--verbose", "-o", str(out)], stdout=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in proc.stdout:  # interrupt once a bound has been proven
        if "round 1:" in line:
            proc.send_signal(signal.SIGINT)
            break
    rest = proc.communicate(timeout=300)[0]
    assert proc.returncode == 0, rest
    assert "(interrupted)" in rest
    data = json.loads(out.read_text())
    assert data["interrupted"] and data["status"] == "time limit"
    res = CliRunner().invoke(__import__("mintet.cli.main", fromlist=["cli"]).cli, ["verify", str(pts), str(out)])
    assert res.exit_code == 0, res.output
    assert (f"lower bound {data['lower_bound']} tetrahedra" in res.output) == ("certificate" in data)
