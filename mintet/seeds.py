"""Seeds derived from stable keys, never from scheduling order or global state.

``derive(root, "paper-table", "sphere-30-3", "ga_rp_random", "island", 2)`` is
the same SeedSequence on every machine, in every process, under any executor.
"""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["derive", "key_entropy"]


def key_entropy(*keys) -> list[int]:
    """32-bit words of a SHA-256 over the keys' text: a stable, collision-safe key encoding."""
    text = "\x1f".join(str(k) for k in keys).encode()
    digest = hashlib.sha256(text).digest()
    return [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]


def derive(root: int, *keys) -> np.random.SeedSequence:
    """The SeedSequence for ``keys`` under the integer ``root`` seed."""
    return np.random.SeedSequence([int(root) & 0xFFFFFFFF, *key_entropy(*keys)])
