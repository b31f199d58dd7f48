"""The compiled core's interface: parameter structs, the Population, refusals, the type stub.

The kernels themselves are compared with the reference in the subjects'
files (tests/test_predicates.py, test_initializers.py, test_flips_core.py,
test_crossover_core.py); the algorithms are tested in test_ga.py and
test_memetic.py.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import cases
from cases import cpp, problem_of, rng, tets_of
from mintet import _core
from mintet.chromosome import core_problem
from mintet.ga import core_params
from mintet.initializers import pulling, random_peeling


def test_parameter_structs_are_read_and_written_field_by_field():
    p = core_params(_core.GAParams, elitism=3, crossover_rate=0.25, ranking=True, target=-1)
    assert (p.elitism, p.crossover_rate, p.ranking, p.target, p.mutation_rate) == (3, 0.25, True, -1, 0.7)
    q = p.for_n(12)
    assert (q.generations, q.population, q.elitism) == (240, 40, 3) and p.generations == -1  # a copy
    algorithm = _core.GA(p)
    algorithm.params.elitism = 5  # the algorithm holds its own struct
    assert algorithm.params.elitism == 5 and p.elitism == 3
    m = core_params(_core.MemeticParams, improve=10, restart=0)
    assert _core.Memetic(m).params.improve == 10 and m.for_n(50).improve == 10
    assert _core.LocalSearchParams().block == 35 and _core.AnnealParams().t_hot == _core.MemeticParams().t_hot
    with pytest.raises(ValueError, match="temperatures"):
        _core.Memetic(core_params(_core.MemeticParams, restart_hot=0.0))


def test_the_population_interface():
    pr = problem_of("sphere", 16, 2)
    members = [random_peeling(pr, np.random.default_rng(s)) for s in range(5)]
    pop = _core.Population(members, rng(0))
    fit = [T.internal_edges for T in members]
    assert len(pop) == 5 and list(pop.fit) == fit and pop.generation == 0
    assert pop.ranking() == sorted(range(5), key=lambda i: (fit[i], i))
    assert pop.best_ever.zkey == members[fit.index(min(fit))].zkey
    s = pop.stats()
    assert (s["best"], s["worst"], s["mean"], s["distinct"]) == (min(fit), max(fit), sum(fit) / 5, 5)
    assert s["generation"] == 0 and s["flips_23"] == s["crossover_attempts"] == 0
    better = pulling(pr)
    assert better.internal_edges < min(fit)
    worst = pop.ranking()[-1]
    pop.set_member(worst, better)
    assert pop.fit[worst] == better.internal_edges and pop.best_ever.internal_edges == min(fit)  # until note_best
    pop.note_best()
    assert pop.best_ever.zkey == better.zkey and pop.best_generation == 0
    pop.migrants_in += 2
    assert pop.migrants_in == 2
    with pytest.raises(IndexError):
        pop.set_member(5, better)
    other = problem_of("sphere", 16, 3)
    with pytest.raises(ValueError, match="another problem"):
        pop.set_member(0, pulling(other))
    with pytest.raises(ValueError, match="at least one member"):
        _core.Population([], rng(0))
    with pytest.raises(ValueError, match="different problems"):
        _core.Population([pulling(pr), pulling(other)], rng(0))


def test_a_chromosome_knows_its_points():
    pr = problem_of("sphere", 12, 0)
    T = pulling(pr)
    assert np.array_equal(T.problem.points, pr.points) and T.problem.n == pr.n
    assert T.problem is core_problem(pr)


def test_bad_tets_are_refused():
    pr = problem_of("sphere", 10, 0)
    cp = core_problem(pr)
    with pytest.raises(ValueError, match="outside"):
        _core.Tetra(cp, np.array([[0, 1, 2, 10]], dtype=np.int64))
    with pytest.raises(ValueError, match="outside"):
        _core.Tetra(cp, np.array([[0, 1, 2, -1]], dtype=np.int64))
    with pytest.raises(ValueError, match="repeats"):
        _core.Tetra(cp, np.array([[0, 1, 2, 2]], dtype=np.int64))
    with pytest.raises(ValueError, match="listed twice"):
        _core.Tetra(cp, np.array([[0, 1, 2, 3], [3, 2, 1, 0]], dtype=np.int64))
    with pytest.raises(ValueError, match="more than two"):
        _core.Tetra(cp, np.array([[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 5]], dtype=np.int64))
    C = cpp(pr, cases.pulling(pr).tets)
    with pytest.raises(ValueError, match="not a legal"):
        C.flip32(0)  # edge 0-0 is no edge at all
    with pytest.raises(ValueError, match="kind must be 23 or 32"):
        C.choose_ranked(22, rng(0))
    with pytest.raises(ValueError, match="different problems"):
        _core.crossover(C, cpp(problem_of("sphere", 10, 1), cases.pulling(problem_of("sphere", 10, 1)).tets), rng(0))
    assert tets_of(C) == sorted(cases.pulling(pr).tets)


def test_the_type_stub_and_marker_are_installed_and_name_every_argument():
    here = Path(_core.__file__).parent
    assert (Path(__file__).resolve().parent.parent / "mintet" / "py.typed").exists()
    stub = (here / "_core.pyi").read_text()
    for name in ("class GA:", "class Memetic:", "class Anneal:", "class LocalSearch:", "class Population:",
                 "class GAParams:", "class MemeticParams:", "def evolve(self, pop: Population", "class PricingDuals:",
                 "def scan(self, present"):
        assert name in stub, name
    # Unnamed arguments appear only as the value of a field's setter.
    lines = stub.splitlines()
    for i, line in enumerate(lines):
        if re.search(r"\barg\d*\b", line):
            assert lines[i - 1].strip().endswith(".setter"), line


def test_searches_release_the_gil_and_give_the_same_results_in_threads():
    """A search's compiled loop runs without the GIL (other Python threads run meanwhile; the
    suite runner's local lane relies on it), its observer takes the GIL back from a thread, and
    concurrent searches on their own populations give exactly the sequential results."""
    import threading
    import time

    pr = problem_of("sphere", 30, 5)
    params = _core.LocalSearchParams()
    params.flips, params.target, params.block = 400_000, -1, 50_000

    def search(seed, observe, out=None):
        pop = _core.Population([random_peeling(pr, np.random.default_rng(seed))], rng(seed))
        seen: list = []
        t0 = time.perf_counter()
        rows = _core.LocalSearch(params).evolve(pop, callback=(lambda r: seen.append(r["best"])) if observe else None)
        result = ([r["best"] for r in rows], seen, pop.best_ever.zkey, (t0, time.perf_counter()))
        if out is not None:
            out.append(result)
        return result

    alone = [search(1, False)[:3], search(2, True)[:3]]
    assert len(alone[0][0]) >= 8 and alone[0][1] == [] and alone[1][1] == alone[1][0]
    outs: list[list] = [[], []]
    ticks: list[float] = []
    threads = [threading.Thread(target=search, args=(s, s == 2, o)) for s, o in zip((1, 2), outs)]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):  # pure Python: runs only while the searches let go of the GIL
        ticks.append(time.perf_counter())
    for t in threads:
        t.join()
    assert [o[0][:3] for o in outs] == alone
    # Search 1 has no observer: holding the GIL through it would leave this loop no tick well inside it.
    lo, hi = outs[0][0][3]
    inside = [t for t in ticks if lo + 0.05 < t < hi - 0.05]
    assert hi - lo > 0.2 and len(inside) > 100
