"""The integer program: its rows, its columns and the space of all 4-subsets.

The model (De Loera, Hosten, Santos, Sturmfels: the universal polytope)
----------------------------------------------------------------------
One variable x_s in {0, 1} per non-degenerate 4-subset s of the n points (a
candidate tetrahedron).  For a triangle t = abc (a < b < c) and a tet s = t + d
let A[t, s] = orient(a, b, c, d) in {+1, -1}: the side of t that s lies on.

- every triangular hull facet t:  sum over s containing t of x_s = 1
                           (written as sum A[t, s] x_s = h_t, h_t = the
                           common side sign);
- every edge uw of a polygonal hull facet F (four or more corners): the
                           triangles uwz of F are covered once in all,
                           sum over z in F, s containing uwz of x_s = 1
                           (a "cell row"; F's triangles get no row of their own);
- every other triangle t:  sum A[t, s] x_s = 0  (as many tets on its positive
                           side as on its negative side);
- volume (simplicial hulls only): sum vol(s) x_s = vol(hull);
- minimise sum x_s (the number of tetrahedra).

Why the 0/1 solutions are exactly the tetrahedralizations (the points are in
convex position: every point is a vertex, so no three are collinear and no
point lies in a triangle or a tet spanned by others; coplanar interior
quadruples are allowed):

1. Let f(p) = sum x_s [p in s].  Walk between generic points of the hull's
   interior; f can only change where the path crosses a plane spanned by
   three points, at a generic point p of it.  The tets with p on their
   boundary have p in the relative interior of a face lying in that plane, so
   the jump of f is the sum over the triangles t of that plane containing p of
   (tets on t's far side - tets on its near side) = 0 by the equations.  Just
   inside a triangular hull facet exactly one tet is present (the facet
   equation); just inside a polygonal facet F near the middle of its edge
   uw, the tets present are exactly those on a triangle uwz of F, once in
   all (the cell row).  So f = 1 almost everywhere in the hull: the chosen
   tets cover the hull and have pairwise disjoint interiors.  (The argument
   is linear in x: every real solution has f = 1 a.e., so it satisfies the
   volume equation, which therefore cuts nothing; nor would a row for every
   cell of a polygonal facet's diagonals, or "each triangle of F at most
   once".  The volume row is kept on simplicial hulls, where its dual folds
   into the triangle duals, see :class:`Space`.)
2. Face to face: for a face F of a chosen tet and a point q in F's relative
   interior, the chosen tets containing F cover a neighbourhood of q inside
   the hull -- for a triangle, its equation gives the partner on the other
   side; for an edge, the tets around it, chained through their triangles,
   sweep a full turn (or the half-turn between two boundary triangles:
   corners are in convex position, so a boundary triangle's neighbours near
   q are boundary triangles or the tets' own partners).  A chosen
   tet containing q but not F would overlap one of them.  So if q lies in two
   chosen tets, the smallest faces containing q in each are equal; hence any
   two chosen tets meet in a common face.
   Conversely every tetrahedralization satisfies all equations.

With interior coplanarities (four points on a plane through the hull) the
coplanar 4-subsets are simply not columns, and every triangle in that plane
keeps its own equation; the argument above holds unchanged.  On a polygonal
facet, two triangles of corners that overlap would give overlapping tets
(f = 2 near the overlap), so the boundary triangles of a solution tile every
facet, edge to edge (no three corners are collinear).  Checked against an
exhaustive search over every triangulation of the facets (tests/test_exact.py).
"""

from __future__ import annotations

import math
import weakref
from itertools import combinations

import numpy as np

from ..errors import InputError
from ..predicates import orient3d_signs, plane_signs
from ..problem import Problem, prepare

__all__ = ["MAX_POINTS", "MAX_FACET_CORNERS", "Model", "model", "cell_edges", "check_supported"]

# The compiled pricing holds one int64 dual per triangle (C(n, 3): 1.3 GB at
# n = 1000) and computes every orientation on the fly; the master LP and the
# certificate hold only the rows they use.
MAX_POINTS = 1000
# The model lists every triangle of a polygonal facet (its row is its cells').  While the first
# master counted a facet's chords as hull edges, a prism over a 100-gon took 112 s and 4.7 GB under
# a 10 s limit; since it counts the sides, 13.5 s and 182 MB (the seeds take 6 s), but its LP bound
# stays far from the optimum (197 against 245 after 240 s), and at 200 corners the seeds alone take
# 13 s.  Facets up to 64 corners are where proofs come (a 40-gon prism in 43 s).
MAX_FACET_CORNERS = 64


def _comb(m: np.ndarray, k: int) -> np.ndarray:
    m = m.astype(np.int64)
    out = np.ones_like(m)
    for i in range(k):
        out = out * (m - i)
    return out // math.factorial(k)


