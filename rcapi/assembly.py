"""Primitive assembly (API.md 4): a vertex sequence of a mode into triangles, GL winding.

TRIANGLES (0,1,2),(3,4,5)...; TRIANGLE_STRIP (0,1,2),(2,1,3),(2,3,4),(4,3,5)...;
TRIANGLE_FAN (0,1,2),(0,2,3)...; QUADS (v0,v1,v2),(v0,v2,v3) per four vertices.
Incomplete trailing primitives are dropped.
"""
from __future__ import annotations

import numpy as np

from .accepted import Enums
from .constants import RC_QUADS, RC_TRIANGLE_FAN, RC_TRIANGLE_STRIP, RC_TRIANGLES

MODES = Enums.of("draw mode", "RC_TRIANGLES RC_TRIANGLE_STRIP RC_TRIANGLE_FAN RC_QUADS",
                 doc="RC_QUADS is split into (v0, v1, v2), (v0, v2, v3); points and lines are "
                     "refused")


def used_vertices(mode: int, n: int) -> int:
    """How many leading vertices of ``n`` the mode's complete primitives use."""
    if mode == RC_TRIANGLES:
        return n // 3 * 3
    if mode == RC_QUADS:
        return n // 4 * 4
    return n if n >= 3 else 0


def triangles(mode: int, n: int) -> np.ndarray:
    """(T, 3) positions 0..n-1 in the vertex sequence of each triangle."""
    if mode == RC_TRIANGLES:
        return np.arange(n // 3 * 3, dtype=np.int64).reshape(-1, 3)
    if mode == RC_TRIANGLE_STRIP:
        i = np.arange(max(n - 2, 0), dtype=np.int64)
        odd = (i & 1).astype(bool)
        return np.stack([np.where(odd, i + 1, i), np.where(odd, i, i + 1), i + 2], axis=1)
    if mode == RC_TRIANGLE_FAN:
        i = np.arange(max(n - 2, 0), dtype=np.int64)
        return np.stack([np.zeros_like(i), i + 1, i + 2], axis=1)
    if mode == RC_QUADS:
        q = 4 * np.arange(n // 4, dtype=np.int64)
        return np.stack([np.stack([q, q + 1, q + 2], 1), np.stack([q, q + 2, q + 3], 1)],
                        axis=1).reshape(-1, 3)
    raise ValueError(f"mode {mode:#x} is not a triangle mode")
