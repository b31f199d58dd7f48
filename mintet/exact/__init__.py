"""Exact minimum tetrahedralizations by integer programming, with exact LP-dual certificates.

The package: :mod:`.model` (the rows and columns by rank, the supported
input), :mod:`.lp` (the master LP through highspy), :mod:`.pricing` (exact
reduced costs and the bound they give, by the compiled scan),
:mod:`.distributed` (that scan on Ray workers), :mod:`.mip`,
:mod:`.incumbent`, :mod:`.solve` (:func:`solve_exact`), :mod:`.bound` (the
anytime bound beside a search) and :mod:`.reference` (the numpy scan the
compiled one is tested against).  Its certificates are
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
