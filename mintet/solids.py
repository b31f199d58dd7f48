"""Classical convex solids, mostly with exact (integer or dyadic) coordinates.

Their facets are polygons and many have coplanar quadruples inside: the
degenerate inputs that 2-2 / 4-4 flips exist for.  Prisms and antiprisms use
float rims; their top and bottom rims are exactly coplanar (equal z) and a
prism's side quadrilaterals are exactly planar (vertical translates), so they
stay degenerate.  The icosahedron and dodecahedron have irrational exact
coordinates: their float versions are just the float points they are, and may
not be degenerate at all (each is checked exactly, like any input).
"""

from __future__ import annotations

from itertools import permutations, product

import numpy as np

from .errors import InputError

__all__ = ["SOLIDS", "solid", "perturb"]

_PHI = (1 + 5**0.5) / 2


def _unique(rows) -> np.ndarray:
    return np.array(sorted(set(tuple(float(x) for x in r) for r in rows)), dtype=np.float64)


def cube(k=None) -> np.ndarray:
    return _unique(product((0, 1), repeat=3))


def octahedron(k=None) -> np.ndarray:
    return _unique([s * np.eye(3)[i] for i in range(3) for s in (1, -1)])


def _rim(k: int, z: float, turn: float = 0.0) -> list:
    t = 2 * np.pi * (np.arange(k) + turn) / k
    return [(float(np.cos(a)), float(np.sin(a)), z) for a in t]


def prism(k: int = 3) -> np.ndarray:
    """Two regular k-gons at z = 0 and z = 1 (2k points)."""
    return np.array(_rim(k, 0.0) + _rim(k, 1.0))


def antiprism(k: int = 4) -> np.ndarray:
    """Two regular k-gons at z = 0 and z = 1, turned by half a step (2k points)."""
    return np.array(_rim(k, 0.0) + _rim(k, 1.0, 0.5))


def cuboctahedron(k=None) -> np.ndarray:
    return _unique(p for a, b in product((1, -1), repeat=2) for p in permutations((a, b, 0)))


def truncated_tetrahedron(k=None) -> np.ndarray:
    pts = [p for p in product((3, -3, 1, -1), repeat=3) if sorted(map(abs, p)) == [1, 1, 3]]
    return _unique(p for p in pts if sum(x < 0 for x in p) % 2 == 0)


def truncated_octahedron(k=None) -> np.ndarray:
    return _unique(p for a, b in product((1, -1), repeat=2) for p in permutations((0, a, 2 * b)))


def rhombic_dodecahedron(k=None) -> np.ndarray:
    return _unique(list(product((1, -1), repeat=3)) + [s * 2 * np.eye(3)[i] for i in range(3) for s in (1, -1)])


def icosahedron(k=None) -> np.ndarray:
    return _unique(np.roll((0.0, a, b * _PHI), r) for a, b in product((1, -1), repeat=2) for r in range(3))


def dodecahedron(k=None) -> np.ndarray:
    pts = list(product((1, -1), repeat=3))
    pts += [np.roll((0.0, a / _PHI, b * _PHI), r) for a, b in product((1, -1), repeat=2) for r in range(3)]
    return _unique(pts)


# name -> (builder, takes a size k, points for size k)
SOLIDS = {
    "cube": (cube, False),
    "octahedron": (octahedron, False),
    "prism": (prism, True),
    "antiprism": (antiprism, True),
    "cuboctahedron": (cuboctahedron, False),
    "truncated-tetrahedron": (truncated_tetrahedron, False),
    "truncated-octahedron": (truncated_octahedron, False),
    "rhombic-dodecahedron": (rhombic_dodecahedron, False),
    "icosahedron": (icosahedron, False),
    "dodecahedron": (dodecahedron, False),
}


def solid(name: str, n: int | None = None) -> np.ndarray:
    """The solid ``name``; prisms and antiprisms take n = 2k points (k >= 3)."""
    if name not in SOLIDS:
        raise InputError(f"unknown solid {name!r}; choose from: {', '.join(SOLIDS)}")
    build, sized = SOLIDS[name]
    if not sized:
        pts = build()
        if n is not None and n != len(pts):
            raise InputError(f"a {name} has {len(pts)} points, not {n}")
        return pts
    if n is None or n < 6 or n % 2:
        raise InputError(f"a {name} needs an even number of points n = 2k >= 6 (got {n})")
    return build(n // 2)


def perturb(points: np.ndarray, eps: float, seed=0) -> np.ndarray:
    """A nearby general-position variant: every coordinate moved by up to eps x the set's size (seeded)."""
    if not 0 < eps <= 1:  # more than the set's size is no nearby variant (and 1e308 overflowed numpy)
        raise InputError(f"perturbation must be a fraction of the size in (0, 1], got {eps}")
    rng = np.random.default_rng(seed)
    scale = float(np.ptp(points, axis=0).max())
    return points + rng.uniform(-eps * scale, eps * scale, size=points.shape)
