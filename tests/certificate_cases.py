"""What the certificate tests share: the solver's exact bound and certificate of a dense dual given by hand,
a hull facet's side, and the octahedron's hand-made certificate."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from mintet import certificate as C
from mintet.exact import model as M
from mintet.exact import pricing
from mintet.exact import reference as R
from mintet.predicates import orient3d_signs
from mintet.problem import prepare
from mintet.solids import solid


def solver_bound(pb, Y, bits, Z=None) -> Fraction:
    """The solver's own exact bound of the dense dual (Y, Z) / 2**bits (Y by triangle code, Z per cell edge)."""
    M.check_supported(pb)
    S = R.space(pb)
    Y, Z = R.check_exact(S, Y, bits, Z)
    Ye = R.effective(S, Y, Z)
    neg, _, _ = R.scan(S, Ye, bits)
    return Fraction(R.bound_numerator(S, Ye, bits, neg, Z), 1 << bits)


def certificate_of(pb, Y, bits, bound, Z=None) -> C.Certificate:
    """The solver's certificate of the dense dual (Y, Z) / 2**bits."""
    Yt = np.asarray(Y, dtype=np.int64)[R.space(pb).tcode]  # by triangle rank
    rows = np.flatnonzero(Yt)
    Mo = M.model(pb)
    Z = np.zeros(Mo.n_cells, dtype=np.int64) if Z is None else np.asarray(Z, dtype=np.int64)
    return pricing.certificate_of(Mo, pricing.ExactDual(rows, Yt[rows], Z, bits), bound)


def facet_side(pb, tri) -> int:
    """The side of the hull facet tri that the other points lie on (its h_t)."""
    a, b, c = tri
    o = next(v for v in range(pb.n) if v not in tri)
    return int(orient3d_signs(pb.points, np.array([[a, b, c, o]]))[0])


def independent_facets(pb) -> list[tuple[int, int, int]]:
    """Greedily, hull facets no two of which share an edge (no 4-subset holds two of them)."""
    out: list[tuple[int, int, int]] = []
    for p in pb.hull.polygons:
        f = tuple(sorted(int(v) for v in p))
        if all(len(set(f) & set(g)) < 2 for g in out):
            out.append(f)
    return out


def octahedron_certificate():
    """(problem, the certificate's JSON, its facets): dual +-1 on four alternate facets of the
    octahedron, denominator 1, bound exactly 4 (its minimum)."""
    pb = prepare(solid("octahedron"))
    facets = independent_facets(pb)
    assert len(facets) == 4
    cert = C.Certificate(1, facets, [facet_side(pb, f) for f in facets], [], Fraction(4), 4)
    return pb, C.to_json(cert), facets


def exact_sign(P, row) -> int:
    """The sign of orient3d on the points P[row], in Fractions (no floating point)."""
    A, B, Cc, D = ([Fraction(float(x)) for x in P[i]] for i in row)
    u, v, w = ([B[j] - A[j] for j in range(3)], [Cc[j] - A[j] for j in range(3)], [D[j] - A[j] for j in range(3)])
    e = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
    return (e > 0) - (e < 0)
