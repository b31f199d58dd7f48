"""The progress line of a suite run: a bar on stderr, redrawn on a terminal, throttled lines otherwise.

Off a terminal (a log file, CI) it prints the first finished job, then at most
one line per 5 s and the last job, and every failure on a line of its own; on
a terminal it redraws one line.  :meth:`Progress.note` prints a line of its own
(damaged parts, retries) without breaking the bar.
"""

from __future__ import annotations

import math
import sys
import time

__all__ = ["Progress", "clock_text"]


def clock_text(s: float) -> str:
    """Elapsed seconds as ``M:SS`` (``H:MM:SS`` from an hour on)."""
    s = int(s)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """A one-line progress bar on stderr (redrawn on a terminal, throttled lines otherwise)."""

    def __init__(self, name: str, total: int, already: int, enabled: bool = True, stream=None) -> None:
        self.name = name
        self.total = total
        self.done = already
        self.failed = 0
        self.enabled = enabled and total > 0
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._last = -math.inf  # the first finished job is always shown
        self._width = 0
        if self.enabled and not self.tty and already:
            self._line(f"{already} of {total} already stored")

    def _text(self, last: str = "") -> str:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(24 * frac) + "-" * (24 - int(24 * frac))
        fail = f"  failed {self.failed}" if self.failed else ""
        return f"{self.name} [{bar}] {self.done}/{self.total}{fail}  {clock_text(time.perf_counter() - self.t0)}  {last}".rstrip()

    def _line(self, extra: str) -> None:
        self.stream.write(self._text(extra) + "\n")
        self.stream.flush()

    def update(self, job_id: str, status: str, error: str | None = None) -> None:
        self.done += 1
        if status != "ok":
            self.failed += 1
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            text = self._text(job_id)
            self.stream.write("\r" + text.ljust(self._width))
            self._width = len(text)
            self.stream.flush()
        elif status != "ok":
            self._line(f"FAILED {job_id}: {error}")
        elif now - self._last >= 5.0 or self.done == self.total:
            self._line(job_id)
            self._last = now
        if self.tty and status != "ok":
            self.stream.write(f"\nFAILED {job_id}: {error}\n")
            self.stream.flush()
            self._width = 0

    def note(self, text: str) -> None:
        """A line of its own (before the bar starts on a terminal)."""
        if self.enabled:
            self.stream.write(("\n" if self.tty and self._width else "") + text + "\n")
            self.stream.flush()
            self._width = 0

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
