"""The reference flips: 2-3, 3-2 (and 2-2, 4-4) with incrementally kept candidate sets, and mutation.

- 2-3: interior face abc with tets abcd, abce, where segment de crosses the
  interior of triangle abc (orient(d,e,a,b), orient(d,e,b,c), orient(d,e,c,a)
  share one nonzero sign) -> abde, bcde, cade.  One internal edge more.
- 3-2: internal edge de whose link is a triangle abc, with d and e strictly on
  opposite sides of plane abc -> abcd, abce.  One internal edge fewer.

Both conditions are exact sign tests from the problem's shared SignCache.
A flip changes tets only on its five vertices, so it re-examines exactly the
10 triangles and 10 edges among them: the candidate sets ``T.c23`` (face codes)
and ``T.c32`` (edge codes) stay equal to a from-scratch recomputation.

Degree ranking (``ranking`` mutation): a 2-3 candidate scores
deg(d) + deg(e) of the edge it would create, a 3-2 candidate deg(d) + deg(e)
of the edge it removes (vertex degrees in the current edge graph).  The ranked
choice takes a candidate of maximal score for 2-3 (minimal for 3-2), uniformly
at random among ties: new edges join hubs, removed edges join low-degree
vertices, which pushes towards pulling-like (star) structures.

:func:`mutate` is the oracle of the compiled mutation: given the same draws
(a ``mintet._core.Rng`` in the same state) and candidate sets in the same
order, it makes the same flip.

Example::

    >>> from mintet.problem import prepare
    >>> from mintet.points import sphere
    >>> from mintet.reference.placing import pulling_tets
    >>> from mintet.reference.tetra import Tetrahedralization
    >>> pr = prepare(sphere(12, 0))
    >>> T = Tetrahedralization(pr, pulling_tets(pr))
    >>> ensure_candidates(T)
    >>> e = T.internal_edges
    >>> flip23(T, T.c23.items[0])
    >>> T.internal_edges == e + 1 and bool(T.verify())
    True
"""

from __future__ import annotations

from itertools import combinations

from ..hull import face_code
from .tetra import IndexedSet, Tetrahedralization

__all__ = [
    "ensure_candidates",
    "recompute_candidates",
    "legal23",
    "legal32",
    "flip23",
    "flip32",
    "refresh",
    "refresh_tets",
    "choose_random",
    "choose_ranked",
    "mutate",
    "P_NEUTRAL",
]


def legal23(T: Tetrahedralization, fc: int) -> bool:
    """Is the face with code ``fc`` an interior face whose 2-3 flip is legal?"""
    ap = T.faces.get(fc)
    if ap is None or len(ap) != 2:
        return False
    n = T.problem.n
    a, r = divmod(fc, n * n)
    b, c = divmod(r, n)
    d, e = ap
    # In a valid tetrahedralization de crossing abc implies de is not an edge yet.
    return T.problem.signs.crosses(a, b, c, d, e)


def legal32(T: Tetrahedralization, ec: int) -> bool:
    """Is the edge with code ``ec`` internal, of link size 3, with a legal 3-2 flip?"""
    lk = T.links.get(ec)
    if lk is None or len(lk) != 3 or ec in T.problem.hull.edge_codes:
        return False
    d, e = divmod(ec, T.problem.n)
    a, b, c = sorted(lk)
    # With the three tets around de present, "d, e strictly on opposite sides of
    # plane abc" is the same as "de crosses the interior of abc".
    return T.problem.signs.crosses(a, b, c, d, e)


def recompute_candidates(T: Tetrahedralization) -> tuple[set[int], set[int]]:
    """Legal 2-3 faces and 3-2 edges from scratch (the reference for the incremental sets)."""
    return ({f for f in T.faces if legal23(T, f)}, {e for e in T.links if legal32(T, e)})


