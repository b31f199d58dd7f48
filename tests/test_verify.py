"""The exact certificate (mintet.reference.verify): rejections of broken inputs, and each check pinned by its reason.

Pinned check by check: for each rejection path an input that reaches it first, and its exact reason.

verify returns at the first failing check, in this order: empty, shape / dtype,
index range, repeated vertex, degenerate tet, a face in more than two tets, a
one-tet face off the hull (a gap), the boundary count, two tets on one side of
their face, the volume.  Each test below builds an input that passes every
earlier check and fails the one named, and asserts the whole reason text, so
that a mutant which drops or loosens a check changes the verdict or the reason.

The volume check is the only one no real input reaches first: once every face
is shared by two tets on opposite sides or is a hull triangle used once, the
tets cover the hull's interior a constant number m of times (crossing a face
keeps the count); each hull facet is then covered m times by its one-tet
triangles, which takes m (k - 2) of them on a k-gon when m = 1 and more than
k - 2 when m >= 2 (every polygon edge lies in m of them, a triangle holds at
most two polygon edges of a k-gon, k >= 4; a triangular facet would be used m
times), so the boundary count 2n - 4 forces m = 1.  The volume check is kept as
an independent second proof of m = 1, and is pinned here with a hull whose
recorded volume is off by one unit.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from hypothesis import assume, given, settings
from hypothesis import strategies as st

import cases
from cases import SLOW_OK, assert_candidates_fresh, assert_valid, facet_codes, problem_of, problems, seeds, stream
from mintet.points import generate, sphere
from mintet.predicates import orient3d_signs
from mintet.problem import Problem, prepare
from mintet.reference import flips as F
from mintet.reference.verify import Verdict, as_tet_array, edge_count, verify

CUBE_EVEN = [(0, 3, 5, 6), (0, 1, 3, 5), (0, 2, 3, 6), (0, 4, 5, 6), (3, 5, 6, 7)]  # central tet on the even corners
CUBE_ODD = [(1, 2, 4, 7), (0, 1, 2, 4), (1, 2, 3, 7), (1, 4, 5, 7), (2, 4, 6, 7)]  # central tet on the odd corners


@pytest.fixture(scope="module")
def s12():
    pr = prepare(sphere(12, 0))
    return pr, sorted(cases.pulling(pr, 0).tets)


def reason(pr, tets) -> str:
    v = verify(pr, tets)
    assert v.ok is False and not v
    return v.reason


def test_valid_inputs_are_accepted_in_any_form(s12):
    pr, tets = s12
    for form in (tets, np.array(tets), np.array(tets, dtype=np.int32), np.array(tets, dtype=np.uint16),
                 [list(t)[::-1] for t in reversed(tets)], np.array(tets, dtype=float)):
        v = verify(pr, form)
        assert v.ok is True and bool(v) and v.reason == ""
    # Degenerate hulls: both 5-tet and a 6-tet tetrahedralization of the cube.
    cube = prepare(generate("cube"))
    for tets in (CUBE_EVEN, CUBE_ODD, sorted(cases.pulling(cube, 0).tets)):
        assert verify(cube, tets).ok


def test_verdict_is_a_frozen_pair():
    v = Verdict(False, "x")
    assert (v.ok, v.reason, bool(v)) == (False, "x", False)
    assert Verdict(True).reason == "" and bool(Verdict(True))
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.ok = True


def test_empty_and_shape_reasons(s12):
    pr, tets = s12
    assert reason(pr, []) == "no tetrahedra"
    assert reason(pr, np.zeros((0, 4), dtype=np.int64)) == "no tetrahedra"
    assert reason(pr, [list(t[:3]) for t in tets]) == f"tets must be a list of 4 indices each, got shape ({len(tets)}, 3)"
    assert reason(pr, [list(t) + [0] for t in tets]) == f"tets must be a list of 4 indices each, got shape ({len(tets)}, 5)"
    assert reason(pr, list(tets[0])) == "tets must be a list of 4 indices each, got shape (4,)"
    assert reason(pr, [[list(t)] for t in tets]) == f"tets must be a list of 4 indices each, got shape ({len(tets)}, 1, 4)"
    assert reason(pr, 5) == "tets must be a list of 4 indices each, got shape ()"
    assert reason(pr, [list(t) for t in tets[:-1]] + [list(tets[-1][:3])]) == \
        "tets must be a list of 4 indices each (the list is ragged)"
    assert reason(pr, None) == "tets must be a list of 4 integer indices each"
    assert reason(pr, [list(t[:3]) + [None] for t in tets]) == "tets must be a list of 4 integer indices each"


def test_non_integer_reasons(s12):
    pr, tets = s12
    A = np.array(tets, dtype=float)
    for bad in (A + 0.25, np.where(A == A[0, 0], np.nan, A), np.where(A == A[0, 0], np.inf, A),
                [[str(v) for v in t] for t in tets], np.ones((len(tets), 4), dtype=bool), 2.5):
        assert reason(pr, bad) == "tet indices must be integers"
    # Integral floats are integers: accepted as such, and a fraction is never truncated into a valid list.
    assert as_tet_array(A).dtype == np.int64 and (as_tet_array(A) == np.array(tets)).all()
    assert as_tet_array(np.zeros((0, 4))).shape == (0, 4)


def test_index_range_reason_each_end(s12):
    pr, tets = s12
    n = pr.n
    for bad in (n, n + 7, -1, -n):
        broken = [list(t) for t in tets]
        broken[3][2] = bad
        assert reason(pr, broken) == f"a tet refers to a point index outside 0..{n - 1}"
    # 0 and n - 1 are in range: a valid list uses both.
    assert min(map(min, tets)) == 0 and max(map(max, tets)) == n - 1


def test_repeated_vertex_reason_names_the_first(s12):
    pr, tets = s12
    broken = [list(t) for t in tets]
    broken[2] = [5, 1, 5, 8]
    broken[4] = [9, 9, 9, 2]
    assert reason(pr, broken) == "tet [1, 5, 5, 8] repeats a vertex"
    # A repeat anywhere in the row: first, middle and last pair of the sorted row.
    for row, text in (([3, 3, 1, 2], "[1, 2, 3, 3]"), ([0, 4, 4, 7], "[0, 4, 4, 7]"), ([6, 6, 8, 9], "[6, 6, 8, 9]")):
        b = [list(t) for t in tets] + [row]
        assert reason(pr, b) == f"tet {text} repeats a vertex"


def _octahedron():
    return prepare(np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float))


def test_degenerate_tet_reason_names_the_first():
    pr = _octahedron()  # 0..3: a square inside (z = 0), not a facet
    good = [(0, 1, 2, 4), (0, 2, 3, 4), (0, 1, 2, 5), (0, 2, 3, 5)]
    assert verify(pr, good).ok
    assert reason(pr, good + [(3, 2, 1, 0)]) == "tet [0, 1, 2, 3] is degenerate (its four points are coplanar)"
    assert reason(pr, [(0, 1, 2, 4), (1, 3, 2, 0), (0, 1, 2, 3)] + good[1:]) == \
        "tet [0, 1, 2, 3] is degenerate (its four points are coplanar)"


def test_degenerate_tet_reason_on_the_cube_names_the_first_in_input_order():
    cube = prepare(generate("cube"))
    for flats, first in (([(4, 5, 6, 7), (0, 1, 2, 3)], "[4, 5, 6, 7]"), ([(3, 2, 1, 0), (4, 5, 6, 7)], "[0, 1, 2, 3]")):
        assert reason(cube, CUBE_EVEN + flats) == f"tet {first} is degenerate (its four points are coplanar)"


def test_face_in_three_tets_reason(s12):
    pr, tets = s12
    # The pulling from 0: every tet holds vertex 0; duplicating one puts its three faces through 0 in three tets.
    dup = tets[4]
    r = reason(pr, tets + [dup])
    faces = sorted(f for f in itertools.combinations(dup, 3) if 0 in f)
    assert r == f"face {list(faces[0])} is shared by more than two tets"
    # Exactly three is already too many (a face in two tets is fine: every valid list has them).
    assert reason(pr, tets + [tets[7][::-1]]).endswith("is shared by more than two tets")


def test_gap_reason_names_the_smallest_face(s12):
    pr, tets = s12
    n = pr.n
    t = tets[5]
    r = reason(pr, tets[:5] + tets[6:])
    inner = sorted(f for f in itertools.combinations(t, 3) if (f[0] * n + f[1]) * n + f[2] not in facet_codes(pr.hull))
    assert r == f"face {list(inner[0])} bounds one tet but is not a hull facet (a gap)"


def test_boundary_count_reason_on_the_cube_union():
    """The two 5-tet tetrahedralizations of the cube together: every face is fine, each square is covered twice."""
    cube = prepare(generate("cube"))
    assert reason(cube, CUBE_EVEN + CUBE_ODD) == "24 boundary triangles instead of 12: the hull's facets are not tiled"


def test_boundary_count_reason_on_a_simplicial_hull():
    """Both tetrahedralizations of a 5-point bipyramid together: no one-tet face at all."""
    pr = prepare(np.array([[1, 0, 0], [-0.5, 0.8, 0], [-0.5, -0.8, 0.1], [0, 0, 1], [0.1, 0, -1]], float))
    assert pr.signs.crosses(0, 1, 2, 3, 4)
    two = [(0, 1, 2, 3), (0, 1, 2, 4)]
    three = [(0, 1, 3, 4), (1, 2, 3, 4), (0, 2, 3, 4)]
    assert verify(pr, two).ok and verify(pr, three).ok
    assert reason(pr, two + three) == "0 boundary triangles instead of 6: the hull's facets are not tiled"


def _folded_faces(pr, pocket) -> list[tuple[tuple, int, tuple]]:
    """The pocket's triangles in two of its tets on one side, sorted: (triangle, that side's sign, places).

    places: the triangle's place in each of its two sorted tets abcd, as 0..3
    for abc, abd, acd, bcd.  The orientation of (sorted triangle, apex) is the
    tet's own sign times +1, -1, +1, -1 by place, so a check that compares tet
    signs must get every place right.
    """
    out = []
    for f in sorted({f for t in pocket for f in itertools.combinations(t, 3)}):
        two = [t for t in pocket if set(f) <= set(t)]
        if len(two) == 2:
            apexes = [next(v for v in t if v not in f) for t in two]
            s = orient3d_signs(pr.points, np.array([[*f, w] for w in apexes]))
            if s[0] == s[1]:
                out.append((f, int(s[0]), tuple(sorted(3 - t.index(w) for t, w in zip(two, apexes)))))
    return out


def _pocket(pr, T, sign: int, places: tuple):
    """Five points a..e (de crossing abc) whose ten triangles are neither faces of T nor hull facets.

    T plus both tetrahedralizations of abcde is closed: each of the six outer
    triangles of abcde is in two tets on the same side, all else is as in T.
    (On this point set all 4368 such pockets split their six signs 3 : 3, so no
    pocket has one sign only.)  Chosen so that the first folded face, the one
    verify names, has both apexes on the ``sign`` side, at the given places.
    """
    n = pr.n
    used = set(T.faces) | facet_codes(pr.hull)
    for a, b, c, d, e in itertools.permutations(range(n), 5):
        if not (a < b < c and d < e) or not pr.signs.crosses(a, b, c, d, e):
            continue
        if any((x * n + y) * n + z in used for x, y, z in itertools.combinations(sorted((a, b, c, d, e)), 3)):
            continue
        pocket = sorted(tuple(sorted(t)) for t in ((a, b, c, d), (a, b, c, e), (a, b, d, e), (b, c, d, e), (a, c, d, e)))
        folded = _folded_faces(pr, pocket)
        if len(folded) == 6 and folded[0][1:] == (sign, places):
            return pocket, folded
    raise AssertionError("no pocket found")


# Both signs, at places of different and of equal parity.  (The first folded face always holds
# the pocket's smallest vertex, so it is never bcd, place 3, in either tet.)
FOLDS = [(1, (0, 1)), (-1, (0, 1)), (1, (0, 2)), (-1, (0, 2)), (1, (0, 0)), (-1, (0, 0))]


@pytest.mark.parametrize("sign,places", FOLDS)
def test_same_side_reason_for_each_sign_and_place(sign, places):
    """A folded pocket that the same-side check rejects first (the volume check would next).

    The first folded face (the one named) has both apexes on the positive or
    the negative side of the sorted triangle, at the given places in its two
    tets, so a check that tested one sign only, or got one place's sign wrong,
    names another face (or none) in one of these cases.
    """
    pr = prepare(sphere(16, 3))
    T = cases.pulling(pr, 0)
    pocket, folded = _pocket(pr, T, sign, places)
    r = reason(pr, sorted(T.tets) + pocket)
    assert r == f"the two tets on face {list(folded[0][0])} lie on the same side of it (they overlap)"


def _same_side_faces(pr, tets) -> list[tuple[tuple, tuple]]:
    """Every triangle in exactly two of the tets with both apexes on one side, sorted, with its two places."""
    by_face: dict = {}
    for t in tets:
        for k, f in enumerate(((t[0], t[1], t[2]), (t[0], t[1], t[3]), (t[0], t[2], t[3]), (t[1], t[2], t[3]))):
            by_face.setdefault(f, []).append((t[3 - k], k))
    out = []
    for f, ap in sorted(by_face.items()):
        if len(ap) == 2:
            s = orient3d_signs(pr.points, np.array([[*f, w] for w, _ in ap]))
            if s[0] == s[1]:
                out.append((f, tuple(sorted(k for _, k in ap))))
    return out


# A tet u+abc of a random peeling replaced by the star of an outside point w over its boundary:
# (n, seed, a, b, c, u, w, places of the first same-side face).  Found by a search; the places are asserted.
STARS = [(12, 1, 4, 5, 7, 0, 6, (0, 3)), (14, 2, 2, 6, 12, 11, 8, (1, 1))]


@pytest.mark.parametrize("mirror", [1.0, -1.0])
@pytest.mark.parametrize("case", STARS)
def test_same_side_reason_at_the_last_place(case, mirror):
    """A fold whose first same-side face is bcd (place 3) or abd twice in its tets: pockets never give these."""
    n, seed, a, b, c, u, w, places = case
    X = sphere(n, seed)
    tets = cases.random_peeling(prepare(X), np.random.default_rng(seed)).tets
    star = {tuple(sorted(t)) for t in ((w, a, b, c), (u, w, a, b), (u, w, a, c), (u, w, b, c))}
    assert tuple(sorted((u, a, b, c))) in tets and not star & tets
    bad = sorted((tets - {tuple(sorted((u, a, b, c)))}) | star)
    pr = prepare(X * np.array([mirror, 1.0, 1.0]))  # mirrored: every sign flips, the faces stay
    folds = _same_side_faces(pr, bad)
    assert folds and folds[0][1] == places
    assert reason(pr, bad) == f"the two tets on face {list(folds[0][0])} lie on the same side of it (they overlap)"


def test_volume_reason_with_a_hull_volume_off_by_one(s12):
    pr, tets = s12
    hull = dataclasses.replace(pr.hull, volume6=pr.hull.volume6 + 1)
    assert reason(Problem(pr.points, hull), tets) == \
        "the tets' total volume differs from the hull's (exact): they cover it more than once"
    assert verify(Problem(pr.points, dataclasses.replace(pr.hull)), tets).ok


# ---------------------------------------------------------------------------
# broken inputs are rejected
# ---------------------------------------------------------------------------


def _rejected(pr, tets) -> str:
    v = verify(pr, tets)
    assert not v.ok and not bool(v)
    assert isinstance(v.reason, str) and v.reason
    return v.reason


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds, data=st.data())
def test_verify_rejects_gap_and_duplicate(pr, seed, data):
    T = cases.start(pr, data.draw(st.integers(0, 2)), seed)
    tets = sorted(T.tets)
    i = data.draw(st.integers(0, len(tets) - 1))
    assert verify(pr, tets).ok
    _rejected(pr, tets[:i] + tets[i + 1 :])  # a gap
    _rejected(pr, tets + [tets[i]])  # a duplicate
    perm = list(tets[i])
    data.draw(st.randoms(use_true_random=False)).shuffle(perm)
    _rejected(pr, tets + [tuple(perm)])  # a duplicate written in another vertex order
    if len(tets) > 1:
        j = data.draw(st.integers(0, len(tets) - 1))
        assume(i != j)
        # replace one tet by another: duplicated tet j, and a gap where tet i was
        _rejected(pr, tets[:i] + [tets[j]] + tets[i + 1 :])


@settings(database=None, max_examples=30, **SLOW_OK)
@given(pr=problems(), seed=seeds, data=st.data())
def test_verify_rejects_overlaps(pr, seed, data):
    n = pr.n
    T = cases.random_peeling(pr, np.random.default_rng(seed))
    F.ensure_candidates(T)
    cands = sorted(T.c23.items)
    assume(cands)
    fc = data.draw(st.sampled_from(cands))
    d, e = T.faces[fc]
    a, r = divmod(fc, n * n)
    b, c = divmod(r, n)
    two = [tuple(sorted(x)) for x in ((a, b, c, d), (a, b, c, e))]
    three = [tuple(sorted(x)) for x in ((a, b, d, e), (b, c, d, e), (a, c, d, e))]
    base = sorted(T.tets)
    rest = [t for t in base if t not in two]
    assert verify(pr, rest + three).ok  # the flip itself is fine
    _rejected(pr, rest + two + three)  # both configurations of the flip: covered twice
    for t in three:  # one extra tet overlapping the 2-configuration
        _rejected(pr, base + [t])
    # the 3-configuration with one of the 2-configuration's tets: overlap and a gap
    _rejected(pr, rest + three[:2] + two[:1])
    # two tetrahedralizations of the whole hull at once
    other = sorted(cases.pulling(pr).tets)
    if set(other) != set(base):
        _rejected(pr, base + [t for t in other if t not in T.tets])


def _octahedron_points(scale=(1.0, 1.0, 1.0, 1.0, 1.0, 1.0)):
    r1, r2, r3, r4, h1, h2 = scale
    # 0..3: the square (coplanar, z = 0, not a facet), 4/5: apexes
    return np.array([[r1, 0, 0], [0, r2, 0], [-r3, 0, 0], [0, -r4, 0], [0, 0, h1], [0, 0, -h2]], dtype=float)


@settings(database=None, max_examples=25, deadline=None)
@given(scale=st.tuples(*[st.integers(1, 50).map(float)] * 6))
def test_verify_rejects_flat_tet(scale):
    pr = prepare(_octahedron_points(scale))  # four coplanar points, but not on a facet: accepted
    good = [(0, 1, 2, 4), (0, 2, 3, 4), (0, 1, 2, 5), (0, 2, 3, 5)]
    assert verify(pr, good).ok
    assert verify(pr, [(0, 1, 3, 4), (1, 2, 3, 4), (0, 1, 3, 5), (1, 2, 3, 5)]).ok
    flat = (0, 1, 2, 3)
    reason = _rejected(pr, good + [flat])
    assert "degenerate" in reason or "coplanar" in reason
    _rejected(pr, [flat] + good[1:])  # a flat tet in place of a real one
    # the axis tetrahedralization (4 tets around edge 4-5) is valid too; a flat tet added to it is not
    axis = [(0, 1, 4, 5), (1, 2, 4, 5), (2, 3, 4, 5), (0, 3, 4, 5)]
    assert verify(pr, axis).ok
    _rejected(pr, axis + [flat])
    # repeated index
    assert "repeat" in _rejected(pr, good[:-1] + [(0, 0, 3, 5)])
    # initializers on this set (a non-facet coplanar quadruple) still verify, and flips never go flat
    s = stream(0)
    for T in (cases.pulling(pr, 4), cases.pulling(pr, 0), cases.random_peeling(pr, np.random.default_rng(1)), cases.ordered_peeling(pr)):
        assert_valid(T)
        F.ensure_candidates(T)
        for _ in range(10):
            if F.mutate(T, s) is None:
                break
            assert_valid(T)
            assert_candidates_fresh(T)


def test_verify_rejects_index_and_shape_errors():
    pr = problem_of("sphere", 12, 0)
    tets = sorted(cases.pulling(pr).tets)
    n = pr.n
    assert verify(pr, tets).ok
    assert verify(pr, np.array(tets)).ok
    assert verify(pr, np.array(tets, dtype=np.int32)).ok
    assert verify(pr, [list(t) for t in reversed(tets)]).ok  # order does not matter
    assert verify(pr, [t[::-1] for t in tets]).ok  # nor the vertex order within a tet
    for bad in (n, n + 5, -1):
        broken = [list(t) for t in tets]
        broken[3][2] = bad
        assert "index" in _rejected(pr, broken)
    _rejected(pr, [])
    _rejected(pr, np.zeros((0, 4), dtype=np.int64))
    assert "shape" in _rejected(pr, [t[:3] for t in tets])
    assert "shape" in _rejected(pr, list(tets[0]))
    assert "shape" in _rejected(pr, [[list(t)] for t in tets])
    assert "shape" in _rejected(pr, [list(t) + [0] for t in tets])


def test_verify_rejects_ragged_and_non_integer_tets():
    pr = problem_of("sphere", 12, 0)
    tets = [list(t) for t in sorted(cases.pulling(pr).tets)]
    ragged = tets[:-1] + [tets[-1][:3]]
    _rejected(pr, ragged)
    _rejected(pr, np.array(tets, dtype=float) + 0.25)  # fractional indices must not be truncated
    _rejected(pr, [[str(v) for v in t] for t in tets])
    _rejected(pr, np.ones((len(tets), 4), dtype=bool))
    v = verify(pr, np.array(tets, dtype=float))  # integral floats: either answer, but a Verdict, no crash
    assert isinstance(v.ok, bool)


def test_verify_survives_non_sequences():
    """verify promises a Verdict for any input; a missing tets list must not crash it."""
    pr = problem_of("sphere", 12, 0)
    for bad in (None, 5, 2.5):
        try:
            v = verify(pr, bad)
        except (TypeError, ValueError) as exc:
            pytest.fail(f"verify({bad!r}) raised {type(exc).__name__}: {exc}")
        assert not v.ok and v.reason


def test_verify_rejects_tets_of_another_point_set():
    pr = problem_of("sphere", 30, 0)
    other = problem_of("sphere", 30, 1)
    T = cases.random_peeling(other, np.random.default_rng(0))
    assert T.verify().ok
    _rejected(pr, sorted(T.tets))


def test_edge_count_counts_distinct_edges():
    pr = problem_of("sphere", 12, 0)
    T = cases.pulling(pr)
    tets = sorted(T.tets)
    assert edge_count(tets) == len(T.links) == T.internal_edges + pr.hull_edges
    assert edge_count([t[::-1] for t in tets] + tets[:3]) == len(T.links)  # order and repeats do not count
    assert edge_count(np.zeros((0, 4), dtype=np.int64)) == 0
    assert edge_count([(0, 1, 2, 3)]) == 6 and edge_count([(0, 1, 2, 3), (0, 1, 2, 4)]) == 9
