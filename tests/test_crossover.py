"""The reference crossover: SUB regions by face closure, against the overlap definition and the cap.

The face closure (:func:`mintet.reference.crossover.component`) is the
overlap-graph component of tests/overlap_oracle.py in general position, and
on degenerate input still swaps into valid children; children conserve the
parents' tets (as a multiset) and verify; the region cap is pinned at exactly
400 / 401 tets -- pairs of random peelings whose differences split into two
components, the larger of exactly 400 and 401 tets (found by a search over
seeds; the sizes are asserted, so a change in the initializers shows up as a
changed size, not as a silent loss of the case).  A stub stream makes
crossover pick an edge of the component wanted.  The compiled crossover is
compared with this one in tests/test_crossover_core.py.
"""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import cases
from mintet.points import generate, sphere
from mintet.predicates import det6_exact
from mintet.problem import prepare
from mintet.reference import flips as F
from mintet.reference.crossover import REGION_LIMIT, RegionTooLarge, component, crossover
from mintet.reference.tetra import Tetrahedralization
from mintet.reference.verify import verify
from mintet.rngs import Stream
from overlap_oracle import _EDGES, _TRIS, _overlap, overlap, overlap_component


class Stub:
    def __init__(self, *values):
        self.values = list(values)

    def random(self) -> float:
        return self.values.pop(0) if self.values else 0.0


def peelings(n: int, seed: int):
    pr = prepare(sphere(n, n))
    rng = np.random.default_rng(seed)
    return cases.random_peeling(pr, rng), cases.random_peeling(pr, rng)


def components(A, B) -> list[tuple[set, set]]:
    """All components of A \\ B, B \\ A, largest first."""
    left, out = set(A.tets - B.tets), []
    while left:
        C1, C2 = component(A, B, [min(left)])
        left -= C1
        out.append((C1, C2))
    return sorted(out, key=lambda c: (-len(c[0]) - len(c[1]), min(c[0])))


def draw_for(A, B, C1) -> float | None:
    """A uniform that makes crossover(A, B) pick an internal edge of A \\ B inside C1 (None: C1 has none)."""
    n, hull = A.problem.n, A.problem.hull.edge_codes
    edges = sorted(e for e in A.links if e not in B.links and e not in hull)
    for i, e in enumerate(edges):
        d, f = divmod(e, n)
        if any(d in t and f in t for t in C1):
            return (i + 0.5) / len(edges)
    return None


def swapped(T, out, into) -> set:
    return (T.tets - out) | into


def assert_children(x, A, B, C1, C2):
    assert x.effective
    assert x.child1.tets == swapped(A, C1, C2) and x.child2.tets == swapped(B, C2, C1)
    for c in (x.child1, x.child2):
        assert verify(c.problem, sorted(c.tets)).ok
    assert Counter(x.child1.tets) + Counter(x.child2.tets) == Counter(A.tets) + Counter(B.tets)


def assert_copies(x, A, B):
    assert not x.effective
    assert x.child1.tets == A.tets and x.child2.tets == B.tets
    assert x.child1 is not A and x.child2 is not B and x.child1.tets is not A.tets


def test_the_cap_is_400():
    assert REGION_LIMIT == 400


def test_a_region_of_exactly_400_tets_is_swapped():
    A, B = peelings(68, 14)
    comps = components(A, B)
    assert [len(a) + len(b) for a, b in comps] == [400, 5]
    (big1, big2), (small1, small2) = comps
    assert_children(crossover(A, B, Stub(draw_for(A, B, big1))), A, B, big1, big2)
    # The small one is a 2-3 region whose A side has no edge of its own: B's side has it.
    assert draw_for(A, B, small1) is None
    assert_children(crossover(B, A, Stub(draw_for(B, A, small2))), B, A, small2, small1)


