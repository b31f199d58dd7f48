"""mintet as a library: tetrahedralize a convex polyhedron, read point files, verify a result.

The calls behind ``import mintet`` (README "Use it as a library"):
:func:`tetrahedralize` runs ``mintet solve``'s search and, where it is cheap,
the exact solver's proof; :func:`verify` is ``mintet verify``'s exact check;
:func:`load_points` reads every format of ``mintet.formats.READ_FORMATS``.
Bad input raises :class:`mintet.InputError` with a one-line message.
"""

from __future__ import annotations

import numbers
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
from numpy.typing import ArrayLike

from mintet.errors import InputError, NotConvexError
from mintet.formats import read_points

if TYPE_CHECKING:
    from mintet.reference.verify import Verdict

__all__ = ["tetrahedralize", "TetrahedralizeResult", "load_points", "verify"]

_PROVE = {"auto": "auto", "yes": "yes", "no": "no", True: "yes", False: "no"}
_PROVE_SECONDS = 60  # the exact solver's limit; the bound it proved by then is kept


@dataclass(frozen=True, repr=False, eq=False)
class TetrahedralizeResult:
    """What :func:`tetrahedralize` found: the tets, their counts, and what is proven about them.

    ``tets``: (t, 4) int64 indices into ``points``, each row positively
    oriented (det[p1 - p0, p2 - p0, p3 - p0] > 0, the VTK / Gmsh / TetGen
    order).  ``lower_bound``: every tetrahedralization of these points has at
    least this many tetrahedra, proven exactly (the LP-dual ``certificate``,
    or Euler's t >= n - 3 when there is no internal edge); None when no proof
    ran.  ``certificate``: that dual as the JSON object of README
    "Certificates" (``mintet.certificate.check`` re-derives its bound), or None.
    ``interrupted``: the caller's ``stop`` ended the search early (no proof ran).
    """

    points: np.ndarray
    tets: np.ndarray
    internal_edges: int
    lower_bound: int | None
    certificate: dict | None
    method: str
    seed: int
    seconds: float
    interrupted: bool

    @property
    def tetrahedra(self) -> int:
        """The number of tetrahedra t (= internal_edges + n - 3)."""
        return len(self.tets)

    @property
    def proven(self) -> bool:
        """Is ``tetrahedra`` proven minimal (the lower bound reaches it)?"""
        return self.lower_bound is not None and self.lower_bound >= self.tetrahedra

    def __repr__(self) -> str:
        if self.lower_bound is not None:
            bound = "proven optimal" if self.proven else f"lower bound {self.lower_bound}"
        else:
            bound = "interrupted, no proof attempted" if self.interrupted else "no proof attempted"
        return (f"TetrahedralizeResult(n={len(self.points)}, tetrahedra={self.tetrahedra}, "
                f"internal_edges={self.internal_edges}, {bound}, method={self.method!r}, seed={self.seed})")


