"""The compiled scan at its edges: a reduced cost exactly at the threshold, combinations named in
either order, exact signs of quadruples in any order (the compiled core's own mutants found these
untested; the scan against the reference is tests/test_pricing.py)."""

from __future__ import annotations

import itertools

import numpy as np

from mintet import _core
from mintet.exact import model as M
from mintet.exact import pricing
from mintet.points import sphere
from mintet.predicates import orient3d_signs
from mintet.problem import prepare


def _dual(Mo, rng, bits=6):
    rows = np.flatnonzero(rng.random(Mo.T) < 0.5)
    return pricing.ExactDual(rows, rng.integers(-300, 300, len(rows)), np.zeros(Mo.n_cells, dtype=np.int64), bits)


def test_a_column_whose_reduced_cost_is_the_threshold_is_selected():
    pb = prepare(sphere(16, 3))
    Mo = M.model(pb)
    e = _dual(Mo, np.random.default_rng(1))
    D = pricing.reduced_costs(Mo, e, np.arange(Mo.N))
    for thr in (int(np.sort(D)[5]), int(np.sort(D)[40]), int(np.max(D[D < np.iinfo(np.int64).max]))):
        got = pricing.price(Mo, e, threshold=thr).below
        assert got.tolist() == np.flatnonzero(D <= thr).tolist()
        # The candidates: every column with D < -tol, tol = -thr - 1 when thr < 0 (D <= thr exactly).
        if thr < 0:
            k = int(np.count_nonzero(D <= thr))
            best = pricing.price(Mo, e, None, k, -thr - 1).best
            assert best.tolist() == np.flatnonzero(D <= thr).tolist()


def test_a_combination_names_its_tables_in_either_order():
    pb = prepare(sphere(15, 2))
    Mo = M.model(pb)
    rng = np.random.default_rng(4)
    a, b = _dual(Mo, rng), _dual(Mo, rng)
    z = np.zeros(0, dtype=np.int64)
    tables = [pricing.effective(Mo, e) for e in (a, b)]
    rows = [np.ascontiguousarray(r, dtype=np.int64) for r, _ in tables]
    W = [np.ascontiguousarray(w, dtype=np.int64) for _, w in tables]
    kw = dict(ones=[1 << 8], k_best=[50], tol=[0], present=z)
    fwd = _core.price_many(pb.points, rows, W, combos=[(0, 3, 1, -5)], **kw)
    rev = _core.price_many(pb.points, rows, W, combos=[(1, -5, 0, 3)], **kw)
    assert (fwd["neg_hi"], fwd["neg_lo"], fwd["best"][0].tolist()) == (rev["neg_hi"], rev["neg_lo"],
                                                                      rev["best"][0].tolist())
    assert len(fwd["best"][0]) and fwd["columns"] > 0


def test_quad_signs_are_exact_for_quadruples_in_any_order():
    pb = prepare(sphere(9, 5))
    quads = np.array([q for q in itertools.permutations(range(6), 4)][::7] + [[3, 3, 1, 2], [8, 0, 8, 1]])
    got = _core.quad_signs(pb.points, quads)
    assert got.tolist() == orient3d_signs(pb.points, quads).tolist()
    assert set(got[:-2].tolist()) == {-1, 1} and got[-2:].tolist() == [0, 0]
