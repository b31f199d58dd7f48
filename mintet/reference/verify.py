"""The complete exact certificate of a tetrahedralization, independent of how it was built.

:func:`verify` is what the tool checks every result with (the searches, the
suites' runner, ``mintet verify``), and the oracle the flips, crossover and
the compiled core are tested against.

Example::

    >>> from mintet.problem import prepare
    >>> from mintet.points import generate
    >>> pr = prepare(generate("cube"))
    >>> bool(verify(pr, [[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]]))
    True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..predicates import det6_array, orient3d_signs

if TYPE_CHECKING:
    from ..problem import Problem

__all__ = ["verify", "Verdict", "as_tet_array", "edge_count"]


@dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`verify`: ``ok`` and, when not ok, the condition that failed."""

    ok: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


def as_tet_array(tets) -> np.ndarray:
    """``tets`` as a (t, 4) int64 array; ValueError (one line) if it is not a list of 4 integers each."""
    try:
        A = np.asarray(tets)
    except ValueError:
        raise ValueError("tets must be a list of 4 indices each (the list is ragged)") from None
    if A.dtype == object:
        raise ValueError("tets must be a list of 4 integer indices each")
    if A.size and not np.issubdtype(A.dtype, np.integer):
        if not np.issubdtype(A.dtype, np.number) or not np.isfinite(A).all() or (A != np.round(A)).any():
            raise ValueError("tet indices must be integers")
    if A.ndim != 2 or A.shape[1] != 4:
        raise ValueError(f"tets must be a list of 4 indices each, got shape {A.shape}")
    return A.astype(np.int64)


_VOLUME_CHUNK = 32768  # tets per exact-volume block: bounds the object arrays' memory


def verify(problem: Problem, tets) -> Verdict:
    """The complete exact certificate that ``tets`` tetrahedralize the hull of ``problem``.

    Every tet is non-degenerate; every face of a tet is either a triangle on one
    hull facet used by exactly one tet (2n - 4 of them) or shared by exactly two
    tets on opposite sides of it; and the exact sum of tet volumes equals the
    exact hull volume.  (The local conditions make the tets cover the hull a
    constant number of times; the volume makes that number one.)
    Vectorised: O(t log t) for t tets.
    """
    # Overflow in the float filters sends signs to exact arithmetic: not worth a warning.
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        return _verify(problem, tets)


def _verify(problem: Problem, tets) -> Verdict:
    n = problem.n
    P = problem.points
    hull = problem.hull
    try:
        # Not np.size(tets): on a ragged list it raises numpy's own message, not as_tet_array's.
        if isinstance(tets, (list, tuple)) and len(tets) == 0:
            return Verdict(False, "no tetrahedra")
        T = as_tet_array(tets)
    except ValueError as exc:
        return Verdict(False, str(exc))
    if T.size == 0:
        return Verdict(False, "no tetrahedra")
    if T.min() < 0 or T.max() >= n:
        return Verdict(False, f"a tet refers to a point index outside 0..{n - 1}")
    T = np.sort(T, axis=1)
    if ((T[:, 1:] - T[:, :-1]) == 0).any():
        i = int(np.flatnonzero(((T[:, 1:] - T[:, :-1]) == 0).any(axis=1))[0])
        return Verdict(False, f"tet {T[i].tolist()} repeats a vertex")
    s = orient3d_signs(P, T)
    if (s == 0).any():
        i = int(np.flatnonzero(s == 0)[0])
        return Verdict(False, f"tet {T[i].tolist()} is degenerate (its four points are coplanar)")
    # The four faces of every tet, with the apex opposite each.
    fidx = np.array([[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]])
    F = T[:, fidx[:, :3]].reshape(-1, 3)
    codes = (F[:, 0] * n + F[:, 1]) * n + F[:, 2]
    order = np.argsort(codes, kind="stable")
    codes_s = codes[order]
    start = np.flatnonzero(np.r_[True, codes_s[1:] != codes_s[:-1]])
    counts = np.diff(np.r_[start, len(codes_s)])
    uniq = codes_s[start]
    if (counts > 2).any():
        f = F[order[start[np.flatnonzero(counts > 2)[0]]]]
        return Verdict(False, f"face {f.tolist()} is shared by more than two tets")
    single = uniq[counts == 1]
    on_hull = hull.on_facet(single)
    if not on_hull.all():
        c = int(single[np.flatnonzero(~on_hull)[0]])
        return Verdict(False, f"face {[c // (n * n), (c // n) % n, c % n]} bounds one tet but is not a hull facet (a gap)")
    if len(single) != 2 * n - 4:
        # A triangulated sphere on the n hull vertices has 2n - 4 triangles.
        return Verdict(False, f"{len(single)} boundary triangles instead of {2 * n - 4}: the hull's facets are not tiled")
    pair = start[counts == 2]
    if len(pair):
        # orient(face, apex) of sorted tet abcd is +s, -s, +s, -s for the faces abc, abd, acd, bcd
        # (abd|c swaps two points, acd|b is a 3-cycle, bcd|a a 4-cycle): exact, no new signs.
        side = (s.astype(np.int8)[:, None] * np.array([1, -1, 1, -1], dtype=np.int8)).reshape(-1)
        i1, i2 = order[pair], order[pair + 1]
        bad = side[i1] == side[i2]
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            return Verdict(False, f"the two tets on face {F[i1[k]].tolist()} lie on the same side of it (they overlap)")
    # Exact integers, elementwise in numpy object arrays (in chunks: Python ints are big);
    # |det| is det times the sign known above.
    vol = 0
    for lo in range(0, len(T), _VOLUME_CHUNK):
        part = det6_array(hull.int_coords, T[lo : lo + _VOLUME_CHUNK])
        vol += int((part * s[lo : lo + _VOLUME_CHUNK].astype(np.int64).astype(object)).sum())
    if vol != hull.volume6:
        return Verdict(False, "the tets' total volume differs from the hull's (exact): they cover it more than once")
    return Verdict(True)


def edge_count(tets) -> int:
    """Number of distinct edges of the tets (rows of 4 distinct point indices), vectorised."""
    T = np.sort(as_tet_array(tets), axis=1)
    if len(T) == 0:
        return 0
    E = T[:, [0, 0, 0, 1, 1, 2]] * (int(T.max()) + 1) + T[:, [1, 2, 3, 2, 3, 3]]
    return len(np.unique(E))
