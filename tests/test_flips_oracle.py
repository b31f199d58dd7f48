"""The reference flips pinned against the verify oracle (the companion of tests/test_flips.py).

For every place a flip could apply -- a face in two tets (2-3), an edge in
three tets (3-2), two boundary triangles on one edge under one apex (2-2), an
edge in four tets whose opposite link vertices are coplanar with it (4-4) --
:func:`oracle` builds the flipped tet list by hand and asks
:func:`mintet.reference.verify.verify`, knowing nothing of the flips; the kept
sets must equal its sets after every flip, and ``mutate`` must honour p32, the
ranking and the neutral share exactly (a stub stream feeds it chosen uniforms).
The compiled flips are compared with these in tests/test_flips_core.py.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import cases
from mintet.hull import edge_code, face_code
from mintet.points import bi_umbrella, generate, sphere, stacked
from mintet.problem import prepare
from mintet.reference import flips as F
from mintet.reference.crossover import component
from mintet.reference.tetra import IndexedSet, Tetrahedralization
from mintet.reference.verify import verify
from mintet.rngs import Stream

# ---------------------------------------------------------------------------
# pinned against the verify oracle
# ---------------------------------------------------------------------------


class Stub:
    """A stream that returns the given uniforms in order (then 0.0)."""

    def __init__(self, *values):
        self.values = list(values)

    def random(self) -> float:
        return self.values.pop(0) if self.values else 0.0


def _s(*v):
    return tuple(sorted(v))


def _valid_after(T, old, new) -> bool:
    tets = (T.tets - set(old)) | set(new)
    return len(tets) == len(T.tets) - len(old) + len(new) and verify(T.problem, sorted(tets)).ok


def oracle(T) -> dict[str, set[int]]:
    """The legal flips of T, each found by building the flipped list and verifying it."""
    pr, n = T.problem, T.problem.n
    by_face: dict[tuple, list] = {}
    by_edge: dict[tuple, list] = {}
    for t in T.tets:
        for f in itertools.combinations(t, 3):
            by_face.setdefault(f, []).append(t)
        for e in itertools.combinations(t, 2):
            by_edge.setdefault(e, []).append(t)
    out = {"23": set(), "32": set(), "22": set(), "44": set()}
    for (a, b, c), ts in by_face.items():
        if len(ts) == 2:
            d, e = (next(v for v in t if v not in (a, b, c)) for t in ts)
            if _valid_after(T, ts, [_s(a, b, d, e), _s(b, c, d, e), _s(a, c, d, e)]):
                out["23"].add(face_code(n, a, b, c))
    for (d, e), ts in by_edge.items():
        link = sorted({v for t in ts for v in t} - {d, e})
        if len(ts) == 3 and len(link) == 3:
            a, b, c = link
            if _valid_after(T, ts, [_s(a, b, c, d), _s(a, b, c, e)]):
                out["32"].add(edge_code(n, d, e))
        if len(ts) == 2 and len(link) == 3:  # a boundary edge a-c under one apex x: 2-2
            a, c = d, e
            x = next(v for v in link if all(v in t for t in ts))
            b, dd = (v for v in link if v != x)
            if _valid_after(T, ts, [_s(a, b, dd, x), _s(b, c, dd, x)]):
                out["22"].add(edge_code(n, a, c))
        if len(ts) == 4 and len(link) == 4:
            a, c = d, e
            o = pr.signs.orient
            for p, q in itertools.combinations(link, 2):
                if any(p in t and q in t for t in ts) or o(a, c, p, q) != 0:
                    continue  # neighbours in the link cycle, or not coplanar with a-c
                x, y = (v for v in link if v not in (p, q))
                if _valid_after(T, ts, [_s(p, q, x, a), _s(p, q, x, c), _s(p, q, y, a), _s(p, q, y, c)]):
                    out["44"].add(edge_code(n, a, c))
    return out


def kept(T) -> dict[str, set[int]]:
    sets = {"23": T.c23, "32": T.c32, "22": T.c22, "44": T.c44}
    out = {}
    for k, s in sets.items():
        if s is None:
            out[k] = set()
            continue
        assert len(s.items) == len(set(s.items)) and s.pos == {x: i for i, x in enumerate(s.items)}
        out[k] = set(s.items)
    return out


def problem(name):
    if name.startswith("sphere"):
        return prepare(sphere(int(name[6:]), 1))
    if name.startswith("stacked"):
        return prepare(stacked(int(name[7:]), 2))
    if name.startswith("umbrella"):
        return prepare(bi_umbrella(int(name[8:]), 0))
    if name == "pyramid":
        return prepare(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], float))
    kind, _, k = name.partition("-")
    return prepare(generate(kind, int(k) if k else None))


SMALL = ["sphere8", "sphere11", "stacked9", "umbrella5", "pyramid", "cube", "octahedron", "prism-6", "cuboctahedron"]


@pytest.mark.parametrize("name", SMALL)
def test_every_candidate_flip_keeps_the_sets_equal_to_the_oracle(name):
    """From a few starts: after each single flip of each candidate, the kept sets are the oracle's."""
    pr = problem(name)
    rng = np.random.default_rng(5)
    starts = [cases.pulling(pr, 0, Stream(rng)), cases.random_peeling(pr, rng)]
    s = Stream(np.random.default_rng(6))
    W = starts[1].copy()
    F.ensure_candidates(W)
    for _ in range(6):  # one more start a few flips away
        F.mutate(W, s)
    starts.append(W)
    apply = {"23": F.flip23, "32": F.flip32, "22": F.flip22, "44": F.flip44}
    delta = {"23": 1, "32": -1, "22": 0, "44": 0}
    flipped = set()
    for T0 in starts:
        F.ensure_candidates(T0)
        assert kept(T0) == oracle(T0)
        for kind, cands in kept(T0).items():
            for x in sorted(cands):
                T = T0.copy()
                F.ensure_candidates(T)
                apply[kind](T, x)
                assert T.internal_edges == T0.internal_edges + delta[kind]
                assert verify(pr, sorted(T.tets)).ok
                assert kept(T) == oracle(T), (name, kind, x)
                flipped.add(kind)
    assert flipped and (name[:6] not in ("sphere", "stacke") or flipped == {"23", "32"})


