"""The exact solver: known minima, an independent brute force, honest statuses."""

from itertools import combinations

import numpy as np
import pytest

from mintet.crossover import overlap
from mintet.errors import InputError
from mintet.exact import check_certificate, solve_exact
from mintet.points import bi_umbrella, generate, sphere, stacked
from mintet.problem import prepare
from mintet.tetra import verify


def brute_force_minimum(problem) -> int:
    """The fewest tets over ALL tetrahedralizations, by exhaustive exact search (test-only).

    Repeatedly take the smallest open face -- an uncovered hull facet, or an
    interior face with a tet on one side only -- and branch over every tet that
    closes it on the open side without overlapping a chosen tet.
    """
    n = problem.n
    o = problem.signs.orient
    hull = {tuple(sorted(f)): tuple(f) for f in problem.hull.facets.tolist()}
    best = [10**9]

    def open_face(count, apex):
        cands = [f for f in hull if count.get(f, 0) == 0]
        cands += [f for f, c in count.items() if c == 1 and f not in hull]
        return min(cands) if cands else None

    def rec(chosen, count, apex):
        if len(chosen) >= best[0]:
            return
        f = open_face(count, apex)
        if f is None:
            assert verify(problem, sorted(chosen))
            best[0] = len(chosen)
            return
        a, b, c = f
        if f in hull:
            x, y, z = hull[f]
            want = -1  # inside: opposite to the outward normal
            ref = lambda p: o(x, y, z, p)  # noqa: E731
        else:
            q = apex[f][0]
            want = -o(a, b, c, q)
            ref = lambda p: o(a, b, c, p)  # noqa: E731
        for p in range(n):
            if p in f or ref(p) != want:
                continue
            t = tuple(sorted((a, b, c, p)))
            if t in chosen or any(overlap(problem.signs, t, s) for s in chosen):
                continue
            faces = [tuple(sorted(g)) for g in combinations(t, 3)]
            if any(count.get(g, 0) >= (1 if g in hull else 2) for g in faces):
                continue
            chosen.add(t)
            for g in faces:
                count[g] = count.get(g, 0) + 1
                apex.setdefault(g, []).append(next(v for v in t if v not in g))
            rec(chosen, count, apex)
            chosen.remove(t)
            for g in faces:
                count[g] -= 1
                apex[g].pop()

    rec(set(), {}, {})
    return best[0]


@pytest.mark.parametrize("n", [8, 12, 20])
def test_stacked_polytopes(n):
    r = solve_exact(stacked(n, n))
    assert r.tetrahedra == n - 3 and r.status in ("certified", "optimal")
    assert verify(r.tetrahedralization.problem, r.tets)


@pytest.mark.parametrize("k", [4, 5, 6, 8])
def test_bi_umbrellas(k):
    r = solve_exact(bi_umbrella(k, k))
    assert r.tetrahedra == k and r.internal_edges == 1
    assert r.status in ("certified", "optimal")


def test_the_brute_force_knows_the_known_minima():
    assert brute_force_minimum(prepare(stacked(8, 1))) == 5
    assert brute_force_minimum(prepare(bi_umbrella(6, 1))) == 6


@pytest.mark.parametrize("n,seed", [(6, 0), (7, 1), (7, 2), (8, 3), (8, 4), (9, 5)])
def test_small_sphere_sets_match_the_brute_force(n, seed):
    pb = prepare(sphere(n, seed))
    r = solve_exact(pb)
    assert verify(pb, r.tets)
    assert r.status in ("certified", "optimal")
    assert r.tetrahedra == brute_force_minimum(pb)
    assert r.lower_bound <= r.tetrahedra


def test_time_limited_runs_are_honest():
    pb = prepare(sphere(30, 5))
    full = solve_exact(pb, time_limit=120)
    quick = solve_exact(pb, time_limit=0.0)
    assert verify(pb, quick.tets)
    assert quick.lower_bound <= full.tetrahedra <= quick.tetrahedra
    if quick.status in ("certified", "optimal"):
        assert quick.tetrahedra == full.tetrahedra


def test_a_tampered_certificate_is_rejected():
    pb = prepare(sphere(10, 2))
    r = solve_exact(pb)
    cert = r.certificate
    if cert is None:
        pytest.skip("this instance was proven by the MIP, not by an LP certificate")
    assert check_certificate(pb, cert, r.tets)
    from dataclasses import replace

    assert not check_certificate(pb, replace(cert, bound=cert.bound + 1), r.tets)


def test_unsupported_degenerate_input_says_so():
    with pytest.raises(InputError, match="not supported"):
        solve_exact(generate("cube"))