def test_a_region_of_401_tets_is_not_swapped():
    A, B = peelings(66, 18)
    comps = components(A, B)
    assert [len(a) + len(b) for a, b in comps] == [401, 8]
    (big1, big2), (small1, small2) = comps
    assert_copies(crossover(A, B, Stub(draw_for(A, B, big1))), A, B)
    # Without the cap the same draw swaps it; the small region swaps under the cap.
    assert_children(crossover(A, B, Stub(draw_for(A, B, big1)), limit=None), A, B, big1, big2)
    assert_children(crossover(A, B, Stub(draw_for(A, B, small1))), A, B, small1, small2)
    # The limit counts both sides: 401 is over 400, within 401.
    with pytest.raises(RegionTooLarge):
        component(A, B, [min(big1)], limit=400)
    assert component(A, B, [min(big1)], limit=401) == (big1, big2)
    assert_children(crossover(A, B, Stub(draw_for(A, B, big1)), limit=401), A, B, big1, big2)


def test_the_whole_difference_gives_copies():
    A, B = peelings(30, 3)
    comps = components(A, B)
    assert len(comps) >= 2
    C1, C2 = comps[-1]
    child = Tetrahedralization(A.problem, swapped(A, C1, C2))
    assert verify(child.problem, sorted(child.tets)).ok
    # A and its child differ in one region only: the swap would just exchange them.
    assert components(A, child) == [(C1, C2)]
    for u in (0.0, 0.5, 0.99):
        assert_copies(crossover(A, child, Stub(u)), A, child)
        assert_copies(crossover(child, A, Stub(u)), child, A)
    # Identical parents: nothing to pick.
    assert_copies(crossover(A, A.copy(), Stub(0.5)), A, A)


def test_roles_swap_when_the_first_parent_has_no_edge_of_its_own():
    """T1 = T2 after two separate 3-2 flips: the edge is taken from T2; child1 still descends from T1."""
    pr = prepare(sphere(24, 5))
    n = pr.n
    T2 = cases.random_peeling(pr, np.random.default_rng(1))
    F.ensure_candidates(T2)
    T1 = T2.copy()
    used: set = set()
    removed = []
    for ec in sorted(T2.c32.items):
        verts = set(divmod(ec, n)) | set(T2.links[ec])
        if used & verts or not F.legal32(T1, ec):
            continue
        F.flip32(T1, ec)
        used |= verts
        removed.append(ec)
        if len(removed) == 2:
            break
    assert len(removed) == 2 and set(T1.links) < set(T2.links)
    for i, ec in enumerate(sorted(removed)):
        d, e = divmod(ec, n)
        C2, C1 = component(T2, T1, [t for t in T2.tets - T1.tets if d in t and e in t])
        x = crossover(T1, T2, Stub((i + 0.5) / 2))
        assert_children(x, T1, T2, C1, C2)
        assert x.child1.internal_edges == T1.internal_edges + 1
        assert x.child2.internal_edges == T2.internal_edges - 1


@settings(max_examples=25, deadline=None)
@given(n=st.integers(8, 22), seed=st.integers(0, 10_000), walk=st.integers(0, 25))
def test_children_are_the_parents_with_one_component_exchanged(n, seed, walk):
    pr = prepare(sphere(n, seed))
    rng = np.random.default_rng(seed)
    s = Stream(rng)
    A = cases.random_peeling(pr, rng)
    B = cases.pulling(pr, seed % n) if seed % 2 else cases.random_peeling(pr, rng)
    for T in (A, B):
        F.ensure_candidates(T)
        for _ in range(walk):
            F.mutate(T, s)
    comps = components(A, B)
    x = crossover(A, B, s)
    if not x.effective:
        assert_copies(x, A, B)
        return
    assert len(comps) >= 2
    hits = [(C1, C2) for C1, C2 in comps if x.child1.tets == swapped(A, C1, C2)]
    assert len(hits) == 1
    assert_children(x, A, B, *hits[0])
    for c in (x.child1, x.child2):
        c23, c32 = F.recompute_candidates(c)
        assert set(c.c23.items) == c23 and set(c.c32.items) == c32


