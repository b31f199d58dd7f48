"""islands.verification: every stored figure re-derived from the stored points and tets."""

from __future__ import annotations

import pandas as pd

from mintet.islands.verification import verify_runs
from report_rows import real_rows


def test_verify_runs_catches_a_corrupted_tetrahedralization():
    rows = real_rows()
    assert verify_runs(pd.DataFrame(rows)) == []
    bad = [dict(r) for r in rows]
    tets = [list(t) for t in bad[1]["tets"]]
    a, b, c, d = tets[0]
    tets[0] = [a, b, c, next(v for v in range(10) if v not in (a, b, c, d))]  # one tet moved to another apex
    bad[1]["tets"] = tets
    bad[0]["tetrahedra"] += 1  # a count that no longer matches its tets
    problems = verify_runs(pd.DataFrame(bad))
    assert len(problems) == 2
    assert problems[0].startswith("sphere-n10-s0/pulling: stored tetrahedra = 11")
    assert problems[1].startswith("sphere-n10-s1/pulling: stored tetrahedralization is invalid")