class Model:
    """The rows and columns of the integer program, by lexicographic rank, with no table of all of them.

    Columns are the 4-subsets a < b < c < d in lexicographic order, rows the
    triangles a < b < c in lexicographic order (their rank r; master row id
    1 + r), then one cell row per edge of a polygonal hull facet (row id
    1 + C(n, 3) + its index in :attr:`cell_edges`).  Row id 0 is unused (the
    volume row, which the facet rows imply, is not part of the model: without
    it every dual is supported on the rows of the master).  Ranks convert
    arithmetically (:meth:`quads`, :meth:`quad_rank`, :meth:`triangles`,
    :meth:`triangle_rank`), the same ranks as ``mintet._core.price``'s.

    >>> from mintet.solids import solid
    >>> from mintet.problem import prepare
    >>> M = Model(prepare(solid("cube")))
    >>> M.quads(M.quad_rank([[0, 1, 2, 7]])).tolist()
    [[0, 1, 2, 7]]
    """

    def __init__(self, problem: Problem):
        n = self.n = problem.n
        self.points = P = problem.points
        m = n - 1 - np.arange(n, dtype=np.int64)  # elements after x
        z = np.zeros(1, dtype=np.int64)
        self.p2 = np.concatenate([z, np.cumsum(m)])
        self.t3 = np.concatenate([z, np.cumsum(_comb(m, 2))])
        self.t4 = np.concatenate([z, np.cumsum(_comb(m, 3))])
        self.T = int(self.t3[-1])  # triangles
        self.N = int(self.t4[-1])  # 4-subsets
        polys = [tuple(int(v) for v in p) for p in problem.hull.polygons]
        # Hull side sign h_t of each triangular facet: every tet on it has A[t, s] = h_t.
        F = np.sort(np.array([p for p in polys if len(p) == 3], dtype=np.int64).reshape(-1, 3), axis=1)
        other = np.array([min(set(range(4)) - set(f)) for f in F.tolist()], dtype=np.int64).reshape(-1)
        self.hull_rank = self.triangle_rank(F)
        self.hull_sign = orient3d_signs(P, np.column_stack([F, other])).astype(np.int64) if len(F) \
            else np.zeros(0, dtype=np.int64)
        # Polygonal facets: their triangles get no row of their own; each polygon edge uw
        # gets the cell row "the facet triangles on uw are covered exactly once".  ptri_rank
        # lists those triangles (sorted), ptri_sign their h_t, ptri_cells the cell rows of
        # their polygon edges (padded with n_cells, an always-zero slot).
        self.cell_edges: list[tuple[int, int]] = []
        self.cell_facets: list[tuple[int, ...]] = []
        rows: list[tuple[int, int, list[int]]] = []
        for p in polys:
            if len(p) == 3:
                continue
            k = len(p)
            edge_id = {frozenset((p[i], p[(i + 1) % k])): len(self.cell_edges) + i for i in range(k)}
            self.cell_edges += [(p[i], p[(i + 1) % k]) for i in range(k)]
            self.cell_facets += [tuple(sorted(p))] * k
            x = next(v for v in range(n) if v not in p)  # off the facet's plane: its corners are all on it
            trip = np.array(list(combinations(sorted(p), 3)), dtype=np.int64)
            sides = orient3d_signs(P, np.column_stack([trip, np.full(len(trip), x)]))
            for r, (a, b, c), h in zip(self.triangle_rank(trip).tolist(), trip.tolist(), sides.tolist()):
                ids = [edge_id[e] for e in (frozenset((a, b)), frozenset((a, c)), frozenset((b, c))) if e in edge_id]
                rows.append((r, int(h), ids))
        self.n_cells = len(self.cell_edges)
        rows.sort()
        self.ptri_rank = np.array([r for r, _, _ in rows], dtype=np.int64)
        self.ptri_sign = np.array([h for _, h, _ in rows], dtype=np.int64)
        self.ptri_cells = np.full((len(rows), 3), self.n_cells, dtype=np.int64)
        for i, (_, _, ids) in enumerate(rows):
            self.ptri_cells[i, :len(ids)] = ids
        # The polytope's edges: a polygonal facet's sides, not its chords (rich_columns' "hull edges").
        self.hull_edges = [tuple(map(int, divmod(int(e), n)))
                           for e in sorted(problem.hull.edge_codes - problem.hull.diagonals)]
        self._valid: int | None = None

    # -- ranks ---------------------------------------------------------------------
    def triangle_rank(self, tris) -> np.ndarray:
        """Lexicographic ranks of sorted triangles (k, 3)."""
        t = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        return self.t3[a] + self.p2[b] - self.p2[a + 1] + (c - b - 1)

    def triangles(self, r) -> np.ndarray:
        """The sorted triangles (k, 3) of lexicographic ranks r."""
        r = np.asarray(r, dtype=np.int64).reshape(-1)
        a = np.searchsorted(self.t3, r, side="right") - 1
        r2 = r - self.t3[a] + self.p2[a + 1]
        b = np.searchsorted(self.p2, r2, side="right") - 1
        return np.column_stack([a, b, b + 1 + (r2 - self.p2[b])])

    def quad_rank(self, quads) -> np.ndarray:
        """Column indices (lexicographic ranks) of sorted quads (k, 4)."""
        Q = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
        return self.t4[Q[:, 0]] + self.triangle_rank(Q[:, 1:]) - self.t3[Q[:, 0] + 1]

    def quads(self, g) -> np.ndarray:
        """The sorted quads (k, 4) of column indices g."""
        g = np.asarray(g, dtype=np.int64).reshape(-1)
        a = np.searchsorted(self.t4, g, side="right") - 1
        return np.column_stack([a, self.triangles(g - self.t4[a] + self.t3[a + 1])])

    # -- columns ---------------------------------------------------------------------
    def signs(self, g) -> np.ndarray:
        """Exact orientation signs of the columns g (0: a coplanar 4-subset, no column)."""
        from .. import _core

        return np.asarray(_core.quad_signs(self.points, np.ascontiguousarray(self.quads(g))), dtype=np.int8)

    def all_columns(self) -> np.ndarray:
        """Every non-degenerate column (for small n: the single master)."""
        g = np.arange(self.N, dtype=np.int64)
        return g[self.signs(g) != 0]

    def rich_columns(self, k: int = 3) -> np.ndarray:
        """The non-degenerate columns with at least k >= 3 edges of the polytope (its facets' sides).

        At the LP optimum most columns of small reduced cost have three or more
        hull edges (n = 30: 8% of all columns, 58% of the nearly tight ones), so
        they make a good first master.  A polygonal facet's chords do not count:
        with them, three corners of a 48-gon and any fourth point would make
        1.95 million of the 3.3 million columns a first master PDLP cannot solve
        in minutes (results/exact-incumbent/).
        """
        from .. import _core

        g = np.asarray(_core.rich_columns(self.n, self.hull_edges, k), dtype=np.int64)
        return g[self.signs(g) != 0]