def _partition_checks(A, B):
    comps = components(A, B)
    D1, D2 = A.tets - B.tets, B.tets - A.tets
    assert set().union(*[c[0] for c in comps]) == D1 and set().union(*[c[1] for c in comps]) == D2
    for (a1, a2), (b1, b2) in itertools.combinations(comps, 2):
        assert not (a1 & b1) and not (a2 & b2)
    for C1, C2 in comps:
        assert C1 and C2
        assert component(B, A, [min(C2)]) == (C2, C1)  # the same region from the other side
        for kid in (swapped(A, C1, C2), swapped(B, C2, C1)):
            v = verify(A.problem, sorted(kid))
            assert v.ok, v.reason
    return comps


@pytest.mark.parametrize("kind,k", [("cube", None), ("prism", 6), ("cuboctahedron", None), ("rhombic-dodecahedron", None)])
def test_every_component_on_degenerate_input_swaps_into_valid_children(kind, k):
    pr = prepare(generate(kind, k))
    s = Stream(np.random.default_rng(0))
    pool = [cases.pulling(pr, v, s) for v in range(0, pr.n, 3)] + [cases.random_peeling(pr, np.random.default_rng(j)) for j in range(3)]
    for T in pool:
        F.ensure_candidates(T)
        for _ in range(15):
            F.mutate(T, s)
    multi = 0
    for A, B in itertools.combinations(pool, 2):
        multi += len(_partition_checks(A, B)) > 1
    assert multi > 0 or pr.n < 8  # a prism on 6 points has too few tets for two regions


def test_every_component_in_general_position_swaps_into_valid_children():
    for seed in range(4):
        A, B = peelings(18, seed)
        _partition_checks(A, B)


def test_the_overlap_memo_answers_every_pair_as_computed_afresh():
    """overlap() caches by a pair key; over every pair of tets on 7 points no two pairs may share a key."""
    pr = prepare(sphere(7, 2))
    tets = list(itertools.combinations(range(7), 4))
    pairs = list(itertools.combinations(tets, 2))
    got = [overlap(pr.signs, s, t) for s, t in pairs]  # fills the memo, one entry per unordered pair
    assert len(pr.signs.overlap_memo) == len(pairs)
    for (s, t), g in zip(pairs, got):
        assert g == _overlap(pr.signs, s, t) == overlap(pr.signs, t, s)
    assert any(got) and not all(got)


def test_facet_triangles_join_the_region_on_the_cube():
    """Two cube tetrahedralizations that share no interior face: only the facet move (c) joins them.

    Without it the region grown from one tet stops short, and swapping it
    would leave squares covered by mismatched triangle pairs.
    """
    cube = prepare(generate("cube"))
    A = Tetrahedralization(cube, [(0, 1, 2, 4), (1, 2, 3, 7), (1, 2, 4, 7), (1, 4, 5, 7), (2, 4, 6, 7)])
    B = Tetrahedralization(cube, [(0, 1, 3, 6), (0, 1, 5, 6), (0, 2, 3, 6), (0, 4, 5, 6), (1, 3, 5, 6), (3, 5, 6, 7)])
    assert verify(cube, sorted(A.tets)).ok and verify(cube, sorted(B.tets)).ok
    for seed in sorted(A.tets):
        assert component(A, B, [seed]) == (A.tets, B.tets)
    for seed in sorted(B.tets):
        assert component(B, A, [seed]) == (B.tets, A.tets)
    for u in (0.0, 0.5, 0.99):
        assert_copies(crossover(A, B, Stub(u)), A, B)


def test_the_reference_component_honours_the_same_limit():
    A, B = peelings(30, 3)
    C1, C2 = component(A, B, [min(A.tets - B.tets)])
    size = len(C1) + len(C2)
    assert size > 2
    assert overlap_component(A, B, [min(C1)], limit=size) == (C1, C2)
    with pytest.raises(RegionTooLarge):
        overlap_component(A, B, [min(C1)], limit=size - 1)