def test_fresh_sets_are_in_canonical_order():
    pr = problem("sphere11")
    T = cases.random_peeling(pr, np.random.default_rng(2))
    F.ensure_candidates(T)
    assert T.c23.items == sorted(T.c23.items) and T.c32.items == sorted(T.c32.items)
    assert T.c23 and T.c32 and T.c22 is None and T.c44 is None  # general position: no neutral sets
    C = prepare(generate("cuboctahedron"))
    U = cases.pulling(C, 0, Stream(np.random.default_rng(0)))
    F.ensure_candidates(U)
    assert U.c22.items == sorted(U.c22.items) and U.c44.items == sorted(U.c44.items)
    # ensure_candidates keeps sets that exist: it does not rebuild them.
    T.c23 = IndexedSet(reversed(T.c23.items))
    order = list(T.c23.items)
    F.ensure_candidates(T)
    assert T.c23.items == order


def test_bipyramid_sets_exactly():
    pr = prepare(np.array([[1, 0, 0], [-0.5, 0.8, 0], [-0.5, -0.8, 0.1], [0, 0, 1], [0.1, 0, -1]], float))
    n = pr.n
    T = Tetrahedralization(pr, [(0, 1, 2, 3), (0, 1, 2, 4)])
    F.ensure_candidates(T)
    assert kept(T) == {"23": {face_code(n, 0, 1, 2)}, "32": set(), "22": set(), "44": set()}
    F.flip23(T, face_code(n, 0, 1, 2))
    assert T.tets == {(0, 1, 3, 4), (1, 2, 3, 4), (0, 2, 3, 4)}
    assert kept(T) == {"23": set(), "32": {edge_code(n, 3, 4)}, "22": set(), "44": set()}
    assert sorted(T.links[edge_code(n, 3, 4)]) == [0, 1, 2]
    F.flip32(T, edge_code(n, 3, 4))
    assert T.tets == {(0, 1, 2, 3), (0, 1, 2, 4)}
    assert kept(T)["23"] == {face_code(n, 0, 1, 2)} and not T.c32
    # A hull edge with three tets around it is never a 3-2 candidate; a hull facet never a 2-3 one.
    assert not F.legal32(T, edge_code(n, 0, 1)) and not F.legal23(T, face_code(n, 0, 1, 3))
    assert not F.legal23(T, face_code(n, 0, 3, 4)) and not F.legal32(T, edge_code(n, 3, 4))  # absent ones