def ensure_candidates(T: Tetrahedralization) -> None:
    """Build the candidate sets if they are not kept yet (in a canonical order).

    ``c22`` / ``c44`` (the degenerate flips) exist only on degenerate problems.
    """
    if T.c23 is None or T.c32 is None:
        c23, c32 = recompute_candidates(T)
        T.c23 = IndexedSet(sorted(c23))
        T.c32 = IndexedSet(sorted(c32))
        if T.problem.degenerate:
            c22, c44 = recompute_neutral(T)
            T.c22 = IndexedSet(sorted(c22))
            T.c44 = IndexedSet(sorted(c44))


# -- the degenerate flips: 2-2 on a boundary facet, 4-4 around a coplanar quadrilateral --


def _split22(T: Tetrahedralization, ec: int):
    """For a boundary diagonal ac: (a, c, b, d, x) if its 2-2 flip is legal, else None."""
    lk = T.links.get(ec)
    if lk is None or len(lk) != 3 or ec not in T.problem.hull.diagonals:
        return None
    n = T.problem.n
    a, c = divmod(ec, n)
    faces = T.faces
    inner = [v for v in lk if len(faces.get(face_code(n, a, c, v), ())) == 2]
    if len(inner) != 1:
        return None
    x = inner[0]
    b, d = sorted(v for v in lk if v != x)
    # Two tets abc-x and acd-x; abcd convex: a and c strictly on opposite sides of bd.
    o = T.problem.signs.orient
    if o(b, d, x, a) * o(b, d, x, c) < 0:
        return a, c, b, d, x
    return None


def _split44(T: Tetrahedralization, ec: int):
    """For an internal edge ac of link size 4: (a, c, b, d, x, y) if its 4-4 flip is legal, else None."""
    lk = T.links.get(ec)
    if lk is None or len(lk) != 4 or ec in T.problem.hull.edge_codes:
        return None
    n = T.problem.n
    a, c = divmod(ec, n)
    o = T.problem.signs.orient
    p = min(lk)
    near = T.faces.get(face_code(n, a, c, p), ())  # the link neighbours of p
    if len(near) != 2:  # not a link cycle (a crossover child being checked)
        return None
    q = next(v for v in lk if v != p and v not in near)
    for b, d in ((p, q), tuple(sorted(near))):
        if o(a, c, b, d) == 0:
            x, y = sorted(v for v in lk if v not in (b, d))
            b, d = min(b, d), max(b, d)
            if o(b, d, x, a) * o(b, d, x, c) < 0:
                return a, c, b, d, x, y
    return None


def recompute_neutral(T: Tetrahedralization) -> tuple[set[int], set[int]]:
    """Legal 2-2 boundary diagonals and 4-4 edges from scratch."""
    return ({e for e in T.links if _split22(T, e)}, {e for e in T.links if _split44(T, e)})


def _check_neutral(T: Tetrahedralization, pairs) -> None:
    n = T.problem.n
    links = T.links
    diagonals = T.problem.hull.diagonals
    hull_edges = T.problem.hull.edge_codes
    c22, c44 = T.c22, T.c44
    for d, e in pairs:
        ec = d * n + e
        # The cheap necessary conditions first (link sizes 3 / 4): most edges fail them.
        lk = links.get(ec)
        k = 0 if lk is None else len(lk)
        if k == 3 and ec in diagonals and _split22(T, ec):
            c22.add(ec)
        elif ec in c22.pos:
            c22.discard(ec)
        if k == 4 and ec not in hull_edges and _split44(T, ec):
            c44.add(ec)
        elif ec in c44.pos:
            c44.discard(ec)


def flip22(T: Tetrahedralization, ec: int) -> None:
    """The 2-2 flip of boundary diagonal ac: abc-x, acd-x -> abd-x, bcd-x (same edge count)."""
    ensure_candidates(T)
    a, c, b, d, x = _split22(T, ec)
    for t in (_s4(a, b, d, x), _s4(b, c, d, x)):
        T.add_tet(t)
    for t in (_s4(a, b, c, x), _s4(a, c, d, x)):
        T.remove_tet(t)
    refresh(T, (a, b, c, d, x))


