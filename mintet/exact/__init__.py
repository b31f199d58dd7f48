"""Exact minimum tetrahedralizations by integer programming, with exact LP-dual certificates.

The package: :mod:`.model` (the rows, the columns, the space of 4-subsets),
:mod:`.lp` (the master LP through highspy), :mod:`.pricing` (exact reduced
costs and the bound they give), :mod:`.mip`, :mod:`.incumbent` and
:mod:`.solve` (:func:`solve_exact`).  Its certificates are
:class:`mintet.certificate.Certificate` objects (format: README
"Certificates"), re-checked independently by :func:`mintet.certificate.check`.

>>> from mintet.exact import solve_exact
>>> from mintet.solids import solid
>>> solve_exact(solid("cube")).tetrahedra
5
"""

from .model import MAX_POINTS, cell_edges
from .solve import STATUSES, ExactResult, solve_exact

__all__ = ["ExactResult", "solve_exact", "cell_edges", "STATUSES", "MAX_POINTS"]
