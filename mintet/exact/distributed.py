"""The pricing scan on Ray: one task per block of first vertices, merged into exactly the in-process answer.

Each task scans the columns whose first vertex lies in its block
(:func:`mintet.exact.pricing.blocks`: blocks of about equal numbers of
columns) with the compiled scan; the negative sums add up exactly, the
candidates are merged by (reduced cost, column) -- the order each block
already uses --, the selections concatenate in column order.  So the result
is identical to :func:`mintet.exact.pricing.price` in one process, whatever
the number of workers.  Per round the driver ships the points, the nonzero
duals (16 bytes each) and the master's columns (8 bytes each) once, through
Ray's object store; each task returns its candidates and selection.  A
worker makes the duals ready for scanning (``_core.PricingDuals``: dense by
triangle, with the prune tables) once per scan, not once per block.

Ray is imported only when a :class:`RayPricing` is made, so the solver runs
without it.

>>> from mintet.exact import solve_exact                      # doctest: +SKIP
>>> with RayPricing(workers=2) as pool:                        # doctest: +SKIP
...     r = solve_exact(points, executor=pool)
"""

from __future__ import annotations

import uuid
from contextlib import ExitStack

import numpy as np

from ..errors import InputError
from .model import Model
from .pricing import blocks

__all__ = ["RayPricing", "as_arrays"]


# This worker's duals of the scan it last took part in: (scan key, _core.PricingDuals).  Making them
# ready (dense duals and prune tables over all C(n, 3) triangles) costs as much as scanning a block of
# a few million columns, so a worker given several blocks of one scan makes them once.  One scan
# is kept, so a worker holds at most one scan's duals between rounds.
_READY: list = [None, None]


def _price_block(key: str, points, rows, W, present, args: dict, lo: int, hi: int) -> dict:
    from .. import _core

    if _READY[0] != key:
        _READY[:] = [None, None]  # free the last scan's duals before making these
        _READY[:] = [key, _core.PricingDuals(points, rows, W, **args)]
    return as_arrays(_READY[1].scan(present, threads=1, first_lo=lo, first_hi=hi))


def as_arrays(r: dict) -> dict:
    """A scan's dict with numpy arrays in place of the binding's (plain data for Ray to return)."""
    return {k: ([np.asarray(x) for x in v] if isinstance(v, list) else (np.asarray(v) if hasattr(v, "__array__") else v))
            for k, v in r.items()}


class RayPricing:
    """Runs pricing scans as Ray tasks: on the Ray already running in this process, on the cluster
    at ``address``, or on a local Ray of ``workers`` CPUs that it starts (and stops on close) --
    all through :func:`mintet.raysession.ray_session`.

    ``tasks`` (default 4 per CPU) is the number of blocks a scan is split into.
    Raises InputError with one line when Ray cannot be started or joined.
    """

    def __init__(self, address: str | None = None, workers: int | None = None, tasks: int | None = None):
        try:
            import ray  # noqa: F401 -- only to say what is missing in one line
        except ImportError:
            raise InputError("distributed pricing needs Ray (pip install ray)") from None
        from mintet.raysession import ray_session

        # The one way mintet starts or joins Ray (and leaves a running one alone).
        self._session = ExitStack()
        self.ray = self._session.enter_context(ray_session(address, workers))
        cpus = int(self.ray.cluster_resources().get("CPU", 1))
        self.workers = max(1, min(workers, cpus) if workers else cpus)
        self.tasks = tasks or 4 * self.workers
        self._remote = self.ray.remote(num_cpus=1, max_retries=2)(_price_block)

    def scan(self, M: Model, rows: list, W: list, present: np.ndarray, args: dict) -> list[dict]:
        """The compiled scan's answer (``_core.price_many``) for each block of first vertices (merged by the caller)."""
        ray = self.ray
        refs = [ray.put(x) for x in (M.points, rows, W, present)]
        key = uuid.uuid4().hex  # this scan, for the workers' cache of its duals
        futures = [self._remote.remote(key, *refs, args, lo, hi) for lo, hi in blocks(M, self.tasks)]
        return ray.get(futures)

    def close(self) -> None:
        """Stops the Ray this object started (a joined or already running one stays up)."""
        self._session.close()

    def __enter__(self) -> "RayPricing":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