def tetrahedralize(points: ArrayLike, *, method: str = "memetic", seconds: float | None = None, seed: int = 0,
                   prove: str | bool = "auto", workers: int = 1, address: str | None = None,
                   stop: Callable[[], bool] | None = None,
                   on_improvement: Callable[[float, int], None] | None = None) -> TetrahedralizeResult:
    """A tetrahedralization of the convex hull of ``points`` with few tetrahedra, using only those points.

    ``points``: (n, 3) coordinates of points in convex position (every point
    a corner; :func:`mintet.hull_corners` picks the corners of any cloud).
    ``method``: "memetic" (the strongest search), "islands", "ga" (the
    paper's genetic algorithm) or "local-search"; ``seconds``: an anytime
    budget for "memetic" and "islands" (the result then depends on the
    machine's speed; "memetic" on 400 points or more under a short budget is
    one anneal over it, and on 500 or more without a budget three counted anneals, README
    "What it does"); ``seed``: the same seed gives the same result.
    ``prove``: "auto" (the exact solver for n <= 40), "yes"/True, "no"/False;
    the exact solver stops after 60 s with the bound it proved by then.
    ``workers``: Ray workers for "memetic" and "islands" (a private local Ray
    when above 1), or ``address`` (HOST:PORT, "auto"): a running Ray cluster;
    without ``seconds`` the same seed gives the same result with any number of workers.
    ``stop``: asked between generations (and anneal pieces) of "memetic" and
    "islands"; once it returns True the search ends with its best so far,
    ``interrupted`` is True and no proof is started (a thread or a GUI can end it).
    ``on_improvement(seconds, tetrahedra)`` hears each new best of the search
    as it is found (a progress display; the result may still improve on it).
    The result is verified exactly before it is returned.

    >>> import mintet
    >>> cube = [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    >>> r = mintet.tetrahedralize(cube, seed=1)
    >>> r.tetrahedra, r.internal_edges, r.proven, r.tets.shape
    (5, 0, True, (5, 4))
    >>> bool(mintet.verify(cube, r.tets))
    True
    """
    from mintet.islands.solve import METHODS, solve
    from mintet.problem import prepare
    from mintet.reference.verify import verify as exact_verify
    from mintet.render import oriented

    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose from: {', '.join(METHODS)}")
    mode = _PROVE.get(prove) if isinstance(prove, (str, bool)) else None
    if mode is None:
        raise InputError(f"prove must be 'auto', 'yes', 'no', True or False, got {prove!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if seconds is not None and (isinstance(seconds, bool) or not isinstance(seconds, numbers.Real)):
        raise InputError(f"seconds must be a number of seconds or None, got {seconds!r}")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)):
        raise InputError(f"workers must be a positive integer, got {workers!r}")
    if address is not None and not isinstance(address, str):
        raise InputError(f"address must be a Ray address (HOST:PORT or 'auto') or None, got {address!r}")
    if stop is not None and not callable(stop):
        raise InputError(f"stop must be a function of no arguments returning a bool, or None, got {stop!r}")
    if on_improvement is not None and not callable(on_improvement):
        raise InputError(f"on_improvement must be a function of (seconds, tetrahedra), or None, got {on_improvement!r}")
    try:
        problem = prepare(points)
    except NotConvexError as exc:
        raise NotConvexError(f"{exc}; mintet.hull_corners(points) gives the corners of their hull") from None
    heard = None if on_improvement is None else (
        lambda seconds, internal_edges, island: on_improvement(seconds, internal_edges + problem.n - 3))
    r = solve(problem, method, int(seed), None if seconds is None else float(seconds), prove="no",
              workers=int(workers), address=address, stop=stop, on_improvement=heard)
    interrupted = bool(r.details.get("interrupted", False))
    best, lower, cert = r.best, r.lower_bound, None  # no internal edge: solve's Euler bound n - 3, no certificate
    if lower is None and not interrupted and (mode == "yes" or (mode == "auto" and problem.n <= _prove_max_n())):
        best, lower, cert = _prove(problem, best)
    verdict = exact_verify(problem, best.tet_array())
    if not verdict:  # never hand out an unverified tetrahedralization
        raise RuntimeError(f"mintet produced an invalid tetrahedralization: {verdict.reason}")
    return TetrahedralizeResult(problem.points, oriented(problem.points, best.tet_array()), best.internal_edges,
                                lower, cert, method, int(seed), r.seconds, interrupted)


def _prove_max_n() -> int:
    from mintet.islands.solve import PROVE_MAX_N

    return PROVE_MAX_N


def _prove(problem, best):
    """The exact solver seeded with ``best``: the better tetrahedralization, its exact bound, the certificate."""
    from mintet.certificate import to_json
    from mintet.exact import solve_exact

    ex = solve_exact(problem, time_limit=_PROVE_SECONDS, seed_tets=best.tet_array())
    if ex.tetrahedra < best.tetrahedra:
        best = ex.tetrahedralization
    # The exact part only (HiGHS's MIP bound has no certificate anyone can re-check), and never below
    # Euler's t >= n - 3, which holds for every tetrahedralization even when no dual came in time.
    lower = max(int(ex.exact_lower_bound), problem.n - 3)
    return best, lower, None if ex.certificate is None else to_json(ex.certificate)


def load_points(path: str | os.PathLike) -> np.ndarray:
    """The (n, 3) float64 points of a file in any format mintet reads (by extension), validated.

    Meshes (.obj, .stl, .ply, .off, .vtk, .vtu, .msh, .xdmf) give their vertices,
    exact repeats merged (the first occurrence kept, in file order); point lists
    (.csv, .xyz, .txt, .npy, .json, .topcom, .node) give their points as listed.

    >>> import os, tempfile, mintet
    >>> path = os.path.join(tempfile.mkdtemp(), "tet.json")
    >>> with open(path, "w") as f:
    ...     _ = f.write('{"points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]}')
    >>> mintet.load_points(path).tolist()[1]
    [1.0, 0.0, 0.0]
    """
    return read_points(path)


def verify(points: ArrayLike, tets: ArrayLike) -> "Verdict":
    """The exact verdict on whether ``tets`` tetrahedralize the hull of ``points``: truthy, or falsy with a reason.

    Checked as ``mintet verify`` does: no degenerate tet, every face a hull
    facet used once or shared by two tets on opposite sides, the exact volume
    sum equal to the hull's.  InputError when ``points`` are no valid input.

    >>> import mintet
    >>> cube = [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    >>> mintet.verify(cube, [[0, 1, 2, 4], [1, 2, 3, 7], [1, 4, 5, 7], [2, 4, 6, 7], [1, 2, 4, 7]]).ok
    True
    >>> v = mintet.verify(cube, [[0, 1, 2, 4], [1, 2, 3, 7]])
    >>> v.ok, v.reason
    (False, 'face [1, 2, 4] bounds one tet but is not a hull facet (a gap)')
    """
    from mintet.problem import prepare
    from mintet.reference.verify import verify as exact_verify

    return exact_verify(prepare(points), tets)