_CACHE: "weakref.WeakKeyDictionary[Problem, Model]" = weakref.WeakKeyDictionary()


def model(problem: Problem) -> Model:
    """The :class:`Model` of a prepared problem, built once per problem."""
    M = _CACHE.get(problem)
    if M is None:
        M = Model(problem)
        _CACHE[problem] = M
    return M


def cell_edges(problem) -> list[tuple[int, int]]:
    """The polygon edges (u, w) of the cover rows, in the order of the solver's cell duals.

    Every hull facet with four or more corners, in ``problem.hull.polygons``
    order, contributes its edges p[i] p[i+1] in cyclic order; the row of edge
    uw says: the triangles uwz of that facet are covered exactly once.
    """
    problem = prepare(problem)
    check_supported(problem)
    return list(model(problem).cell_edges)


def check_supported(problem: Problem) -> None:
    """InputError for inputs the triangle equations do not model (see the module docstring)."""
    n = problem.n
    if n > MAX_POINTS:
        raise InputError(f"exact: at most {MAX_POINTS} points are supported (C(n, 4) columns), got {n}")
    k = max(len(p) for p in problem.hull.polygons)
    if k > MAX_FACET_CORNERS:
        raise InputError(f"exact: hull facets of at most {MAX_FACET_CORNERS} corners are supported (beyond, "
                         f"the bound stays far from the optimum), got one of {k}")
    # Every facet plane holds exactly its polygon's corners: the cell rows and the
    # "ignored" polygon triangles rest on it.  Decided here from the exact signs,
    # independently of how the hull labels its facets.
    polys = problem.hull.polygons
    F = np.array([p[:3] for p in polys], dtype=np.int64).reshape(-1, 3)
    S = plane_signs(problem.points, F)
    for r, p in enumerate(polys):
        on = np.flatnonzero(S[r] == 0)
        if sorted(on.tolist()) != sorted(int(v) for v in p):
            raise InputError(f"exact: hull facet {tuple(int(v) for v in p)} does not hold exactly the points "
                             f"on its plane ({', '.join(map(str, on[:10].tolist()))})")
    used = np.zeros(n, dtype=bool)
    used[[int(v) for p in polys for v in p]] = True
    if not used.all():
        raise InputError(f"exact: point {int(np.flatnonzero(~used)[0])} is not a hull vertex")
