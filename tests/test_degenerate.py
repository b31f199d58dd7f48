"""Degenerate polyhedra: polygonal facets, coplanar interior quadruples, 2-2 and 4-4 flips.

(Initializers, flips and crossover on degenerate solids are also among the
subjects' own tests: tests/test_initializers.py, tests/test_flips.py,
tests/test_flips_oracle.py, tests/test_crossover.py.)
"""

import itertools

import numpy as np
import pytest

import cases
from mintet.errors import InputError
from mintet.ga import GAConfig, evolve
from mintet.points import generate
from mintet.problem import prepare
from mintet.reference import flips
from mintet.reference.crossover import crossover
from mintet.reference.verify import verify
from mintet.rngs import Stream

SOLIDS = [
    ("cube", None),
    ("octahedron", None),
    ("prism", 6),
    ("prism", 10),
    ("antiprism", 8),
    ("cuboctahedron", None),
    ("truncated-tetrahedron", None),
    ("rhombic-dodecahedron", None),
]

# The known minima (tetrahedra) the issue asks for.
MINIMA = [("cube", None, 5), ("octahedron", None, 4), ("prism", 6, 3), ("prism", 10, 8), ("cuboctahedron", None, 13)]


def _neutral_sets(T):
    return set(T.c22.items), set(T.c44.items)


@pytest.mark.parametrize("kind,n", SOLIDS + [("cube-perturbed", None)])
def test_random_walks_keep_validity_and_candidate_sets(kind, n):
    X = generate("cube", None, 3, perturb=1e-3) if kind == "cube-perturbed" else generate(kind, n)
    pb = prepare(X)
    s = Stream(np.random.default_rng(7))
    T = cases.pulling(pb, 0, s)
    flips.ensure_candidates(T)
    seen = set()
    for _ in range(150):
        e0 = T.internal_edges
        kind_done = flips.mutate(T, s)
        if kind_done is None:
            break
        seen.add(kind_done)
        delta = {"23": 1, "32": -1, "22": 0, "44": 0}[kind_done]
        assert T.internal_edges == e0 + delta
        v = T.verify()
        assert v, v.reason
        c23, c32 = flips.recompute_candidates(T)
        assert set(T.c23.items) == c23 and set(T.c32.items) == c32
        if pb.degenerate:
            assert _neutral_sets(T) == flips.recompute_neutral(T)
    assert seen  # something was legal


def test_square_pyramid_only_move_is_a_2_2_flip():
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], float)
    pb = prepare(X)
    T = cases.pulling(pb, 4)
    flips.ensure_candidates(T)
    assert len(T.c23) == 0 and len(T.c32) == 0
    assert len(T.c22) == 1 and len(T.c44) == 0
    before = set(T.tets)
    flips.flip22(T, T.c22.items[0])
    assert T.verify() and T.tetrahedra == 2 and set(T.tets) != before
    # and back
    flips.flip22(T, T.c22.items[0])
    assert set(T.tets) == before


def test_octahedron_only_move_is_a_4_4_flip():
    pb = prepare(generate("octahedron"))
    T = cases.pulling(pb, 0)
    flips.ensure_candidates(T)
    assert T.internal_edges == 1
    assert len(T.c23) == 0 and len(T.c32) == 0 and len(T.c22) == 0
    assert len(T.c44) == 1
    axis = T.internal_edge_list()
    flips.flip44(T, T.c44.items[0])
    assert T.verify() and T.tetrahedra == 4
    assert T.internal_edge_list() != axis


@pytest.mark.parametrize("kind,n,minimum", MINIMA)
def test_ga_reaches_the_known_minima(kind, n, minimum):
    # At the paper's budget (20 n generations: 240 for the cuboctahedron) a seed
    # can still be one tet short: measured 116 of 120 seeds (0-119) on the cuboctahedron,
    # 60 of 60 on each of the other four; the four misses reach 13 by 960 generations.
    pb = prepare(generate(kind, n))
    results = [evolve(pb, GAConfig(), seed=seed) for seed in range(5)]
    for r in results:
        assert verify(pb, r.best.tet_array()) and r.tetrahedra >= minimum
    assert sum(r.tetrahedra == minimum for r in results) >= 4


def _rings(rings: int = 16, seed: int = 5) -> np.ndarray:
    """Two poles and rings of 4 random points at equal z: n > 60, a simplicial hull, coplanar rings inside."""
    rng = np.random.default_rng(seed)
    pts = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]
    for z in np.linspace(-0.9, 0.9, rings):
        r = np.sqrt(1 - z * z)
        pts += [[r * np.cos(t), r * np.sin(t), z] for t in rng.uniform(0, 2 * np.pi, 4)]
    return np.array(pts)


def test_crossover_children_verify_with_unscanned_coplanar_points():
    # n = 66 > the coplanarity scan's limit: the hull is simplicial, the rings are
    # coplanar inside, and Problem takes it for general position (no 4-4 flips).
    pb = prepare(_rings())
    assert pb.n > pb.COPLANAR_SCAN_MAX_N and not pb.hull.degenerate and not pb.degenerate
    r = evolve(pb, GAConfig(generations=60, crossover_rate=0.5, check="all"), seed=3)
    assert verify(pb, r.best.tet_array())
    s = Stream(np.random.default_rng(4))
    pool = [cases.pulling(pb, v, s) for v in range(0, pb.n, 11)]
    for a, b in itertools.combinations(pool, 2):
        x = crossover(a, b, s)
        assert x.child1.verify() and x.child2.verify()


@pytest.mark.parametrize(
    "extra,needle",
    [([[0.5, 0.0, 0.0]], "point 8"), ([[0.5, 0.5, 0.0]], "point 8"), ([[0.5, 0.5, 0.5]], "8")],
)
def test_points_on_edges_facets_or_inside_are_named(extra, needle):
    X = np.vstack([generate("cube"), extra])
    with pytest.raises(InputError) as info:
        prepare(X)
    assert needle in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("kind,n", [("cube", None), ("prism", 10), ("cuboctahedron", None), ("antiprism", 8),
                                    ("truncated-tetrahedron", None), ("rhombic-dodecahedron", None)])
def test_solve_and_exact_agree_from_the_command_line(kind, n, tmp_path):
    """What a user types: gen, then solve and exact; both outputs verify and have the same size."""
    import json

    from click.testing import CliRunner

    from mintet.cli.main import cli as main

    pts, run = str(tmp_path / "p.csv"), CliRunner()
    r = run.invoke(main, ["gen", kind, "-o", pts] + ([] if n is None else ["--n", str(n)]))
    assert r.exit_code == 0, r.output
    sizes = []
    for cmd in (["solve", pts, "--seed", "3"], ["exact", pts]):
        out = str(tmp_path / f"{cmd[0]}.json")
        r = run.invoke(main, cmd + ["-o", out])
        assert r.exit_code == 0, r.output
        assert run.invoke(main, ["verify", pts, out]).exit_code == 0
        sizes.append(len(json.load(open(out))["tets"]))
    assert "certified" in r.output
    assert sizes[0] == sizes[1]
