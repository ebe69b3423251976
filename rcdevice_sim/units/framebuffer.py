"""Framebuffer unit: colour to bytes and the word packing of OPTION.rgba_mode.

Models: ALGORITHMS.md 6.13 / HARDWARE.md 7 -- per channel negative -> 0, >= 1.0 -> 0x3EFFFF
(0.99999237), byte = floor(256 c); the word packs R, G, B (and A = 0) at the bit positions
that rchal.spec.records.FRAMEBUFFER_PACKING gives for the mode (0 ABGR, 1 BGRA, 2 ARGB,
3 RGBA); pixel (x, y) at framebuffer_0 + 4 (x + y fb_stride).
Does not model: the fb_write_done timing, the DMA read-back engine.
Choices: a NaN channel is written as 0 (and counted by the pipeline): NaN never reaches the
framebuffer.
"""
from __future__ import annotations

import numpy as np
from .jit import helper

ALMOST_ONE = 0.99999237


@helper
def to_byte(c):
    if not c > 0:
        return 0
    if c >= 1.0:
        c = ALMOST_ONE
    return int(c * 256.0)


@helper
def pack(col, shifts):
    return (np.uint32(to_byte(col[0])) << shifts[0]) | (np.uint32(to_byte(col[1])) << shifts[1]) \
        | (np.uint32(to_byte(col[2])) << shifts[2])
