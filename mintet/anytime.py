"""One simulated anneal that cools over a time budget: the anytime search for sets too large for a population in it.

A memetic population pays when every member gets a long anneal.  Under a
short budget at large n it cannot: sphere n = 10,000 in 30 s gives each of
its 12 members about 15 annealing steps per point, which leave the
max-degree pulling nearly where it was, while one chain of the same total
length (about 500 steps per point) from that pulling does far better
(results/anytime/).  :func:`timed_anneal` is that chain: the compiled
rejection-free anneal (``mintet._core.Anneal``, the memetic's own), its
temperature falling geometrically from ``t_hot`` to ``t_cold`` over the
whole budget.  It runs in pieces (``Anneal.chain`` walks one state on): after
each piece the measured rate stretches or shrinks the rest of the schedule so
that it ends just before the deadline, and a new best is reported.

How far the schedule gets depends on the machine's speed, so, like every
run under a time budget, the result is not a function of the seed alone.

    >>> from mintet.points import sphere
    >>> r = timed_anneal(sphere(60, 0), 0.5, seed=1)
    >>> r.internal_edges <= r.initial_best
    True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from . import _core
from .chromosome import core_rng
from .errors import InputError
from .ga import verified
from .initializers import pulling
from .problem import prepare

__all__ = ["timed_anneal", "counted_anneal", "TimedAnneal", "wall_clock", "STEPS_PER_SECOND", "CHAIN_STEPS_PER_POINT"]

# The compiled anneal's rate on this project's 2-core machine, about 1 M steps a second on sphere
# n = 500 ... 3000 (0.75 M at n = 10,000; results/anytime/counted-chains.md); islands/solve.py sizes
# its choice between a population and one chain by it, and the first piece here guesses its share
# of the schedule with it.
STEPS_PER_SECOND = 1_000_000
# The first piece measures the rate; later pieces last about 1/PIECES of the budget (at most MAX_PIECE s),
# so that a new best is reported while the chain still runs.
_FIRST_PIECE = 5_000
_PIECES = 40
_MAX_PIECE = 2.0
# A counted chain's length, steps a point: where one chain from the max-degree pulling stops
# improving (sphere n = 500 ... 1000: 2000 and 10,000 steps a point end at the same count,
# results/anytime/counted-chains.md).
CHAIN_STEPS_PER_POINT = 2000


def wall_clock(deadline: float) -> float:
    """The time.time() value of a time.monotonic() ``deadline``: one that Ray actors and the
    compiled anneals (``AnnealParams.deadline``) read alike on every node."""
    return time.time() + (deadline - time.monotonic())


@dataclass
class TimedAnneal:
    """What :func:`timed_anneal` found: the best chromosome (verified) and how the chain went.

    ``completed``: the schedule reached ``t_cold`` (else the deadline cut it);
    ``cooled``: the share of the schedule run (1.0 when completed);
    ``history``: (seconds, internal edges) at the start and at each new best.
    """

    best: _core.Tetra
    internal_edges: int
    tetrahedra: int
    initial_best: int
    steps: int
    pieces: int
    seconds: float
    completed: bool
    history: list = field(default_factory=list)
    cooled: float = 1.0


def timed_anneal(points, seconds: float, seed: int | Sequence[int] = 0, *, start: _core.Tetra | None = None,
                 t_hot: float = _core.MemeticParams().t_hot, t_cold: float = _core.MemeticParams().t_cold,
                 deadline: float | None = None, target: int = 0,
                 on_improvement: Callable[[float, int], None] | None = None,
                 stop: Callable[[], bool] | None = None) -> TimedAnneal:
    """One anneal from ``start`` (default: the max-degree pulling) cooling from t_hot to t_cold in ``seconds``.

    ``deadline`` (a time.monotonic() value) overrides ``seconds`` as the end;
    the chain stops early at ``target`` internal edges, when no flip is
    left, or when ``stop()`` (asked after every piece) is true.
    ``on_improvement(seconds, internal_edges)`` hears each new best.
    ``seed``: anything ``numpy.random.default_rng`` takes (independent chains: [seed, i]).
    The result is never worse than ``start`` and passes the exact verify.
    Raises InputError for a budget that is not a positive number of seconds
    or temperatures that are not positive.
    """
    if not seconds > 0 or not math.isfinite(seconds):
        raise InputError(f"the time budget must be positive seconds, got {seconds}")
    if not (t_hot > 0 and t_cold > 0):
        raise InputError(f"temperatures must be positive, got t_hot={t_hot}, t_cold={t_cold}")
    t0 = time.perf_counter()
    end = deadline if deadline is not None else time.monotonic() + seconds
    problem = prepare(points)
    state = start.copy() if start is not None else pulling(problem)
    best = state.copy()
    history = [(time.perf_counter() - t0, best.internal_edges)]
    initial = best.internal_edges
    anneal = _core.Anneal(_core.AnnealParams())
    anneal.params.target = target
    rng = core_rng(np.random.default_rng(seed))

    def temperature(f: float) -> float:
        return t_hot * (t_cold / t_hot) ** min(1.0, f)

    f, steps, pieces = 0.0, 0, 0
    rate: float | None = None
    piece_seconds = min(_MAX_PIECE, max(0.05, (end - time.monotonic()) / _PIECES))
    while f < 1.0 and best.internal_edges > target:
        left = end - time.monotonic()
        if left <= 0:
            break
        # Plan to end a little early (1.5 pieces, at most half of what is left): a piece that
        # runs slower than the last then eats the slack, and the coldest part, where the
        # best is found, still runs before the deadline.
        afford = (rate or STEPS_PER_SECOND) * max(left - 1.5 * piece_seconds, 0.5 * left)
        piece = _FIRST_PIECE if rate is None else int(max(1000, min(afford, rate * piece_seconds)))
        df = (1.0 - f) * min(1.0, piece / afford)
        params = anneal.params
        params.steps, params.t_hot, params.t_cold = piece, temperature(f), temperature(f + df)
        anneal.params = params
        t = time.perf_counter()
        found, _, made = anneal.chain(state, rng)
        dt = time.perf_counter() - t
        steps += made
        pieces += 1
        f += df
        if dt > 0 and made > 0:
            rate = made / dt  # the last piece's: the rate moves along the schedule and with the load
        if found.internal_edges < best.internal_edges:
            best = found
            history.append((time.perf_counter() - t0, best.internal_edges))
            if on_improvement is not None:
                on_improvement(history[-1][0], best.internal_edges)
        if made < piece or (stop is not None and stop()):  # the target was reached, no flip is left, or asked
            break
    best = verified(problem, best, "the timed anneal")
    completed = f >= 1.0 - 1e-12  # the pieces' shares add up to 1 up to rounding
    return TimedAnneal(best=best, internal_edges=best.internal_edges, tetrahedra=best.tetrahedra,
                       initial_best=initial, steps=steps, pieces=pieces, seconds=time.perf_counter() - t0,
                       completed=completed, history=history, cooled=1.0 if completed else f)


def counted_anneal(problem, steps: int, seed: int | Sequence[int] = 0, *, start: _core.Tetra | None = None,
                   pieces: int = 1, stop: Callable[[], bool] | None = None,
                   on_improvement: Callable[[float, int], None] | None = None) -> TimedAnneal:
    """One anneal of ``steps`` steps from ``start`` (default: the max-degree pulling), t_hot to t_cold: a function of the seed.

    The schedule is cut into ``pieces`` of equal steps (a function of ``pieces``
    too), between which ``stop()`` is asked and ``on_improvement(seconds,
    internal_edges)`` hears a new best.  ``best`` is not verified: the callers
    that report it verify it (the exact solver uses only its tets).

        >>> from mintet.points import sphere
        >>> a = counted_anneal(prepare(sphere(60, 0)), 60_000, seed=1, pieces=3)
        >>> a.internal_edges <= a.initial_best and a.completed
        True
    """
    if steps < 0 or pieces < 1:
        raise InputError(f"an anneal needs steps >= 0 and pieces >= 1, got {steps} and {pieces}")
    t0 = time.perf_counter()
    state = pulling(problem) if start is None else start.copy()
    best = None  # each piece's best includes its start, so the first one's is never worse than `start`
    initial = state.internal_edges
    history = [(0.0, initial)]
    temps = _core.MemeticParams()
    anneal = _core.Anneal(_core.AnnealParams())
    rng = core_rng(np.random.default_rng(seed))

    def temperature(s: int) -> float:  # the ends exactly (one piece is then the plain chain, bit for bit)
        if s == 0 or s == steps:
            return temps.t_hot if s == 0 else temps.t_cold
        return temps.t_hot * (temps.t_cold / temps.t_hot) ** (s / steps)

    done, made_all, k = 0, 0, 0
    for k in range(1, pieces + 1):
        upto = steps * k // pieces
        params = anneal.params
        params.steps, params.t_hot, params.t_cold = upto - done, temperature(done), temperature(upto)
        anneal.params = params
        found, _, made = anneal.chain(state, rng)
        made_all += made
        if best is None or found.internal_edges < best.internal_edges:
            best = found
            if best.internal_edges < history[-1][1]:
                history.append((time.perf_counter() - t0, best.internal_edges))
                if on_improvement is not None:
                    on_improvement(history[-1][0], best.internal_edges)
        done = upto
        if made < params.steps or (stop is not None and stop()):  # the target (0) was reached, no flip left, or asked
            break
    completed = done == steps or best.internal_edges == 0  # the schedule ran out, or the target (no internal edge) ended it
    return TimedAnneal(best=best, internal_edges=best.internal_edges, tetrahedra=best.tetrahedra,
                       initial_best=initial, steps=made_all, pieces=k, seconds=time.perf_counter() - t0,
                       completed=completed, history=history, cooled=done / steps if steps else 1.0)
