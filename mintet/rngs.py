"""Randomness: one numpy Generator per run, drawn from in buffered blocks.

A scalar draw from ``numpy.random.Generator`` costs about a microsecond; the
GA needs millions, so uniforms are drawn a block at a time.  The stream is a
pure function of the Generator's state, so runs stay reproducible.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Stream", "as_stream"]


class Stream:
    """Buffered uniform [0, 1) floats and bounded ints from one Generator."""

    __slots__ = ("rng", "_buf", "_i", "_size")

    def __init__(self, rng: np.random.Generator, size: int = 4096):
        self.rng = rng
        self._size = size
        self._buf: list[float] = []
        self._i = 0

    def random(self) -> float:
        i = self._i
        if i >= len(self._buf):
            self._buf = self.rng.random(self._size).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def below(self, k: int) -> int:
        """A uniform integer in [0, k), k >= 1."""
        return int(self.random() * k)


def as_stream(seed_or_rng) -> Stream:
    """A Stream from a seed, a SeedSequence, a Generator or a Stream."""
    if isinstance(seed_or_rng, Stream):
        return seed_or_rng
    if isinstance(seed_or_rng, np.random.Generator):
        return Stream(seed_or_rng)
    return Stream(np.random.default_rng(seed_or_rng))
