"""The anytime lower bound beside a search: the LP / pricing side of the exact solver in a child process.

``mintet solve --bound`` starts a :class:`Bounder` before its search: a
child process runs :func:`mintet.exact.solve_exact` with ``bound_only`` (column
generation and exact pricing, no MIP) within the same time budget, on the
cores the search leaves free.  When the search is done, :meth:`Bounder.finish`
collects the best exact bound L proven so far and compares it with the
search's best t: gap G = t - L tetrahedra, g = 100 G / L percent (relative to
the bound: the larger, safer figure).  Ctrl-C interrupts the child as well;
it returns the best bound it has, which :meth:`Bounder.finish` still reports.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import signal
import time

import numpy as np

__all__ = ["Bounder", "gap_text", "BOUND_MIN_N"]

# ``solve --bound`` is on by default above this many points when a time budget is given
# (up to it, the exact solver proves the result outright).
BOUND_MIN_N = 40


def gap_text(tetrahedra: int, lower_bound: int) -> str:
    """'lower bound L, gap G (g %)' with g = 100 G / L."""
    g = tetrahedra - lower_bound
    pct = 100.0 * g / lower_bound if lower_bound > 0 else float("inf")
    return f"lower bound {lower_bound}, gap {g} ({pct:.2f} %)"


def _child(points, seconds: float, threads: int, conn) -> None:
    from .solve import solve_exact

    # The parent stops us with SIGINT; a command started in the background of a shell (`&`,
    # nohup) inherits SIGINT ignored, and then the bound so far would never come back.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    def rose(t: float, b, tets: int) -> None:
        conn.send(("bound", t, float(b)))

    try:
        r = solve_exact(points, time_limit=seconds, bound_only=True, threads=threads, on_bound=rose)
        # A second SIGINT (Ctrl-C reaches this process and the parent's stop() follows) must not cut the answer.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        conn.send(("done", dict(lower_bound=int(r.exact_lower_bound), bound=None if r.certificate is None
                                else float(r.certificate.bound), tets=np.asarray(r.tets), history=r.history,
                                seconds=r.seconds, rounds=r.lp_rounds, columns=r.columns,
                                interrupted=r.interrupted), r.certificate))
    except KeyboardInterrupt:  # before the solve's own loop started: nothing proven beyond Euler
        conn.send(("done", None, None))
    finally:
        conn.close()


class Bounder:
    """A child process proving a lower bound on the points for ``seconds`` (started at once).

    ``threads``: the pricing scan's threads in the child (default: the cores
    the ``search_cores`` leave, at least one).
    """

    def __init__(self, points, seconds: float, search_cores: int = 1, threads: int | None = None):
        from ..problem import prepare

        self.problem = prepare(points)
        self.seconds = float(seconds)
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        self.threads = threads or max(1, cores - search_cores)
        self.t0 = time.perf_counter()
        ctx = mp.get_context("spawn")  # no forked copy of the search's threads or Ray state
        self._conn, child = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_child, args=(self.problem.points, self.seconds, self.threads, child),
                                 daemon=True)
        self._proc.start()
        child.close()
        self.certificate = None
        self.tets = None
        self.top: float | None = None  # the highest bound the child has reported so far
        self._answer: tuple | None = None  # the child's ("done", data, certificate), once it came
        self._stopped = False  # stop() was called: the bound is cut short, even if the child had not begun

    def _receive(self, msg: tuple) -> None:
        if msg[0] == "bound":
            self.top = msg[2] if self.top is None else max(self.top, msg[2])
        else:
            self._answer = msg

    def proves(self, tetrahedra: int) -> bool:
        """Whether the bound proven so far reaches ``tetrahedra`` (what the child has sent; never waits).

        The rises come as floats of exact bounds, and rounding to a double is
        monotone, so their ceiling never exceeds the exact one: a true answer
        is one :meth:`finish` confirms exactly.
        """
        try:
            while self._answer is None and self._conn.poll():
                self._receive(self._conn.recv())
        except (EOFError, OSError):
            pass
        return self.top is not None and math.ceil(self.top) >= tetrahedra

    def finish(self, best=None, grace: float | None = None) -> dict:
        """The bound's report beside the better of the search's ``best`` (anything with ``.tetrahedra``,
        or None) and the child's own incumbent (kept in :attr:`tets`), as plain JSON data.

        Waits until the budget (plus ``grace``, default 10 % or at least 5 s,
        for the scan under way) is over, then interrupts the child, which
        answers with the best bound so far.
        """
        grace = max(5.0, 0.1 * self.seconds) if grace is None else grace
        end = self.t0 + self.seconds + grace
        interrupted = False
        while self._answer is None:
            left = end - time.perf_counter()
            if left <= 0 and not interrupted and self._proc.is_alive():
                os.kill(self._proc.pid, signal.SIGINT)  # the child returns its best bound so far
                interrupted = True
                end = time.perf_counter() + max(30.0, self.seconds)
                continue
            if left <= 0 and interrupted:
                break
            try:
                if not self._conn.poll(min(max(left, 0.05), 1.0)):
                    if not self._proc.is_alive() and not self._conn.poll():
                        break
                    continue
                self._receive(self._conn.recv())
            except (EOFError, OSError):
                break
        data = None
        if self._answer is not None:
            data, self.certificate = self._answer[1], self._answer[2]
        self._proc.join(timeout=5)
        if self._proc.is_alive():
            self._proc.kill()
        self.tets = None if data is None else data["tets"]
        n = self.problem.n
        counts = ([int(best.tetrahedra)] if best is not None else []) + ([len(self.tets)] if self.tets is not None else [])
        if not counts:
            raise KeyboardInterrupt  # nothing to report: neither a search result nor a bound
        t = min(counts)  # the child's own incumbent can be the better one (early in a hot anneal)

        if data is None:  # nothing beyond Euler's t >= n - 3
            L, hist, seconds = n - 3, [], time.perf_counter() - self.t0
        else:
            L, hist, seconds = min(int(data["lower_bound"]), t), data["history"], data["seconds"]
        return dict(lower_bound=L, gap=t - L, gap_percent=100.0 * (t - L) / L if L > 0 else math.inf,
                    bound=None if data is None else data["bound"], seconds=seconds,
                    history=[[round(a, 3), b, c] for a, b, c in hist], threads=self.threads,
                    interrupted=bool(self._stopped or interrupted or (data or {}).get("interrupted")))

    def stop(self) -> None:
        """Interrupt the child at once (Ctrl-C in the parent reaches it too)."""
        self._stopped = True
        if self._proc.is_alive():
            os.kill(self._proc.pid, signal.SIGINT)