def _separated(P, s, t) -> bool:
    """Exact separating-axis test: the closed tets s, t have disjoint interiors iff some plane weakly
    separates their vertices, and a face plane of either or a plane through an edge of each is one
    (SAT for convex polyhedra).  P: exact integer coordinates."""

    def sub(p, q):
        return (p[0] - q[0], p[1] - q[1], p[2] - q[2])

    def cross(u, v):
        return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])

    def dot(u, v):
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    S, T = [P[v] for v in s], [P[v] for v in t]
    normals = []
    for X in (S, T):
        for a, b, c in itertools.combinations(X, 3):
            normals.append(cross(sub(b, a), sub(c, a)))
    for p, q in itertools.combinations(S, 2):
        for u, w in itertools.combinations(T, 2):
            normals.append(cross(sub(q, p), sub(w, u)))
    for nv in normals:
        if nv == (0, 0, 0):
            continue
        hs, ht = [dot(nv, x) for x in S], [dot(nv, x) for x in T]
        if max(hs) <= min(ht) or max(ht) <= min(hs):
            return True
    return False


@pytest.mark.parametrize("n, seed", [(7, 3), (8, 5), (8, 11)])
def test_overlap_agrees_with_an_exact_separating_axis_test_on_every_pair(n, seed):
    """_overlap's three cases (a shared face, a shared edge, no shared vertex: the bounding boxes, then
    edge-triangle crossings) against an independent exact oracle, on every pair of 4-subsets."""
    from mintet.certificate import _exact_ints
    pr = prepare(sphere(n, seed))
    P = _exact_ints(np.asarray(pr.points, dtype=np.float64))
    tets = list(itertools.combinations(range(n), 4))
    seen = Counter()
    for s, t in itertools.combinations(tets, 2):
        want = not _separated(P, s, t)
        assert _overlap(pr.signs, s, t) == want == overlap(pr.signs, t, s), (s, t)
        seen[len(set(s) & set(t)), want] += 1
    # every case of the predicate met both ways (a shared vertex and no shared vertex included)
    for k in (0, 1, 2, 3) if n >= 8 else (1, 2, 3):  # two disjoint 4-subsets need 8 points
        assert seen[k, True] and seen[k, False], seen


# ---------------------------------------------------------------------------
# against the overlap definition
# ---------------------------------------------------------------------------


def _walk(T, stream, k):
    T = T.copy()
    for _ in range(k):
        F.mutate(T, stream)
    return T


def _parents(n, seed):
    pb = prepare(sphere(n, seed))
    rng = np.random.default_rng(seed)
    s = Stream(rng)
    pool = [cases.random_peeling(pb, rng), cases.ordered_peeling(pb, "y"), cases.pulling(pb)]
    a = _walk(pool[int(rng.integers(3))], s, int(rng.integers(0, 30)))
    b = _walk(pool[int(rng.integers(3))], s, int(rng.integers(0, 30)))
    return pb, a, b, s


@settings(max_examples=40, deadline=None)
@given(n=st.integers(6, 24), seed=st.integers(0, 10_000))
def test_crossover_children_verify_and_conserve_tets(n, seed):
    pb, a, b, s = _parents(n, seed)
    before_a, before_b = set(a.tets), set(b.tets)
    x = crossover(a, b, s)
    assert a.tets == before_a and b.tets == before_b  # parents untouched
    for child in (x.child1, x.child2):
        v = child.verify()
        assert v, v.reason
        assert child.tetrahedra == child.internal_edges + n - 3
        c23, c32 = F.recompute_candidates(child)
        F.ensure_candidates(child)  # kept if the parent kept them, else built now
        assert set(child.c23.items) == c23 and set(child.c32.items) == c32
    # The multiset union of the children equals that of the parents.
    assert Counter(x.child1.tets) + Counter(x.child2.tets) == Counter(a.tets) + Counter(b.tets)
    if x.effective:
        assert x.child1.tets not in (a.tets, b.tets) and x.child2.tets not in (a.tets, b.tets)