def test_a_non_crossing_face_is_not_a_2_3_candidate():
    """Apexes on opposite sides of an interior face whose segment misses the triangle: no 2-3 flip."""
    pr = problem("sphere11")
    for seed in range(30):
        T = cases.random_peeling(pr, np.random.default_rng(seed))
        F.ensure_candidates(T)
        inner = [f for f, ap in T.faces.items() if len(ap) == 2]
        if len(inner) > len(T.c23) and len(T.links) > len(T.c32):
            break
    assert any(f not in T.c23 for f in inner)  # both kinds of interior face occur
    for f in inner:
        assert (f in T.c23) == F.legal23(T, f)
    o = oracle(T)
    assert {f for f in inner if F.legal23(T, f)} == o["23"]
    assert {e for e in T.links if F.legal32(T, e)} == o["32"]


def test_square_pyramid_and_octahedron_neutral_sets_exactly():
    pr = problem("pyramid")  # 0..3 the square base, 4 the apex
    n = pr.n
    T = Tetrahedralization(pr, [(0, 1, 2, 4), (0, 2, 3, 4)])
    F.ensure_candidates(T)
    assert kept(T) == {"23": set(), "32": set(), "22": {edge_code(n, 0, 2)}, "44": set()}
    assert F.mutate(T, Stub(0.99, 0.99)) == "22"  # the only move, whatever the draw
    assert T.tets == {(0, 1, 3, 4), (1, 2, 3, 4)}
    assert kept(T)["22"] == {edge_code(n, 1, 3)}
    O = prepare(np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float))
    m = O.n
    T = Tetrahedralization(O, [(0, 1, 4, 5), (1, 2, 4, 5), (2, 3, 4, 5), (0, 3, 4, 5)])  # axis 4-5
    F.ensure_candidates(T)
    assert kept(T) == {"23": set(), "32": set(), "22": set(), "44": {edge_code(m, 4, 5)}}
    assert F.mutate(T, Stub(0.99, 0.99)) == "44"
    # Both other axes are legal; the one through the smallest link vertex (0, and 2 opposite it) is taken.
    assert T.tets == {(0, 1, 2, 4), (0, 1, 2, 5), (0, 2, 3, 4), (0, 2, 3, 5)}
    assert kept(T) == {"23": set(), "32": set(), "22": set(), "44": {edge_code(m, 0, 2)}}
    assert oracle(T)["44"] == {edge_code(m, 0, 2)}


def test_cube_pullings_match_the_oracle():
    pr = problem("cube")
    seen = 0
    for v in range(8):
        T = cases.pulling(pr, v, Stream(np.random.default_rng(v)))
        F.ensure_candidates(T)
        assert kept(T) == oracle(T)
        seen += len(T.c22)
    assert seen > 0
    assert F._split22(T, 0) is None and F._split44(T, 0) is None  # edge code 0 is no edge


@pytest.mark.parametrize("name", ["sphere11", "cuboctahedron", "prism-6"])
def test_random_walks_match_the_oracle(name):
    pr = problem(name)
    T = cases.random_peeling(pr, np.random.default_rng(3))
    F.ensure_candidates(T)
    s = Stream(np.random.default_rng(4))
    for k in range(25):
        kind = F.mutate(T, s, p32=0.4, ranking=k % 2 == 1)
        assert kind is not None
        assert kept(T) == oracle(T)


def _both(name, seed=0):
    """A state with both 2-3 and 3-2 candidates."""
    pr = problem(name)
    for s in range(seed, seed + 50):
        T = cases.random_peeling(pr, np.random.default_rng(s))
        F.ensure_candidates(T)
        if len(T.c23) >= 2 and len(T.c32) >= 2:
            return T
    raise AssertionError("no state with both kinds")


def test_mutate_p32_threshold_exactly():
    T0 = _both("sphere11")
    for u, p32, want in ((0.49, 0.5, "32"), (0.5, 0.5, "23"), (0.0, 0.0, "23"), (0.99, 1.0, "32"), (0.2, 0.3, "32"),
                         (0.3, 0.3, "23")):
        T = T0.copy()
        assert F.mutate(T, Stub(u, 0.0), p32=p32) == want
    # The default share is one half.
    assert F.mutate(T0.copy(), Stub(0.49, 0.0)) == "32" and F.mutate(T0.copy(), Stub(0.5, 0.0)) == "23"