def flip44(T: Tetrahedralization, ec: int) -> None:
    """The 4-4 flip of edge ac across coplanar convex abcd: abc-x, acd-x, abc-y, acd-y -> abd-*, bcd-*."""
    ensure_candidates(T)
    a, c, b, d, x, y = _split44(T, ec)
    for t in (_s4(a, b, d, x), _s4(b, c, d, x), _s4(a, b, d, y), _s4(b, c, d, y)):
        T.add_tet(t)
    for t in (_s4(a, b, c, x), _s4(a, c, d, x), _s4(a, b, c, y), _s4(a, c, d, y)):
        T.remove_tet(t)
    refresh(T, (a, b, c, d, x, y))


def _check_faces(T: Tetrahedralization, tris) -> None:
    """Re-decide 2-3 candidacy of the given sorted triangles."""
    n = T.problem.n
    nn = n * n
    faces = T.faces
    c23 = T.c23
    in23 = c23.pos
    signs = T.problem.signs
    memo = signs.cross_memo
    for a, b, c in tris:
        fc = (a * n + b) * n + c
        ap = faces.get(fc)
        if ap is not None and len(ap) == 2:
            d, e = ap
            if d > e:
                d, e = e, d
            r = memo.get(fc * nn + d * n + e)
            if r is None:
                r = signs.crosses_face(a, b, c, d, e)
            if r:
                if fc not in in23:
                    c23.add(fc)
                continue
        if fc in in23:
            c23.discard(fc)


def _check_edges(T: Tetrahedralization, pairs) -> None:
    """Re-decide 3-2 candidacy of the given sorted edges."""
    n = T.problem.n
    nn = n * n
    links = T.links
    c32 = T.c32
    in32 = c32.pos
    signs = T.problem.signs
    memo = signs.cross_memo
    hull_edges = T.problem.hull.edge_codes
    for d, e in pairs:
        ec = d * n + e
        lk = links.get(ec)
        if lk is not None and len(lk) == 3 and ec not in hull_edges:
            a, b, c = sorted(lk)
            r = memo.get(((a * n + b) * n + c) * nn + ec)
            if r is None:
                r = signs.crosses_link(a, b, c, d, e)
            if r:
                if ec not in in32:
                    c32.add(ec)
                continue
        if ec in in32:
            c32.discard(ec)


def refresh(T: Tetrahedralization, verts) -> None:
    """Re-examine every triangle and edge on the given vertices (after any change on them)."""
    v = sorted(set(verts))
    _check_faces(T, list(combinations(v, 3)))
    _check_edges(T, list(combinations(v, 2)))
    if T.c22 is not None:
        _check_neutral(T, combinations(v, 2))


def _pair(x: int, y: int) -> tuple[int, int]:
    return (x, y) if x < y else (y, x)


def refresh_tets(T: Tetrahedralization, tets) -> None:
    """Re-examine every face and edge of the given (added or removed) tets."""
    if T.c23 is None or T.c32 is None:
        return
    n = T.problem.n
    fs, es = set(), set()
    for a, b, c, d in tets:
        fs.update(((a * n + b) * n + c, (a * n + b) * n + d, (a * n + c) * n + d, (b * n + c) * n + d))
        es.update((a * n + b, a * n + c, a * n + d, b * n + c, b * n + d, c * n + d))
    for f in sorted(fs):
        if legal23(T, f):
            T.c23.add(f)
        else:
            T.c23.discard(f)
    for e in sorted(es):
        if legal32(T, e):
            T.c32.add(e)
        else:
            T.c32.discard(e)
    if T.c22 is not None:
        _check_neutral(T, [divmod(e, n) for e in sorted(es)])


def _s3(x: int, y: int, z: int) -> tuple[int, int, int]:
    if x > y:
        x, y = y, x
    if y > z:
        y, z = z, y
        if x > y:
            x, y = y, x
    return x, y, z