def test_component_is_closed_under_overlap():
    pb, a, b, s = _parents(16, 7)
    D1, D2 = a.tets - b.tets, b.tets - a.tets
    seeds = sorted(D1)[:1]
    C1, C2 = component(a, b, seeds)
    # No tet outside the component overlaps a tet inside it (brute force over all pairs).
    for t in D2 - C2:
        assert not any(overlap(pb.signs, u, t) for u in C1)
    for t in D1 - C1:
        assert not any(overlap(pb.signs, u, t) for u in C2)
    # Both sides of a component cover the same volume (exactly).
    ints = pb.hull.exact_ints
    assert sum(map(abs, det6_exact(ints, sorted(C1)))) == sum(map(abs, det6_exact(ints, sorted(C2))))


@settings(max_examples=40, deadline=None)
@given(n=st.integers(6, 26), seed=st.integers(0, 10_000))
def test_the_face_closure_is_the_overlap_component_in_general_position(n, seed):
    pb, a, b, s = _parents(n, seed)
    D1 = sorted(a.tets - b.tets)
    if not D1:
        return
    rng = np.random.default_rng(seed)
    for k in rng.choice(len(D1), min(3, len(D1)), replace=False):
        assert component(a, b, [D1[k]]) == overlap_component(a, b, [D1[k]])


def test_overlap_matches_a_geometric_witness():
    pb = prepare(sphere(12, 3))
    rng = np.random.default_rng(0)
    T1 = cases.random_peeling(pb, rng)
    T2 = cases.pulling(pb, 5)
    P = pb.points
    for s in sorted(T1.tets - T2.tets)[:6]:
        for t in sorted(T2.tets - T1.tets):
            # A random interior point of s inside t proves overlap; never seen when overlap() is False.
            w = rng.dirichlet(np.ones(4), size=300)
            q = w @ P[list(s)]
            A = np.c_[P[list(t)], np.ones(4)].T
            bary = np.linalg.solve(A, np.c_[q, np.ones(len(q))].T).T
            inside = (bary > 1e-9).all(axis=1).any()
            if inside:
                assert overlap(pb.signs, s, t)


def test_overlap_shortcuts_agree_with_the_radon_test_on_all_pairs():
    """Shared-face and shared-edge shortcuts give the same answer as the (2,3) crossing test."""
    pb = prepare(sphere(9, 3))
    sg = pb.signs

    def radon(s, t):
        for u, v in ((s, t), (t, s)):
            for i, j in _EDGES:
                d, e = u[i], u[j]
                for a, b, c in _TRIS:
                    tri = (v[a], v[b], v[c])
                    if d not in tri and e not in tri and sg.crosses(*tri, d, e):
                        return True
        return False

    tets = list(itertools.combinations(range(9), 4))
    kinds = Counter()
    for s, t in itertools.combinations(tets, 2):
        r = radon(s, t)
        assert _overlap(sg, s, t) == r, (s, t)
        kinds[(len(set(s) & set(t)), r)] += 1
    # every shortcut pattern occurs both overlapping and not, so each branch is exercised
    for k in (1, 2, 3):
        assert kinds[(k, True)] > 0 and kinds[(k, False)] > 0


@pytest.mark.parametrize("kind,n", [("cuboctahedron", None), ("prism", 10), ("rhombic-dodecahedron", None),
                                    ("truncated-octahedron", None), ("bi-umbrella", 8)])
def test_crossover_children_always_verify_on_degenerate_input(kind, n):
    pb = prepare(generate(kind, n))
    s = Stream(np.random.default_rng(2))
    pool = [cases.pulling(pb, v, s) for v in range(0, pb.n, 2)] + [cases.random_peeling(pb, np.random.default_rng(k)) for k in range(3)]
    for T in pool:  # walks with every kind of flip, so the parents' polygons are triangulated differently
        for _ in range(40):
            F.mutate(T, s)
    effective = 0
    for a, b in itertools.combinations(pool, 2):
        x = crossover(a, b, s)
        assert x.child1.verify() and x.child2.verify()
        effective += x.effective
    assert effective > 0
