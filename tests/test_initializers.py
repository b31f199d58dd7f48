"""Initial tetrahedralizations: the tool's compiled initializers and the reference placing and pulling.

Placing (random and ordered peeling) and pulling, checked by the exact
certificate, Euler's t = e + n - 3 and the pulling count 2n - 4 - deg(v); the
compiled placing against the reference beneath-beyond, order by order; the
tool's chromosomes hold the reference construction's tets; the initial
populations cycle as documented.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cases
from cases import (
    KINDS,
    SLOW_OK,
    assert_candidates_fresh,
    assert_incidence_consistent,
    assert_valid,
    assert_valid_compiled,
    frac_orient,
    internal_edges_from_tets,
    problem_of,
    problems,
    rng,
    seeds,
    sizes,
    stream,
    tets_of,
)
from mintet import _core
from mintet import initializers as I
from mintet.chromosome import core_problem, placing_tets as compiled_placing
from mintet.errors import InputError
from mintet.initializers import initial_population
from mintet.points import generate, sphere
from mintet.problem import prepare
from mintet.reference import flips as F
from mintet.reference.placing import beneath_beyond
from mintet.reference.tetra import Tetrahedralization
from mintet.reference.verify import verify
from mintet.rngs import Stream

DEGENERATE_SOLIDS = [
    ("cube", None), ("octahedron", None), ("prism", 6), ("prism", 10), ("antiprism", 8), ("cuboctahedron", None),
    ("truncated-tetrahedron", None), ("rhombic-dodecahedron", None),
]


def pulling_count(pr, v) -> int:
    """Tets of the cone from v: 2n - 4 - deg(v) on simplicial hulls, sum of (k - 2) over k-gons without v."""
    polys = getattr(pr.hull, "polygons", None) or [tuple(f) for f in pr.hull.facets.tolist()]
    return sum(len(p) - 2 for p in polys if v not in p)


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_initializers_verify(pr, seed):
    """Every initializer's tets pass the certificate and obey Euler, and the tool's compiled
    chromosomes hold exactly the reference construction's tets."""
    n = pr.n
    results = {}
    for s in (seed, seed + 1, seed + 2):
        results[f"rp{s}"] = (I.random_peeling(pr, np.random.default_rng(s)), cases.random_peeling(pr, np.random.default_rng(s)))
    results["rp-stream"] = (I.random_peeling(pr, stream(seed)), cases.random_peeling(pr, stream(seed)))
    for axis, desc in I.AXIS_ORDERS:
        results[f"op{axis}{desc}"] = (I.ordered_peeling(pr, axis, desc), cases.ordered_peeling(pr, axis, desc))
    results["pulling"] = (I.pulling(pr), cases.pulling(pr))
    try:
        C = I.delaunay(pr)
        results["delaunay"] = (C, Tetrahedralization(pr, C.tet_array()))
    except InputError:
        pass  # allowed: delaunay reports only certified output
    for name, (C, T) in results.items():
        v = T.verify()
        assert v.ok, (name, v.reason)
        assert verify(pr, sorted(T.tets)).ok
        assert T.tetrahedra == T.internal_edges + n - 3, name  # Euler
        assert T.internal_edges == internal_edges_from_tets(pr, T.tets), name
        assert_incidence_consistent(T)
        assert tets_of(C) == sorted(T.tets), name
        assert (C.tetrahedra, C.internal_edges) == (T.tetrahedra, T.internal_edges), name
    # placing with the same order twice is deterministic
    assert cases.random_peeling(pr, np.random.default_rng(seed)).tets == results[f"rp{seed}"][1].tets


