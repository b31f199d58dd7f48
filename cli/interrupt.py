"""Ctrl-C during a search: the first one asks it to stop with its best so far, a second one abandons it.

An island search asks its ``stop`` between anneal pieces and generations
(``mintet.islands.solve.solve``), so the first Ctrl-C ends it within about a
piece or a generation with a verified result, which ``solve`` prints and
writes as usual, marked interrupted (exit status 130).  The second Ctrl-C
raises KeyboardInterrupt at once, as Python's own handler does.
"""

from __future__ import annotations

import signal
import threading

import click

__all__ = ["FirstInterrupt"]


class FirstInterrupt:
    """A ``stop()`` callable that turns true on the first SIGINT while the ``with`` block runs.

    Outside the main thread, or where SIGINT is ignored (a command started
    with ``&`` by a shell without job control), nothing is installed and
    ``stop()`` stays false.
    """

    def __init__(self) -> None:
        self.asked = False
        self._old = None

    def __call__(self) -> bool:
        return self.asked

    def __enter__(self) -> "FirstInterrupt":
        if threading.current_thread() is threading.main_thread():
            old = signal.getsignal(signal.SIGINT)
            if old is not signal.SIG_IGN:
                self._old = old
                signal.signal(signal.SIGINT, self._first)
        return self

    def __exit__(self, *exc) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None

    def _first(self, signum, frame) -> None:
        self.asked = True
        signal.signal(signal.SIGINT, signal.default_int_handler)
        click.echo("mintet: stopping with the best found so far (Ctrl-C again to abandon it)", err=True)