def _s4(a: int, b: int, c: int, d: int) -> tuple[int, int, int, int]:
    return tuple(sorted((a, b, c, d)))  # type: ignore[return-value]


def _swap_apexes(T: Tetrahedralization, moves) -> None:
    """On each face (x, y, z) replace apex ``old`` by ``new`` (the tet across is unchanged)."""
    n = T.problem.n
    faces = T.faces
    for x, y, z, old, new in moves:
        x, y, z = _s3(x, y, z)
        f = (x * n + y) * n + z
        ap = faces[f]
        if len(ap) == 1:
            faces[f] = (new,)
        elif ap[0] == old:
            faces[f] = (new, ap[1])
        else:
            faces[f] = (ap[0], new)


def _replace_tets(T: Tetrahedralization, old, new) -> None:
    tets = T.tets
    z = T.zkey
    for t in old:
        tets.remove(t)
        z ^= hash(t)
    for t in new:
        tets.add(t)
        z ^= hash(t)
    T.zkey = z


def flip23(T: Tetrahedralization, fc: int) -> None:
    """Apply the (legal) 2-3 flip on face ``fc``: abcd, abce -> abde, bcde, cade."""
    ensure_candidates(T)
    n = T.problem.n
    faces = T.faces
    d, e = faces[fc]
    a, r = divmod(fc, n * n)
    b, c = divmod(r, n)
    _swap_apexes(T, ((a, b, d, c, e), (b, c, d, a, e), (a, c, d, b, e), (a, b, e, c, d), (b, c, e, a, d), (a, c, e, b, d)))
    del faces[fc]
    T._link_remove(a, b, c)
    for x, y, z, ap in ((a, d, e, (b, c)), (b, d, e, (a, c)), (c, d, e, (a, b))):
        x, y, z = _s3(x, y, z)
        faces[(x * n + y) * n + z] = ap
        T._link_add(x, y, z)
    _replace_tets(T, (_s4(a, b, c, d), _s4(a, b, c, e)), (_s4(a, b, d, e), _s4(b, c, d, e), _s4(a, c, d, e)))
    # What can have changed: abc is gone; the three new faces and the six outer
    # faces have new apexes; de is new and its 3-2 (the reverse flip) is legal;
    # ab, bc, ca lost a link vertex; the six edges from a, b, c to d, e gained
    # one, so their links now have at least 4 vertices and they cannot be 3-2 edges.
    T.c23.discard(fc)
    _check_faces(T, [_s3(a, d, e), _s3(b, d, e), _s3(c, d, e), _s3(a, b, d), _s3(b, c, d), _s3(a, c, d),
                     _s3(a, b, e), _s3(b, c, e), _s3(a, c, e)])
    T.c32.add(d * n + e if d < e else e * n + d)
    c32 = T.c32
    for x in (a, b, c):
        for y in (d, e):
            c32.discard(x * n + y if x < y else y * n + x)
    _check_edges(T, ((a, b), (b, c), (a, c)))
    if T.c22 is not None:
        _check_neutral(T, combinations(sorted((a, b, c, d, e)), 2))


