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

import weakref
from itertools import combinations

import numpy as np

from ..errors import InputError
from ..predicates import orient3d_signs, plane_signs
from ..problem import Problem, prepare

__all__ = ["MAX_POINTS", "Space", "space", "cell_edges", "check_supported"]

# C(200, 4) = 64.7M columns: a sign byte each and a few seconds per pricing pass.
MAX_POINTS = 200


class Space:
    """All 4-subsets of range(n) in lexicographic order, with their exact orientation signs.

    Chunk a holds the quads (a, b, c, d) with (b, c, d) running over the
    sorted triples with b > a -- a suffix of the lexicographic triple list --
    so every chunk is a few vectorised gathers.  A column's global index is
    its position in this order.
    """

    def __init__(self, problem: Problem):
        n = problem.n
        P = problem.points
        self.n = n
        tri = np.array(list(combinations(range(n), 3)), dtype=np.int64).reshape(-1, 3)
        self.tri = tri
        b, c, d = tri[:, 0], tri[:, 1], tri[:, 2]
        self.k_bc = b * n + c
        self.k_bd = b * n + d
        self.k_cd = c * n + d
        self.tcode = (b * n + c) * n + d
        self.tri_index = np.full(n**3, -1, dtype=np.int64)
        self.tri_index[self.tcode] = np.arange(len(tri))
        self.sfx = np.searchsorted(tri[:, 0], np.arange(n), side="right")
        sizes = len(tri) - self.sfx
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.N = int(self.offsets[-1])
        self.signs = np.empty(self.N, dtype=np.int8)
        for a in range(n - 3):
            lo, hi = self.offsets[a], self.offsets[a + 1]
            T = tri[self.sfx[a]:]
            q = np.column_stack([np.full(len(T), a, dtype=np.int64), T])
            self.signs[lo:hi] = orient3d_signs(P, q)
        self.valid = int(np.count_nonzero(self.signs))
        hull = problem.hull
        polys = [tuple(int(v) for v in p) for p in hull.polygons]
        # Hull side sign h_t of each triangular facet: every tet on it has A[t, s] = h_t.
        F = np.sort(np.array([p for p in polys if len(p) == 3], dtype=np.int64).reshape(-1, 3), axis=1)
        self.hull_codes = (F[:, 0] * n + F[:, 1]) * n + F[:, 2]
        other = np.array([min(set(range(4)) - set(f)) for f in F.tolist()], dtype=np.int64).reshape(-1)
        self.hull_sign = orient3d_signs(P, np.column_stack([F, other])).astype(np.int64) if len(F) \
            else np.zeros(0, dtype=np.int64)
        # Polygonal facets: their triangles get no row of their own; each polygon edge
        # uw gets the cell row "the facet triangles on uw are covered exactly once".
        # ptri marks those triangles, tri_cells lists the cell rows of their polygon
        # edges (-1 padded), tri_sign their h_t.
        T = len(tri)
        self.ptri = np.zeros(T, dtype=bool)
        self.tri_cells = np.full((T, 3), -1, dtype=np.int64)
        tri_sign = np.zeros(T, dtype=np.int64)
        self.cell_edges: list[tuple[int, int]] = []
        for p in polys:
            if len(p) == 3:
                continue
            k = len(p)
            edge_id = {frozenset((p[i], p[(i + 1) % k])): len(self.cell_edges) + i for i in range(k)}
            self.cell_edges += [(p[i], p[(i + 1) % k]) for i in range(k)]
            x = next(v for v in range(n) if v not in p)  # off the facet's plane: its corners are all on it
            trip = np.array(list(combinations(sorted(p), 3)), dtype=np.int64)
            ti = self.tri_index[(trip[:, 0] * n + trip[:, 1]) * n + trip[:, 2]]
            self.ptri[ti] = True
            tri_sign[ti] = orient3d_signs(P, np.column_stack([trip, np.full(len(trip), x)]))
            for r, (a, b, c) in zip(ti.tolist(), trip.tolist()):
                ids = [edge_id[e] for e in (frozenset((a, b)), frozenset((a, c)), frozenset((b, c))) if e in edge_id]
                self.tri_cells[r, :len(ids)] = ids
        self.n_cells = len(self.cell_edges)
        # What pricing.effective() folds, gathered once: codes, h_t and cell rows (-1 -> the zero pad).
        self.ptri_codes = self.tcode[self.ptri]
        self.ptri_sign = tri_sign[self.ptri]
        self.ptri_cells = np.where(self.tri_cells[self.ptri] < 0, self.n_cells, self.tri_cells[self.ptri])
        # The volume row is redundant given the facet rows (module docstring); it is
        # kept for simplicial hulls only, where its dual folds into the triangle duals:
        # mu_t = det(t, o) / (6 V) gives vol(s)/V = sum_t A[t, s] mu_t for every tet s,
        # so a volume-row dual y_v is the triangle dual y_v * mu (exactly, in real
        # arithmetic).  With polygonal facets the sum over a facet's triangles would
        # count its area several times, so there the cell rows alone fix the volume.
        self.volume_row = self.n_cells == 0
        self.volume = problem.hull.volume6 / 6.0 / 8.0 ** problem.hull.shift
        self.mu = np.zeros(n**3)
        if self.volume_row:
            o = P.mean(axis=0)
            A, B, C = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
            det = np.einsum("ij,ij->i", np.cross(B - A, C - A), o - A)
            self.mu[self.tcode] = det / 6.0 / self.volume

    def hull_rich(self, problem: Problem, k: int) -> np.ndarray:
        """Global indices of the non-degenerate columns with at least k hull edges.

        At the LP optimum most columns of small reduced cost have three or more
        hull edges (n = 30: 8% of all columns, 58% of the nearly tight ones), so
        they make a good first master.
        """
        n = self.n
        HE = np.zeros((n, n), dtype=np.int8)
        for e in problem.hull.edge_codes:
            u, v = divmod(e, n)
            HE[u, v] = HE[v, u] = 1
        out = []
        tri = self.tri
        for a in range(n - 3):
            lo, hi = int(self.offsets[a]), int(self.offsets[a + 1])
            T = tri[int(self.sfx[a]):]
            b, c, d = T[:, 0], T[:, 1], T[:, 2]
            cnt = HE[a, b] + HE[a, c] + HE[a, d] + HE[b, c] + HE[b, d] + HE[c, d]
            sel = np.flatnonzero((cnt >= k) & (self.signs[lo:hi] != 0))
            out.append(sel + lo)
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)

    # -- index conversions ----------------------------------------------------
    def quads(self, g: np.ndarray) -> np.ndarray:
        """The sorted quads (k, 4) of global column indices g."""
        g = np.asarray(g, dtype=np.int64)
        a = np.searchsorted(self.offsets, g, side="right") - 1
        rows = self.sfx[a] + (g - self.offsets[a])
        return np.column_stack([a, self.tri[rows]])

    def index(self, quads: np.ndarray) -> np.ndarray:
        """Global column indices of sorted quads (k, 4)."""
        Q = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
        n = self.n
        t = self.tri_index[(Q[:, 1] * n + Q[:, 2]) * n + Q[:, 3]]
        return self.offsets[Q[:, 0]] + t - self.sfx[Q[:, 0]]

_SPACES: "weakref.WeakKeyDictionary[Problem, Space]" = weakref.WeakKeyDictionary()


def space(problem: Problem) -> Space:
    """The column space of a prepared problem, built once per problem."""
    S = _SPACES.get(problem)
    if S is None:
        S = Space(problem)
        _SPACES[problem] = S
    return S


def cell_edges(problem) -> list[tuple[int, int]]:
    """The polygon edges (u, w) of the cover rows, in the order of the solver's cell duals.

    Every hull facet with four or more corners, in ``problem.hull.polygons``
    order, contributes its edges p[i] p[i+1] in cyclic order; the row of edge
    uw says: the triangles uwz of that facet are covered exactly once.
    """
    problem = prepare(problem)
    check_supported(problem)
    return list(space(problem).cell_edges)


def check_supported(problem: Problem) -> None:
    """InputError for inputs the triangle equations do not model (see the module docstring)."""
    n = problem.n
    if n > MAX_POINTS:
        raise InputError(f"exact: at most {MAX_POINTS} points are supported (C(n, 4) columns), got {n}")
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
