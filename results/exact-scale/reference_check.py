"""Re-derive a result's certificate bound with the Python reference checker (its own numpy scan).

    python results/exact-scale/reference_check.py POINTS RESULT.json

`mintet verify` re-derives the bound with the compiled scan; this runs
:func:`mintet.certificate.check` with its default scan instead (the
independent reference, slow: minutes at n = 300).
"""

import json
import sys
import time
from pathlib import Path

from mintet import certificate
from mintet.formats import read_points

points, result = read_points(sys.argv[1]), Path(sys.argv[2])
obj = json.loads(result.read_text())
t0 = time.perf_counter()
r = certificate.check(points, obj["certificate"], obj["tetrahedra"], base=result.parent)
print(f"reference check: ok={r.ok} {r.reason} lower_bound={r.lower_bound} bound={float(r.bound):.6f} "
      f"({time.perf_counter() - t0:.1f} s)")
