"""The exact solver's incumbents: the seeds' anneals, and the anneals that use the time a limit leaves.

The bound certifies an incumbent only when it exceeds its count minus one, so a
better incumbent is a proof sooner (mintet/exact/incumbent.py).
"""

import numpy as np
import pytest

import mintet.exact.solve as SOLVE
from mintet.exact import solve_exact
from mintet.exact.incumbent import best_seed
from mintet.initializers import pulling
from mintet.points import sphere
from mintet.problem import prepare
from mintet.reference.verify import verify
from mintet.solids import prism


def test_the_seeds_anneals_find_what_the_descents_miss_on_a_prism():
    """On a prism over a 20-gon (optimum 5k/2 - 5 = 45) the descents' best is well above it; the anneals
    (count-neutral flips at a temperature) bring the incumbent to it, a function of the seed."""
    problem = prepare(prism(20))
    descents, _ = best_seed(problem)
    annealed, pool = best_seed(problem, anneals=3)
    assert len(annealed) == 45 < len(descents) and verify(problem, annealed)
    assert np.array_equal(annealed, best_seed(problem, anneals=3)[0])
    assert {tuple(t) for t in np.sort(annealed, axis=1).tolist()} <= set(pool)  # its tets start the master


@pytest.mark.parametrize("points, optimum", [(sphere(16, 2), 21), (prism(10), 20)], ids=["sphere", "prism"])
def test_the_time_a_limit_leaves_goes_to_anneals_until_the_bound_certifies(monkeypatch, points, optimum):
    """No MIP (as when too many columns are nearly tight) and the worst pulling as the only seed: the LP
    bound reaches the optimum, and with a time limit the anneals from the incumbent find it."""
    problem = prepare(points)
    worst = max((pulling(problem, v) for v in range(problem.n)), key=lambda T: T.tetrahedra)
    monkeypatch.setattr(SOLVE, "_MIP_MAX", 0)
    monkeypatch.setattr(SOLVE, "best_seed", lambda *a, **k: (worst.tet_array(), sorted(map(tuple, worst.tet_array().tolist()))))
    r = solve_exact(problem, time_limit=60)
    assert r.status == "certified" and r.tetrahedra == r.lower_bound == optimum < worst.tetrahedra
    assert verify(problem, r.tets) and r.seconds < 30 and "anneal" in r.timings
    # Without a limit nothing runs beyond the MIPs: the bound stands beside the worst seed.
    r = solve_exact(problem, time_limit=None)
    assert r.status == "time limit" and r.tetrahedra == worst.tetrahedra and r.lower_bound == optimum
    assert "anneal" not in r.timings
    # Column generation tries two anneals before each incumbent MIP, with or without a limit.
    r = solve_exact(problem, time_limit=None, columns="cg")
    assert r.status == "certified" and r.tetrahedra == optimum and "anneal" in r.timings


def test_the_first_master_counts_a_facets_sides_not_its_chords():
    from mintet.exact.model import model

    k = 20
    problem = prepare(prism(k))
    M = model(problem)
    sides = {tuple(sorted((int(p[i]), int(p[(i + 1) % len(p)])))) for p in problem.hull.polygons for i in range(len(p))}
    assert sorted(M.hull_edges) == sorted(sides) and len(sides) == 3 * k  # two k-gons and k verticals
    rich = M.quads(M.rich_columns(3))
    assert len(rich) and np.all(M.signs(M.rich_columns(3)) != 0)
    for q in rich.tolist():  # each has three of the polytope's edges
        assert sum(tuple(sorted(e)) in sides for e in ((q[0], q[1]), (q[0], q[2]), (q[0], q[3]), (q[1], q[2]),
                                                       (q[1], q[3]), (q[2], q[3]))) >= 3


def test_the_descents_beat_every_pulling_and_an_anneal_starts_where_it_is_told():
    from mintet.chromosome import chromosome
    from mintet.exact.incumbent import anneal

    problem = prepare(sphere(40, 1))
    pullings = min(pulling(problem, v).tetrahedra for v in range(problem.n))
    descents, _ = best_seed(problem, peelings=0)
    assert len(descents) < pullings and verify(problem, descents)
    # The best of a chain includes its start: one step from the optimum cannot end above it.
    best = chromosome(problem, descents)
    assert anneal(problem, 1, [0, 0], start=best).tetrahedra == len(descents)
    assert anneal(problem, 1, [0, 0]).tetrahedra > len(descents)  # from the max-degree pulling
