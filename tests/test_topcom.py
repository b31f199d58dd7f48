"""Cross-check with the field's tool: TOPCOM's minimum triangulations equal mintet's proven minima.

TOPCOM (Rambau; Debian package ``topcom``) finds a minimum-cardinality
triangulation of a point configuration by its own exhaustive search, in exact
rational arithmetic, sharing nothing with mintet.  It reads homogeneous
coordinates; each float is passed as its exact binary value p/q.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from fractions import Fraction

import numpy as np
import pytest

from mintet.exact import solve_exact
from mintet.points import sphere
from mintet.problem import prepare
from mintet.solids import solid
from mintet.reference.verify import verify

_TOOL = shutil.which("topcom-points2mintriang") or shutil.which("points2mintriang")
pytestmark = pytest.mark.skipif(
    _TOOL is None, reason="TOPCOM is not installed (Debian: apt-get install topcom; .ci/run installs it)")

INSTANCES = {
    **{f"sphere-{n}-{s}": (sphere, n, s) for n, s in [(8, 1), (9, 2), (10, 1), (10, 4), (11, 2), (11, 3), (12, 1), (12, 5)]},
    **{name: (solid, name, size) for name, size in [("cube", None), ("octahedron", None), ("prism", 10),
                                                    ("antiprism", 8), ("cuboctahedron", None), ("icosahedron", None),
                                                    ("truncated-tetrahedron", None)]},
}


def topcom_minimum(points: np.ndarray) -> np.ndarray:
    """TOPCOM's minimum triangulation of ``points`` as a (t, 4) array of point indices."""
    rows = ",".join("[" + ",".join(str(Fraction(float(x))) for x in p) + ",1]" for p in points)
    out = subprocess.run([_TOOL], input=f"[{rows}]\n", capture_output=True, text=True, timeout=300, check=True).stdout
    # It prints each improvement "T[...] := {{a,b,c,d},...};"; the last is the minimum.
    found = re.findall(r"T\[[^\]]*\]\s*:=\s*\{(.*)\};", out)
    assert found, f"no triangulation in TOPCOM's output: {out[:200]!r}"
    return np.array([list(map(int, t.split(","))) for t in re.findall(r"\{([0-9,]+)\}", found[-1])], dtype=np.int64)


@pytest.mark.parametrize("key", list(INSTANCES))
def test_topcom_and_mintet_agree_on_the_minimum(key):
    make, *args = INSTANCES[key]
    pb = prepare(make(*args))
    assert pb.n <= 12
    tets = topcom_minimum(pb.points)
    assert verify(pb, tets), "TOPCOM's triangulation fails mintet's exact verify"
    r = solve_exact(pb)
    assert r.status in ("certified", "optimal")
    assert r.tetrahedra == len(tets), f"mintet {r.tetrahedra}, TOPCOM {len(tets)}"