@settings(database=None, max_examples=25, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_pulling_count(pr, seed):
    n = pr.n
    deg = pr.hull.degree
    simplicial = all(len(p) == 3 for p in getattr(pr.hull, "polygons", ()))
    apexes = range(n) if n <= 14 else random.Random(seed).sample(range(n), 6) + [I.max_degree_vertex(pr)]
    for v in apexes:
        T = cases.pulling(pr, v)
        assert T.tetrahedra == pulling_count(pr, v)
        if simplicial:
            assert T.tetrahedra == 2 * n - 4 - int(deg[v])
        assert all(v in t for t in T.tets)
        assert_valid(T)
    # the default apex has maximum degree
    assert int(deg[I.max_degree_vertex(pr)]) == int(deg.max())
    if simplicial:
        assert I.pulling(pr).tetrahedra == cases.pulling(pr).tetrahedra == 2 * n - 4 - int(deg.max())
    order = I.pulling_order(pr)
    assert sorted(order) == list(range(n))
    assert [int(deg[v]) for v in order] == sorted((int(x) for x in deg), reverse=True)


@settings(database=None, max_examples=20, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_ordered_peeling_is_placing_in_coordinate_order(pr, seed):
    """OP inserts by one coordinate (ties by the next ones): compare with an explicit sort."""
    P = pr.points
    for axis, desc in I.AXIS_ORDERS:
        k = "xyz".index(axis)
        sign = -1.0 if desc else 1.0
        order = sorted(range(pr.n), key=lambda i: (sign * P[i, k], sign * P[i, (k + 1) % 3], sign * P[i, (k + 2) % 3], i))
        assert cases.ordered_peeling(pr, axis, desc).tets == cases.placing(pr, order).tets, (axis, desc)
        assert tets_of(I.ordered_peeling(pr, axis, desc)) == tets_of(I.placing(pr, order))
    rng = np.random.default_rng(seed)
    assert cases.random_peeling(pr, rng).tets == cases.placing(pr, np.random.default_rng(seed).permutation(pr.n)).tets
    with pytest.raises(InputError):
        I.ordered_peeling(pr, "w")


@settings(database=None, max_examples=15, **SLOW_OK)
@given(n=sizes, seed=seeds, data=st.data())
def test_beneath_beyond_names_a_point_that_is_not_a_vertex(n, seed, data):
    P = sphere(n, seed)
    tets, facets = beneath_beyond(P, np.random.default_rng(seed).permutation(n))
    assert len(tets) >= n - 3 and len(facets) == 2 * n - 4
    i = data.draw(st.integers(0, n))
    Q = np.insert(P, i, P.mean(axis=0), axis=0)
    order = [j for j in range(n + 1) if j != i] + [i]  # the interior point comes last: it sees no facet
    with pytest.raises(InputError, match=rf"\b{i}\b"):
        beneath_beyond(Q, order)


ROTATABLE = ["cube", "octahedron", "cuboctahedron", "rhombic-dodecahedron", "icosahedron", "truncated-octahedron"]


@settings(database=None, max_examples=12, **SLOW_OK)
@given(name=st.sampled_from(ROTATABLE), seed=seeds)
def test_rotated_solids_are_exactly_handled(name, seed):
    """A rotated solid: its coplanar quadruples become nearly (not exactly) coplanar after rounding.

    Every corner stays a vertex, so prepare must accept it; which quadrilaterals stayed flat
    and which folded is decided by exact signs only, and every initializer and flip must verify.
    """
    from scipy.spatial.transform import Rotation

    rot = Rotation.random(random_state=seed).as_matrix()
    P = generate(name) @ rot.T + np.random.default_rng(seed).uniform(-3, 3, 3)
    pr = prepare(P)
    assert pr.n == len(P)
    for poly in pr.hull.polygons:  # facets are exactly flat and exactly supporting
        for q in range(pr.n):
            if q not in poly:
                assert frac_orient(P[poly[0]], P[poly[1]], P[poly[2]], P[q]) < 0
        for q in poly[3:]:
            assert frac_orient(P[poly[0]], P[poly[1]], P[poly[2]], P[q]) == 0
    Ts = [cases.random_peeling(pr, np.random.default_rng(seed)), cases.ordered_peeling(pr, *I.AXIS_ORDERS[seed % 6])]
    Ts += [cases.pulling(pr, v) for v in range(0, pr.n, 3)]
    for T in Ts:
        assert_valid(T)
    T = Ts[0]
    F.ensure_candidates(T)
    s = stream(seed)
    for _ in range(25):
        if F.mutate(T, s) is None:
            break
        assert_valid(T)
    assert_candidates_fresh(T)


@pytest.mark.parametrize("kind", KINDS)
def test_pulling_every_vertex_small(kind):
    for n in (5, 6, 7, 9, 12):
        pr = problem_of(kind, n, 3)
        assert len(pr.hull.facets) == 2 * n - 4
        assert int(pr.hull.degree.sum()) == 2 * (3 * n - 6)
        for v in range(n):
            T = cases.pulling(pr, v)
            assert T.tetrahedra == 2 * n - 4 - int(pr.hull.degree[v])
            assert_valid(T)


def test_pulling_bad_apex():
    pr = problem_of("sphere", 10, 0)
    for v in (-1, 10):
        with pytest.raises(InputError):
            cases.pulling(pr, v)


def test_bi_umbrella_structure():
    for k in (4, 7, 20):
        pr = problem_of("bi-umbrella", k + 2, 1)
        T = Tetrahedralization(pr, [(0, 1, 2 + i, 2 + (i + 1) % k) for i in range(k)])
        assert_valid(T)
        assert T.internal_edges == 1 and T.tetrahedra == k


def test_stacked_polytope_has_a_degree_three_vertex_to_pull():
    """Pulling from the last stacked vertex (degree 3) of a small stacked polytope removes it cleanly."""
    for n in (5, 6, 8):
        pr = problem_of("stacked", n, 0)
        assert int(pr.hull.degree.min()) == 3
        v = int(np.argmin(pr.hull.degree))
        assert cases.pulling(pr, v).tetrahedra == 2 * n - 7


@settings(database=None, max_examples=40, **SLOW_OK)
@given(pr=problems(), seed=seeds)
def test_core_placing_equals_beneath_beyond(pr, seed):
    order = np.random.default_rng(seed).permutation(pr.n)
    ref = sorted(tuple(sorted(t)) for t in beneath_beyond(pr.points, order)[0])
    got = sorted(map(tuple, compiled_placing(pr, order).tolist()))
    assert got == ref


def test_core_placing_refuses_bad_orders_and_points():
    pr = problem_of("sphere", 10, 0)
    cp = core_problem(pr)
    with pytest.raises(ValueError, match="every point once"):
        _core.placing(cp, np.arange(9))
    with pytest.raises(ValueError, match="every point once"):
        _core.placing(cp, np.array([0, 0, 1, 2, 3, 4, 5, 6, 7, 8]))
    # A point inside the hull of the others is named.
    P = np.vstack([pr.points, [[0.0, 0.0, 0.0]]])
    inner = _core.Problem(P, [], [], [], False)
    with pytest.raises(ValueError, match="point 10 is not a vertex"):
        _core.placing(inner, np.arange(11))


@pytest.mark.parametrize("kind,n", DEGENERATE_SOLIDS)
def test_initializers_verify_on_solids(kind, n):
    pb = prepare(generate(kind, n))
    assert pb.hull.degenerate or pb.degenerate
    s = Stream(np.random.default_rng(0))
    for T in [I.pulling(pb, v, s) for v in range(pb.n)] + [I.random_peeling(pb, np.random.default_rng(k)) for k in range(5)] + [
        I.ordered_peeling(pb, a) for a in "xyz"
    ]:
        assert_valid_compiled(pb, T)


def test_pulling_counts_polygon_triangles():
    pb = prepare(generate("cube"))
    # Pulling from a cube corner cones to the 3 squares not containing it: 3 * 2 tets.
    assert all(I.pulling(pb, v).tetrahedra == 6 for v in range(8))


def test_initial_population_cycles_and_counts_distinct():
    pb = prepare(sphere(20, 1))
    s = Stream(np.random.default_rng(0))
    op = initial_population(pb, "op", 12, s)
    # Six orderings (x, y, z, each both ways), repeated: six distinct members, member i + 6 = member i.
    assert len({T.zkey for T in op}) == 6 and all(op[i] is op[i + 6] for i in range(6))
    assert [tets_of(T) for T in op[:6]] == [sorted(cases.ordered_peeling(pb, *key).tets) for key in I.AXIS_ORDERS]
    pu = initial_population(pb, "pulling", 5, s)
    deg = pb.hull.degree
    assert [T.tetrahedra for T in pu] == sorted(T.tetrahedra for T in pu)  # highest degree first
    assert pu[0].tetrahedra == 2 * 20 - 4 - deg.max()
    pop = _core.Population(op, rng(0))
    assert pop.stats()["distinct"] == len({frozenset(tets_of(T)) for T in pop.members}) == 6
    # rp draws a fresh order per member from the stream; on a degenerate hull pulling draws its facets' triangles
    rp = initial_population(pb, "rp", 3, Stream(np.random.default_rng(4)))
    orders = np.random.default_rng(4)
    assert [tets_of(T) for T in rp] == [sorted(cases.random_peeling(pb, orders).tets) for _ in range(3)]
    cube = prepare(generate("cube"))
    pulls = initial_population(cube, "pulling", 8, Stream(np.random.default_rng(5)))
    draws = Stream(np.random.default_rng(5))
    assert [tets_of(T) for T in pulls] == [sorted(cases.pulling(cube, v, draws).tets) for v in I.pulling_order(cube)]
    assert len({T.zkey for T in initial_population(pb, "pulling", 3, s, offset=2)}) == 3
    with pytest.raises(InputError, match="unknown initializer"):
        initial_population(pb, "delaunay", 2, s)


def test_baselines_by_name():
    pr = problem_of("sphere", 20, 3)
    assert tets_of(I.baseline(pr, "rp", 7)) == sorted(cases.random_peeling(pr, np.random.default_rng(7)).tets)
    assert tets_of(I.baseline(pr, "op")) == sorted(cases.ordered_peeling(pr, "x").tets)
    assert tets_of(I.baseline(pr, "pulling")) == sorted(cases.pulling(pr).tets)
    assert_valid_compiled(pr, I.baseline(pr, "delaunay"))
    # Qhull cannot scale coordinates near 1e300 or 1e-300; it is given them at unit scale.
    for k in (-1000, 1000):
        big = prepare(np.ldexp(pr.points, k))
        assert_valid_compiled(big, I.baseline(big, "delaunay"))
    with pytest.raises(InputError, match="unknown baseline method 'peel'"):
        I.baseline(pr, "peel")


def test_the_baseline_command_writes_a_verified_result(tmp_path):
    import json

    from click.testing import CliRunner

    from mintet.cli.main import cli
    from mintet.points import write_points

    pts = str(tmp_path / "p.csv")
    write_points(pts, sphere(16, 2))
    pr = prepare(sphere(16, 2))
    for method in I.BASELINES:
        out = str(tmp_path / f"{method}.json")
        r = CliRunner().invoke(cli, ["baseline", pts, "--method", method, "--seed", "3", "-o", out])
        assert r.exit_code == 0 and "verified" in r.output, r.output
        data = json.load(open(out))
        assert verify(pr, data["tets"]) and data["tets"] == I.baseline(pr, method, 3).tet_array().tolist()
        assert data["tetrahedra"] == len(data["tets"]) == data["internal_edges"] + 16 - 3
