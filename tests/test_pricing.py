"""The compiled pricing scan against the numpy reference and brute force: the same signs, reduced costs,
candidates, selections and bound, exactly; the pruned scan misses nothing; threads and splits agree.

The reference (:mod:`mintet.exact.reference`) holds a table of every sign and
evaluates in numpy; the compiled scan (``mintet._core.price``) computes the
signs on the fly in C++.  Both are exact, so every comparison is equality.
"""

from __future__ import annotations

import itertools
import uuid
from fractions import Fraction

import numpy as np
import pytest

from mintet import _core
from mintet import certificate as C
from mintet.exact import model as M
from mintet.exact import pricing
from mintet.exact import reference as R
from mintet.points import sphere
from mintet.predicates import orient3d_signs
from mintet.problem import prepare
from mintet.solids import solid

OCTAHEDRON = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
CASES = {
    "sphere-9": lambda: sphere(9, 2),
    "sphere-23": lambda: sphere(23, 4),
    "sphere-40": lambda: sphere(40, 7),
    "cube": lambda: solid("cube"),  # square facets: cell rows
    "pentagonal-prism": lambda: solid("prism", 10),
    "cuboctahedron": lambda: solid("cuboctahedron"),
    "octahedron-coplanar": lambda: OCTAHEDRON,  # three coplanar quadruples through the interior
}