def test_mutate_falls_back_to_the_other_kind_and_to_none():
    U = _both("sphere11")
    U.c32 = IndexedSet()
    assert F.mutate(U.copy(), Stub(0.0, 0.0), p32=1.0) == "23"
    U = _both("sphere11")
    U.c23 = IndexedSet()
    assert F.mutate(U.copy(), Stub(0.99, 0.0), p32=0.0) == "32"
    U.c32 = IndexedSet()
    before = set(U.tets)
    assert F.mutate(U, Stub(0.5, 0.5), p32=0.5) is None and U.tets == before


def test_mutate_random_and_ranked_pick_exactly():
    T0 = _both("sphere11")
    n = T0.problem.n
    deg = T0.degree
    for kind, p32 in (("23", 0.0), ("32", 1.0)):
        items = list((T0.c23 if kind == "23" else T0.c32).items)
        for u in (0.0, 0.37, 0.999):
            T = T0.copy()
            assert F.mutate(T, Stub(0.5, u), p32=p32) == kind
            x = items[int(u * len(items))]
            assert F.choose_random(T0.c23 if kind == "23" else T0.c32, Stub(u)) == x
            if kind == "23":
                d, e = T0.faces[x]
                assert edge_code(n, d, e) in T.links and x not in T.faces
            else:
                assert x not in T.links
        # Ranked: the extreme score, ties broken by the sorted key, the draw picking among the ties.
        if kind == "23":
            score = {x: deg[T0.faces[x][0]] + deg[T0.faces[x][1]] for x in items}
            top = sorted(x for x in items if score[x] == max(score.values()))
        else:
            score = {x: deg[x // n] + deg[x % n] for x in items}
            top = sorted(x for x in items if score[x] == min(score.values()))
        for u in (0.0, 0.999):
            assert F.choose_ranked(T0, kind, Stub(u)) == top[int(u * len(top))]
            T = T0.copy()
            assert F.mutate(T, Stub(0.5, u), p32=p32, ranking=True) == kind
            R = T0.copy()
            getattr(F, "flip" + kind)(R, top[int(u * len(top))])
            assert R.tets == T.tets


def test_ranking_changes_the_flip_taken():
    """Somewhere the ranked choice differs from the uniform one for the same draw (else ranking did nothing)."""
    differs = 0
    for seed in range(10):
        T0 = _both("sphere11", seed * 50)
        for p32 in (0.0, 1.0):
            a, b = T0.copy(), T0.copy()
            F.mutate(a, Stub(0.5, 0.3), p32=p32, ranking=False)
            F.mutate(b, Stub(0.5, 0.3), p32=p32, ranking=True)
            differs += a.tets != b.tets
    assert differs >= 3


def test_neutral_share_and_choice_exactly():
    pr = problem("cuboctahedron")
    for seed in range(40):
        T0 = cases.pulling(pr, seed % pr.n, Stream(np.random.default_rng(seed)))
        F.ensure_candidates(T0)
        s = Stream(np.random.default_rng(seed))
        for _ in range(seed % 7):
            F.mutate(T0, s)
        if T0.c22 and T0.c44 and (T0.c23 or T0.c32):
            break
    else:
        raise AssertionError("no state with every kind of candidate")
    assert F.P_NEUTRAL == 0.3
    k22, k44 = len(T0.c22), len(T0.c44)
    # Below the share: a neutral flip; the second draw indexes c22 then c44.
    for u2, kind, x in ((0.0, "22", T0.c22.items[0]), ((k22 - 0.5) / (k22 + k44), "22", T0.c22.items[k22 - 1]),
                        ((k22 + 0.01) / (k22 + k44), "44", T0.c44.items[0]), (0.999, "44", T0.c44.items[-1])):
        T = T0.copy()
        assert F.mutate(T, Stub(0.29, u2)) == kind
        R = T0.copy()
        getattr(F, "flip" + kind)(R, x)
        assert T.tets == R.tets
    # At or above the share: a 2-3 or 3-2 flip.
    for u in (0.3, 0.9):
        assert F.mutate(T0.copy(), Stub(u, 0.5, 0.0)) in ("23", "32")
    # General position has no neutral draw: the first uniform decides the kind directly.
    T = _both("sphere11")
    assert F.mutate(T, Stub(0.1, 0.0)) == "32"


def test_refresh_tets_and_refresh_after_a_hand_made_flip():
    for name in ("sphere11", "cuboctahedron"):
        pr = problem(name)
        n = pr.n
        T = cases.random_peeling(pr, np.random.default_rng(8))
        F.ensure_candidates(T)
        for fc in sorted(T.c23.items)[:4]:
            U = T.copy()
            d, e = U.faces[fc]
            a, r = divmod(fc, n * n)
            b, c = divmod(r, n)
            old = [_s(a, b, c, d), _s(a, b, c, e)]
            new = [_s(a, b, d, e), _s(b, c, d, e), _s(a, c, d, e)]
            for t in new:
                U.add_tet(t)
            for t in old:
                U.remove_tet(t)
            V = U.copy()
            F.refresh_tets(U, old + new)
            assert kept(U) == oracle(U)
            F.refresh(V, (a, b, c, d, e))
            assert kept(V) == oracle(V)
        # refresh_tets on a tetrahedralization without kept sets leaves them unbuilt.
        W = Tetrahedralization(pr, T.tets)
        F.refresh_tets(W, sorted(T.tets)[:2])
        assert W.c23 is None and W.c32 is None


@pytest.mark.parametrize("name", ["sphere11", "pyramid", "octahedron", "cuboctahedron"])
def test_each_flip_works_on_a_fresh_tetrahedralization(name):
    """A flip applied before any candidate set exists builds the sets first and leaves them exact."""
    pr = problem(name)
    done = set()
    for T0 in (cases.pulling(pr, 0, Stream(np.random.default_rng(1))), cases.random_peeling(pr, np.random.default_rng(1))):
        for kind, xs in oracle(T0).items():
            for x in sorted(xs)[:2]:
                T = Tetrahedralization(pr, T0.tets)
                assert T.c23 is None
                getattr(F, "flip" + kind)(T, x)
                assert kept(T) == oracle(T)
                done.add(kind)
    assert done >= ({"23", "32"} if name == "sphere11" else {"22"} if name == "pyramid" else set()) and done


@pytest.mark.parametrize("name", ["sphere8", "cube"])
def test_sets_stay_exact_when_the_crossing_memo_holds_every_quintuple(name):
    """The flip upkeep reads the shared crossing memo by key; with every key present a wrong key reads a wrong answer."""
    pr = prepare(sphere(8, 1)) if name == "sphere8" else prepare(generate("cube"))
    n = pr.n
    for a, b, c in itertools.combinations(range(n), 3):
        for d, e in itertools.combinations([v for v in range(n) if v not in (a, b, c)], 2):
            pr.signs.crosses(a, b, c, d, e)
    assert len(pr.signs.cross_memo) == 56 * 10
    s = Stream(np.random.default_rng(2))
    for start in range(3):
        T = cases.random_peeling(pr, np.random.default_rng(start))
        F.ensure_candidates(T)
        for k in range(12):
            if F.mutate(T, s, p32=0.5, ranking=k % 3 == 0) is None:
                break
            assert kept(T) == oracle(T)


@pytest.mark.parametrize("name", ["sphere11", "cube", "cuboctahedron"])
def test_refresh_tets_after_replacing_a_whole_difference(name):
    """Turn A into B tet by tet, then refresh_tets on the changed tets: the sets are B's (a crossover swap does this)."""
    pr = problem(name)
    for seed in range(4):
        rng = np.random.default_rng(seed)
        A = cases.random_peeling(pr, rng)
        B = cases.pulling(pr, seed % pr.n, Stream(rng))
        F.ensure_candidates(A)
        out, into = sorted(A.tets - B.tets), sorted(B.tets - A.tets)
        for t in into:
            A.add_tet(t)
        for t in out:
            A.remove_tet(t)
        F.refresh_tets(A, out + into)
        assert A.tets == B.tets
        assert kept(A) == oracle(A)


def test_refresh_tets_after_swapping_each_component():
    """Crossover's use: one component swapped.  (Seed 16 on these 8 points has a component in which an edge
    whose 3-2 candidacy changes sits between the 2nd and 3rd vertex of every changed tet.)"""
    pr = prepare(sphere(8, 8))
    for seed in (16, 17, 18):
        rng = np.random.default_rng(seed)
        A, B = cases.random_peeling(pr, rng), cases.random_peeling(pr, rng)
        F.ensure_candidates(A)
        left = set(A.tets - B.tets)
        while left:
            C1, C2 = component(A, B, [min(left)])
            left -= C1
            U = A.copy()
            for t in sorted(C2):
                U.add_tet(t)
            for t in sorted(C1):
                U.remove_tet(t)
            F.refresh_tets(U, sorted(C1 | C2))
            assert kept(U) == oracle(U)