def flip32(T: Tetrahedralization, ec: int) -> None:
    """Apply the (legal) 3-2 flip removing edge ``ec`` = de with link abc: -> abcd, abce."""
    ensure_candidates(T)
    n = T.problem.n
    faces = T.faces
    d, e = divmod(ec, n)
    a, b, c = sorted(T.links[ec])
    _swap_apexes(T, ((a, b, d, e, c), (b, c, d, e, a), (a, c, d, e, b), (a, b, e, d, c), (b, c, e, d, a), (a, c, e, d, b)))
    for x in (a, b, c):
        x, y, z = _s3(x, d, e)
        del faces[(x * n + y) * n + z]
        T._link_remove(x, y, z)
    faces[(a * n + b) * n + c] = (d, e)
    T._link_add(a, b, c)
    _replace_tets(T, (_s4(a, b, d, e), _s4(b, c, d, e), _s4(a, c, d, e)), (_s4(a, b, c, d), _s4(a, b, c, e)))
    # The mirror image of flip23: ade, bde, cde and de are gone; abc is new and
    # its 2-3 is the reverse flip; ab, bc, ca gained a link vertex (>= 4 now);
    # the six edges from a, b, c to d, e lost one.
    c23 = T.c23
    for x in (a, b, c):
        y, z, w = _s3(x, d, e)
        c23.discard((y * n + z) * n + w)
    c23.add((a * n + b) * n + c)
    _check_faces(T, [_s3(a, b, d), _s3(b, c, d), _s3(a, c, d), _s3(a, b, e), _s3(b, c, e), _s3(a, c, e)])
    c32 = T.c32
    c32.discard(ec)
    c32.discard(a * n + b)
    c32.discard(b * n + c)
    c32.discard(a * n + c)
    _check_edges(T, [_pair(x, y) for x in (a, b, c) for y in (d, e)])
    if T.c22 is not None:
        _check_neutral(T, combinations(sorted((a, b, c, d, e)), 2))


def choose_random(cands: IndexedSet, stream) -> int:
    """A uniformly random member of a non-empty candidate set."""
    items = cands.items
    return items[int(stream.random() * len(items))]


def choose_ranked(T: Tetrahedralization, kind: str, stream) -> int:
    """The degree-ranked choice (see the module docstring) among T's candidates of ``kind``."""
    deg = T.degree
    n = T.problem.n
    best: list[int] = []
    if kind == "23":
        top = -1
        faces = T.faces
        for fc in T.c23.items:
            d, e = faces[fc]
            s = deg[d] + deg[e]
            if s > top:
                top, best = s, [fc]
            elif s == top:
                best.append(fc)
    else:
        top = 1 << 60
        for ec in T.c32.items:
            d, e = divmod(ec, n)
            s = deg[d] + deg[e]
            if s < top:
                top, best = s, [ec]
            elif s == top:
                best.append(ec)
    best.sort()  # candidate-set order depends on history; ties are broken by key
    return best[int(stream.random() * len(best))]


# On degenerate problems, the share of mutations spent on count-neutral 2-2 / 4-4
# flips (when any is legal): they re-triangulate coplanar polygons, which 2-3 and
# 3-2 flips can never do.  The compiled core's value is mintet._core.P_NEUTRAL
# (a test checks that they are equal).
P_NEUTRAL = 0.3


def mutate(T: Tetrahedralization, stream, p32: float = 0.5, ranking: bool = False) -> str | None:
    """One flip: 3-2 with probability p32, else 2-3; the other kind if the chosen has none.

    On degenerate problems a share P_NEUTRAL goes to 2-2 / 4-4 flips.
    Returns "32", "23", "22", "44" or None (no legal flip at all).  ``stream``:
    anything with ``random()`` in [0, 1), drawn from in the compiled mutation's order.
    """
    ensure_candidates(T)
    neutral = T.c22 is not None and (len(T.c22) + len(T.c44)) > 0
    if neutral and (stream.random() < P_NEUTRAL or not (T.c23 or T.c32)):
        k22 = len(T.c22)
        i = int(stream.random() * (k22 + len(T.c44)))
        if i < k22:
            flip22(T, T.c22.items[i])
            return "22"
        flip44(T, T.c44.items[i - k22])
        return "44"
    kind = "32" if stream.random() < p32 else "23"
    if kind == "32" and not T.c32:
        kind = "23"
    elif kind == "23" and not T.c23:
        kind = "32"
    cands = T.c32 if kind == "32" else T.c23
    if not cands:
        return None
    x = choose_ranked(T, kind, stream) if ranking else choose_random(cands, stream)
    if kind == "32":
        flip32(T, x)
    else:
        flip23(T, x)
    return kind