def _dense_random(pb, rng, bits: int, density: float, scale: int) -> tuple[np.ndarray, np.ndarray]:
    """A random dual: dense by triangle code (the reference's form) and by triangle rank (the compiled form)."""
    S = R.space(pb)
    Yt = np.where(rng.random(len(S.tcode)) < density, rng.integers(-scale, scale + 1, len(S.tcode)), 0)
    Yt = (Yt * (1 << bits) // 4).astype(np.int64)
    Y = np.zeros(pb.n**3, dtype=np.int64)
    Y[S.tcode] = Yt
    return Y, Yt


def _compiled(pb, Yt, bits, **kw):
    rows = np.flatnonzero(Yt)
    r = _core.price(pb.points, rows, np.ascontiguousarray(Yt[rows]), 1 << bits,
                    present=kw.pop("present", np.zeros(0, dtype=np.int64)), **kw)
    return (int(r["neg_hi"]) << 64) + int(r["neg_lo"]), r


def _reference_costs(S, Y, bits) -> np.ndarray:
    """D of every column from the reference's sign table (int64 max where coplanar)."""
    n = S.n
    Q = S.quads(np.arange(S.N))
    a, b, c, d = Q.T
    v = Y[(a * n + b) * n + c] - Y[(a * n + b) * n + d] + Y[(a * n + c) * n + d] - Y[(b * n + c) * n + d]
    D = (1 << bits) - S.signs.astype(np.int64) * v
    return np.where(S.signs != 0, D, np.iinfo(np.int64).max)


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_scan_equals_the_reference_on_random_duals(name):
    pb = prepare(CASES[name]())
    S = R.space(pb)
    rng = np.random.default_rng(11)
    bits = 12
    for density, scale in ((1.0, 3), (0.3, 8), (0.05, 40)):
        Y, Yt = _dense_random(pb, rng, bits, density, scale)
        D = _reference_costs(S, Y, bits)
        present = np.flatnonzero(rng.random(S.N) < 0.2)
        mask = np.zeros(S.N, dtype=bool)
        mask[present] = True
        tol = 1 << (bits - 3)
        eligible = np.flatnonzero(~mask & (D < -tol))
        eligible = eligible[np.lexsort((eligible, D[eligible]))]  # by D, then by column
        for k in (1, 17, 10_000):
            neg, cand, sel = R.scan(S, Y, bits, mask, k, tol, threshold=-tol)
            for prune, threads in ((False, 1), (True, 1), (True, 2)):
                negc, r = _compiled(pb, Yt, bits, k_best=k, tol=tol, present=present, threshold=-tol,
                                    prune=prune, threads=threads)
                assert negc == neg
                assert r["below"].tolist() == sel.tolist()
                # The same k most negative columns (the compiled scan breaks ties by column index).
                assert r["best"].tolist() == eligible[:k].tolist()
                assert r["best_cost"].tolist() == D[eligible[:k]].tolist()
                assert sorted(D[cand].tolist()) == r["best_cost"].tolist()
        # Without pruning every non-degenerate column is evaluated: the reference's count.
        _, r = _compiled(pb, Yt, bits, prune=False)
        assert r["columns"] == S.valid and r["pruned"] == 0


def _brute(pb, Yt, bits):
    """Every 4-subset's reduced cost (None if coplanar), in lexicographic order, by brute force."""
    Mo = M.model(pb)
    out = []
    for s in itertools.combinations(range(pb.n), 4):
        if orient3d_signs(pb.points, np.array([s]))[0] == 0:
            out.append(None)
            continue
        D = 1 << bits
        for t in itertools.combinations(s, 3):
            (apex,) = set(s) - set(t)
            side = int(orient3d_signs(pb.points, np.array([[*t, apex]]))[0])
            D -= side * int(Yt[Mo.triangle_rank([t])[0]])
        out.append(D)
    return out


@pytest.mark.parametrize("name", ["sphere-9", "cube", "octahedron-coplanar"])
def test_compiled_reduced_costs_and_signs_are_the_brute_force_ones(name):
    pb = prepare(CASES[name]())
    Mo = M.model(pb)
    rng = np.random.default_rng(3)
    _, Yt = _dense_random(pb, rng, 0, 1.0, 2)
    want = _brute(pb, Yt, 0)
    _, r = _compiled(pb, Yt, 0, k_best=Mo.N, tol=0, threshold=np.iinfo(np.int64).max - 1, prune=False)
    assert r["below"].tolist() == [i for i, d in enumerate(want) if d is not None]  # coplanar: no column
    neg = {int(c): int(d) for c, d in zip(r["best"], r["best_cost"])}
    assert neg == {i: d for i, d in enumerate(want) if d is not None and d < 0}
    assert list(r["best_cost"]) == sorted(r["best_cost"])  # most negative first
    g = np.arange(Mo.N)
    assert Mo.signs(g).tolist() == orient3d_signs(pb.points, Mo.quads(g)).tolist()


@pytest.mark.parametrize("name", ["sphere-23", "pentagonal-prism", "cuboctahedron"])
def test_the_compiled_bound_is_the_certificate_checkers(name):
    """pricing.price's exact bound = mintet.certificate.lagrangian_bound (independent code) on random duals."""
    pb = prepare(CASES[name]())
    Mo = M.model(pb)
    rng = np.random.default_rng(5)
    for density in (1.0, 0.2):
        bits = 20
        rows = np.flatnonzero(rng.random(Mo.T) < density)
        rows = rows[~np.isin(rows, Mo.ptri_rank)]
        Y = np.rint(rng.normal(size=len(rows)) * (1 << bits) * 0.3).astype(np.int64)
        Z = np.rint(rng.normal(size=Mo.n_cells) * (1 << bits) * 0.3).astype(np.int64)
        e = pricing.ExactDual(rows, Y, Z, bits)
        pr = pricing.price(Mo, e)
        cert = pricing.certificate_of(Mo, e, pr.bound)
        assert C.lagrangian_bound(pb.points, cert) == pr.bound
        assert pr.bound == Fraction(pr.numerator, 1 << bits)


def test_pruning_skips_work_and_misses_no_column():
    """Sparse duals: most triangles and pairs are pruned, and every column the full scan reports
    (negative, candidate, below a threshold) is still reported, with the same negative sum."""
    pb = prepare(sphere(40, 3))
    rng = np.random.default_rng(9)
    _, Yt = _dense_random(pb, rng, 4, 0.01, 16)
    for k, tol, thr in ((50, 0, -1), (10_000, 3, 0), (0, 0, 8)):
        negf, full = _compiled(pb, Yt, 4, k_best=k, tol=tol, threshold=thr, prune=False)
        negp, pruned = _compiled(pb, Yt, 4, k_best=k, tol=tol, threshold=thr, prune=True, threads=2)
        assert negp == negf and negf < 0
        assert pruned["best"].tolist() == full["best"].tolist()
        assert pruned["best_cost"].tolist() == full["best_cost"].tolist()
        assert pruned["below"].tolist() == full["below"].tolist() and len(full["below"])
        assert pruned["pruned"] > full["columns"] // 3  # the bounds did skip much of the work
    # A threshold above every reduced cost: nothing can be pruned.
    _, everything = _compiled(pb, Yt, 4, threshold=1 << 40, prune=True)
    assert everything["pruned"] == 0 and len(everything["below"]) == everything["columns"]


def test_pruning_is_sound_for_a_dual_on_one_triangle():
    """A dual on one triangle t makes the columns t + x negative for the points x on one side of t
    (D = 1 - 5 = -4) and no other column: the pruned scan must find each of them (its bounds see t
    through its first edge and first vertex only)."""
    pb = prepare(sphere(18, 4))
    n = pb.n
    Mo = M.model(pb)
    for t in ((0, 1, 2), (2, 9, 17), (5, 6, 16), (0, 8, 9), (14, 15, 16), (3, 10, 12)):
        Yt = np.zeros(Mo.T, dtype=np.int64)
        Yt[Mo.triangle_rank(np.array([t]))] = 5
        for k, thr in ((400, None), (0, -1)):
            kw = dict(k_best=k, tol=0) if thr is None else dict(threshold=thr)
            negf, full = _compiled(pb, Yt, 0, prune=False, **kw)
            negp, pruned = _compiled(pb, Yt, 0, prune=True, **kw)
            side = orient3d_signs(pb.points, [(*t, x) for x in range(n) if x not in t])
            assert negp == negf < 0 and -negf // 4 in (int(np.sum(side > 0)), int(np.sum(side < 0)))
            assert pruned["best"].tolist() == full["best"].tolist()
            assert pruned["below"].tolist() == full["below"].tolist()
            assert len(full["best"] if thr is None else full["below"]) == -negf // 4
            assert pruned["pruned"] > full["columns"] // 2


def test_blocks_of_first_vertices_add_up_to_the_whole_scan():
    pb = prepare(sphere(30, 1))
    Mo = M.model(pb)
    rng = np.random.default_rng(2)
    _, Yt = _dense_random(pb, rng, 6, 0.5, 4)
    neg, whole = _compiled(pb, Yt, 6, k_best=40, tol=1, threshold=-50)
    for k in (1, 2, 5, 27):
        bl = pricing.blocks(Mo, k)
        assert bl[0][0] == 0 and bl[-1][1] == pb.n and all(a[1] == b[0] for a, b in zip(bl, bl[1:]))
        parts = [_compiled(pb, Yt, 6, k_best=40, tol=1, threshold=-50, first_lo=lo, first_hi=hi) for lo, hi in bl]
        assert sum(p[0] for p in parts) == neg
        assert np.concatenate([p[1]["below"] for p in parts]).tolist() == whole["below"].tolist()
        best = np.concatenate([p[1]["best"] for p in parts])
        cost = np.concatenate([p[1]["best_cost"] for p in parts])
        order = np.lexsort((best, cost))[:40]
        assert best[order].tolist() == whole["best"].tolist()


class _InProcessBlocks:
    """An executor with RayPricing's interface that runs the blocks here (what each Ray task runs)."""

    def __init__(self, tasks: int):
        self.tasks = tasks

    def scan(self, Mo, rows, W, present, args):
        from mintet.exact.distributed import _price_block

        key = uuid.uuid4().hex  # one per scan, as RayPricing sends
        return [_price_block(key, Mo.points, rows, W, present, args, lo, hi)
                for lo, hi in pricing.blocks(Mo, self.tasks)]


def test_price_with_an_executor_is_price_in_process():
    pb = prepare(solid("prism", 12))
    Mo = M.model(pb)
    rng = np.random.default_rng(4)
    rows = np.flatnonzero(rng.random(Mo.T) < 0.4)
    e = pricing.ExactDual(rows, rng.integers(-300, 300, len(rows)), rng.integers(-300, 300, Mo.n_cells), 8)
    present = np.flatnonzero(rng.random(Mo.N) < 0.1)
    want = pricing.price(Mo, e, present, 25, 2, -10)
    for tasks in (1, 3, 7):
        got = pricing.price(Mo, e, present, 25, 2, -10, executor=_InProcessBlocks(tasks))
        assert (got.numerator, got.best.tolist(), got.below.tolist()) == (
            want.numerator, want.best.tolist(), want.below.tolist())


def test_round_dual_takes_the_most_bits_its_range_allows_and_cleans_the_rest():
    rows = np.array([0, 3, 7])
    for m, bits in ((0.0, 40), (1.0, 37), (0.3, 38), (2.0**36, 1), (2.0**37, 1)):
        d = pricing.Dual(rows, np.array([m, -m / 2, 0.0]), np.zeros(1))
        assert pricing.dual_bits(d) == bits
        e = pricing.round_dual(d)
        assert e.bits == bits and int(np.abs(e.Y).max(initial=0)) <= 1 << 38
    e = pricing.round_dual(pricing.Dual(rows, np.array([np.nan, np.inf, 0.5]), np.array([-np.inf])))
    assert (e.rows.tolist(), e.Y.tolist(), e.Z.tolist(), e.bits) == ([7], [1 << 37], [0], 38)
    e = pricing.round_dual(pricing.Dual(rows, np.array([1e12, 0.75, 1.0]), np.zeros(0)))  # 1e12 clipped to 2**36
    assert (e.rows.tolist(), e.Y.tolist(), e.bits) == ([0, 3, 7], [1 << 37, 2, 2], 1)
    e = pricing.round_dual(pricing.Dual(rows, np.array([1.0, 0.5, 0.2]), np.zeros(0)), bits=3)
    assert (e.Y.tolist(), e.bits) == ([8, 4, 2], 3)
    with pytest.raises(ValueError, match="bits must be in 0..37"):
        pricing.round_dual(pricing.Dual(rows, np.array([1.0, 0.5, 0.2]), np.zeros(0)), bits=38)


def test_price_many_defaults_the_empty_dual_and_the_first_duals_selection():
    pb = prepare(sphere(14, 6))
    Mo = M.model(pb)
    rng = np.random.default_rng(8)
    rows = np.flatnonzero(rng.random(Mo.T) < 0.5)
    e = pricing.ExactDual(rows, rng.integers(-600, 600, len(rows)), np.zeros(Mo.n_cells, dtype=np.int64), 8)
    empty = pricing.ExactDual(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
                              np.zeros(Mo.n_cells, dtype=np.int64), 8)
    plain = pricing.price_many(Mo, [e, empty])
    zeros = pricing.price_many(Mo, [e, empty], np.zeros(0, dtype=np.int64), [0, 0], [0, 0])
    assert [p.numerator for p in plain] == [p.numerator for p in zeros] and plain[1].bound == 0
    assert all(len(p.best) == 0 and len(p.below) == 0 for p in plain)
    # A threshold beyond int64 selects every column, for the first dual only.
    sel = pricing.price_many(Mo, [e, empty], None, [3, 3], [0, 0], threshold=1 << 70)
    assert len(sel[0].below) == sel[0].columns and len(sel[1].below) == 0
    assert len(sel[0].best) == 3 and len(sel[1].best) == 0  # the empty dual has no negative column
    none = pricing.price_many(Mo, [e], threshold=-(1 << 70))
    assert len(none[0].below) == 0


def test_the_merge_of_blocks_keeps_the_k_smallest_by_cost_then_column():
    rng = np.random.default_rng(5)
    for m, k, spread in ((50, 7, 3), (400, 100, 20), (1000, 999, 2), (30, 1, 1)):
        cols = rng.permutation(10 * m)[:m].astype(np.int64)
        cost = -rng.integers(0, spread, m).astype(np.int64)
        want = np.sort(cols[np.lexsort((cols, cost))[:k]])
        assert np.sort(pricing._k_smallest(cost, cols, k)).tolist() == want.tolist()


@pytest.mark.parametrize("shape", ["sphere", "prism"])
def test_combinations_of_two_duals_price_as_the_duals_they_make(shape):
    """price_combinations (one pass over two tables) = price_many of each combination made exact:
    the bound exactly, the candidates, the selection; on a polygonal solid the cell rows fold
    linearly too.  Split into blocks (the Ray tasks' path) as well."""
    pb = prepare(sphere(22, 7) if shape == "sphere" else solid("prism", 12))
    Mo = M.model(pb)
    rng = np.random.default_rng(21)

    def rand(density):
        rows = np.flatnonzero(rng.random(Mo.T) < density)
        return pricing.ExactDual(rows, rng.integers(-500, 500, len(rows)), rng.integers(-500, 500, Mo.n_cells), 8)

    bases = [rand(0.4), rand(0.3)]
    coefs = [(1024, 0), (1023, 0), (922, 0), (0, 1024), (717, 307), (154, 870), (-3, 5)]
    ks = [30, 0, 5, 12, 0, 8, 3]
    tol = [1, 0, 0, 2, 0, 0, 1]
    got = pricing.price_combinations(Mo, bases, coefs, 10, None, ks, tol, -40)
    made = [pricing.CombinedDual(bases, c, 10).exact() for c in coefs]
    assert [m.bits for m in made] == [18] * len(coefs)
    want = pricing.price_many(Mo, made, None, ks, tol, -40)
    for g, w in zip(got, want):
        assert g.bound == w.bound and g.best.tolist() == w.best.tolist() and g.below.tolist() == w.below.tolist()
        assert g.dual.one == w.dual.one and g.dual.Y.tolist() == w.dual.Y.tolist()
    assert got[0].below.size and sum(len(g.best) for g in got) > 20  # the comparison saw columns
    blocks = pricing.price_combinations(Mo, bases, coefs, 10, None, ks, tol, -40, executor=_InProcessBlocks(3))
    assert [(b.numerator, b.best.tolist()) for b in blocks] == [(g.numerator, g.best.tolist()) for g in got]
    with pytest.raises(ValueError, match="one or two of them nonzero"):
        pricing.price_combinations(Mo, bases, [(0, 0)], 10)
    with pytest.raises(ValueError, match="share bits"):
        pricing.price_combinations(Mo, [bases[0], pricing.ExactDual(bases[1].rows, bases[1].Y, bases[1].Z, 9)],
                                   [(1, 1)], 0)


def test_a_rounds_plan_combines_the_dual_and_the_centre_into_the_duals_it_names():
    """round_plan: theta * y, (1 - lam) c + lam y and c, each exact within one unit of the combined
    denominator per base (the bases are rounded, then combined exactly), in range like one dual rounded
    alone, and the k most negative columns asked at y and k // 2 at the centre (or at each scaling)."""
    rng = np.random.default_rng(3)
    rows = np.sort(rng.choice(400, 60, replace=False))
    y = pricing.Dual(rows, rng.normal(size=60) * 0.3, rng.normal(size=2))
    rc = np.sort(rng.choice(400, 50, replace=False))
    c = pricing.Dual(rc, rng.normal(size=50) * 2.0, rng.normal(size=2))
    thetas, lams, shift = (1.0, 0.9, 0.5), (0.7, 0.25), 10
    plan = pricing.round_plan(y, 1001, thetas, shift, c, lams)
    assert plan.k_best == [1001, 0, 0, 0, 0, 500]
    assert plan.coefs == [(1024, 0), (922, 0), (512, 0), (717, 307), (256, 768), (0, 1024)]
    assert len({b.bits for b in plan.bases}) == 1 and plan.bases[0].bits == min(map(pricing.dual_bits, (y, c))) - shift
    made = [pricing.CombinedDual(plan.bases, cf, shift).exact() for cf in plan.coefs]
    one = 1 << shift
    targets = [y.scaled(cf[0] / one) for cf in plan.coefs[:3]] + c.segment(y, [cf[0] / one for cf in plan.coefs[3:5]])
    targets.append(c)
    for e, d in zip(made, targets):
        assert e.bits == plan.bases[0].bits + shift and int(np.abs(e.Y).max()) <= 1 << 38
        dense = np.zeros(400)
        dense[e.rows] = e.Y / float(e.one)
        want = np.zeros(400)
        want[d.rows] = d.y
        # Each base is within half a unit of 2**-bits; a combination of weights summing to one, the same.
        assert np.abs(dense - want).max() <= 2.0 ** -plan.bases[0].bits
        assert np.abs(e.Z / float(e.one) - d.z).max() <= 2.0 ** -plan.bases[0].bits
    assert plan.tol == [max(1, int((1 << made[0].bits) * 1e-9))] * 6
    alone = pricing.round_plan(y, 9, thetas, shift)
    assert alone.k_best == [9, 4, 4] and alone.coefs == [(1024,), (922,), (512,)] and len(alone.bases) == 1
    assert alone.bases[0].bits == pricing.dual_bits(y) - shift
    assert pricing.round_plan(y, 9, thetas, shift, c).coefs[-1] == (0, 1024)  # no lams: the scalings, the centre
    assert pricing.round_plan(y, 9, thetas, shift, lams=(0.5,)).coefs == alone.coefs  # no centre: no segment
    # A dual too large for shift more bits: the bases keep 0 bits, and the tolerance its floor of one unit.
    huge = pricing.Dual(rows, y.y * 2.0**34, y.z)
    wide = pricing.round_plan(huge, 9, thetas, shift, c, lams)
    assert pricing.dual_bits(huge) < shift and [b.bits for b in wide.bases] == [0, 0] and wide.tol == [1] * 6


def test_the_compiled_combinations_refuse_what_would_overflow():
    pb = prepare(sphere(10, 1))
    z = np.zeros(0, dtype=np.int64)
    rows, vals = np.array([0, 5]), np.array([1 << 50, -(1 << 49)])
    ok = _core.price_many(pb.points, [rows, rows], [vals, vals], [1], [0], [0], present=z, combos=[(0, 512, 1, 511)])
    assert ok["columns"] > 0
    with pytest.raises(ValueError, match="exceed 2\\*\\*60"):
        _core.price_many(pb.points, [rows, rows], [vals, vals], [1], [0], [0], present=z, combos=[(0, 1024, 1, 1)])
    with pytest.raises(ValueError, match="one or two different tables"):
        _core.price_many(pb.points, [rows], [vals], [1], [0], [0], present=z, combos=[(1, 1, -1, 0)])
    with pytest.raises(ValueError, match="one entry per dual"):
        _core.price_many(pb.points, [rows], [vals], [1, 1], [0, 0], [0, 0], present=z, combos=[(0, 1, -1, 0)])


def test_a_worker_makes_a_scans_duals_ready_once_and_never_reuses_another_scans():
    """The blocks of one scan share the duals a worker made ready; the next scan (other duals, the
    same worker) gets its own answer, not the last scan's."""
    from mintet.exact import distributed

    pb = prepare(sphere(24, 5))
    Mo = M.model(pb)
    rng = np.random.default_rng(11)
    ex = _InProcessBlocks(4)
    made = []
    real = _core.PricingDuals

    def counting(*a, **k):
        made.append(1)
        return real(*a, **k)

    distributed._READY[:] = [None, None]
    try:
        _core.PricingDuals = counting
        for _ in range(3):
            rows = np.flatnonzero(rng.random(Mo.T) < 0.5)
            e = pricing.ExactDual(rows, rng.integers(-400, 400, len(rows)), np.zeros(Mo.n_cells, dtype=np.int64), 8)
            want = pricing.price(Mo, e, None, 20, 1, -15)
            got = pricing.price(Mo, e, None, 20, 1, -15, executor=ex)
            assert (got.numerator, got.best.tolist(), got.below.tolist()) == (
                want.numerator, want.best.tolist(), want.below.tolist())
    finally:
        _core.PricingDuals = real
    assert len(made) == 3  # once per scan, not once per block


def test_prepared_duals_scan_any_block_again_with_the_same_answer():
    pb = prepare(sphere(26, 2))
    rng = np.random.default_rng(3)
    _, Yt = _dense_random(pb, rng, 6, 0.5, 4)
    rows = np.flatnonzero(Yt)
    neg, whole = _compiled(pb, Yt, 6, k_best=30, tol=1, threshold=-40)
    ready = _core.PricingDuals(pb.points, [rows], [np.ascontiguousarray(Yt[rows])], [1 << 6], [30], [1], -40, True)
    none = np.zeros(0, dtype=np.int64)
    for lo, hi in ((0, 26), (3, 9), (0, 26), (9, 26), (3, 9)):
        r = ready.scan(none, threads=2, first_lo=lo, first_hi=hi)
        _, want = _compiled(pb, Yt, 6, k_best=30, tol=1, threshold=-40, first_lo=lo, first_hi=hi)
        assert r["best"][0].tolist() == want["best"].tolist() and r["below"].tolist() == want["below"].tolist()
        assert (r["neg_hi"][0], r["neg_lo"][0], r["columns"]) == (want["neg_hi"], want["neg_lo"], want["columns"])
    with pytest.raises(ValueError, match="sorted"):
        ready.scan(np.array([5, 2], dtype=np.int64))


@pytest.mark.ray
def test_distributed_pricing_on_ray_is_the_in_process_scan():
    from mintet.exact.distributed import RayPricing

    pb = prepare(sphere(36, 8))
    Mo = M.model(pb)
    rng = np.random.default_rng(6)
    rows = np.flatnonzero(rng.random(Mo.T) < 0.5)
    e = pricing.ExactDual(rows, rng.integers(-600, 600, len(rows)), np.zeros(0, dtype=np.int64), 8)
    want = pricing.price(Mo, e, None, 30, 1, -20)
    with RayPricing(workers=2) as pool:
        got = pricing.price(Mo, e, None, 30, 1, -20, executor=pool)
    assert (got.numerator, got.best.tolist(), got.below.tolist()) == (
        want.numerator, want.best.tolist(), want.below.tolist())


def test_ranks_and_rich_columns():
    for pts in (sphere(13, 1), solid("cube"), solid("prism", 10)):
        pb = prepare(pts)
        Mo = M.model(pb)
        g = np.arange(Mo.N)
        Q = np.array(list(itertools.combinations(range(pb.n), 4)))
        T = np.array(list(itertools.combinations(range(pb.n), 3)))
        assert np.array_equal(Mo.quads(g), Q) and np.array_equal(Mo.quad_rank(Q), g)
        assert np.array_equal(Mo.triangles(np.arange(Mo.T)), T) and np.array_equal(Mo.triangle_rank(T), np.arange(Mo.T))
        edges = {tuple(sorted(e)) for e in Mo.hull_edges}
        count = np.array([sum(tuple(e) in edges for e in itertools.combinations(q, 2)) for q in Q.tolist()])
        want = np.flatnonzero((count >= 3) & (Mo.signs(g) != 0))
        assert Mo.rich_columns(3).tolist() == want.tolist()


def test_the_bindings_refuse_bad_input():
    pb = prepare(sphere(8, 1))
    P = pb.points
    z = np.zeros(0, dtype=np.int64)
    for kw, msg in ((dict(rows=np.array([56]), values=np.array([1])), "triangle rank"),
                    (dict(rows=np.array([0]), values=np.array([1 << 61])), "exceeds 2\\*\\*60"),
                    (dict(rows=np.array([0, 1]), values=np.array([1])), "one length")):
        with pytest.raises(ValueError, match=msg):
            _core.price(P, kw["rows"], kw["values"], 1, present=z)
    with pytest.raises(ValueError, match="denominator"):
        _core.price(P, z, z, 0, present=z)
    with pytest.raises(ValueError, match="sorted"):
        _core.price(P, z, z, 1, present=np.array([3, 2]))
    with pytest.raises(ValueError, match="outside"):
        _core.quad_signs(P, np.array([[0, 1, 2, 8]]))


@pytest.mark.parametrize("name", ["sphere-9", "pentagonal-prism", "octahedron-coplanar"])
def test_reduced_costs_of_given_columns_are_the_references(name):
    """pricing.reduced_costs (the master's column management) = the reference scan's D, folded cell rows included."""
    pb = prepare(CASES[name]())
    Mo, S = M.model(pb), R.space(pb)
    rng = np.random.default_rng(12)
    rows = np.flatnonzero(rng.random(Mo.T) < 0.5)
    rows = rows[~np.isin(rows, Mo.ptri_rank)]
    e = pricing.ExactDual(rows, rng.integers(-50, 50, len(rows)), rng.integers(-50, 50, Mo.n_cells), 4)
    Y = np.zeros(pb.n**3, dtype=np.int64)
    Y[S.tcode[rows]] = e.Y
    want = _reference_costs(S, R.effective(S, Y, e.Z), 4)
    g = np.sort(rng.choice(Mo.N, size=Mo.N // 2, replace=False))
    assert pricing.reduced_costs(Mo, e, g).tolist() == want[g].tolist()
