"""mintet: tetrahedralizations of convex polyhedra with as few tetrahedra as possible.

>>> import mintet
>>> r = mintet.tetrahedralize([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
>>> r.tetrahedra, r.proven
(2, True)

The library calls (:mod:`mintet.api`) load on first use, so ``import mintet``
stays cheap: no numpy, no island model, no Ray until they are needed.
ARCHITECTURE.md maps the packages.
"""

from typing import TYPE_CHECKING

from mintet.errors import InputError, NotConvexError

if TYPE_CHECKING:  # what type checkers see of the lazy attributes below
    from mintet.api import TetrahedralizeResult, load_points, tetrahedralize, verify  # noqa: F401
    from mintet.corners import hull_corners  # noqa: F401

    __version__: str

__all__ = ["tetrahedralize", "TetrahedralizeResult", "load_points", "verify", "hull_corners", "InputError",
           "NotConvexError", "__version__"]

_LAZY = {
    "tetrahedralize": "mintet.api",
    "TetrahedralizeResult": "mintet.api",
    "load_points": "mintet.api",
    "verify": "mintet.api",
    "hull_corners": "mintet.corners",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    if name == "__version__":
        from mintet.results import mintet_version

        return mintet_version()
    raise AttributeError(f"module 'mintet' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
