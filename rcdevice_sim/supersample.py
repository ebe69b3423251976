"""Super sampling (OPTION.super_sampling): 2 x 2 rays per pixel, box-averaged.

Models: ALGORITHMS.md 6.15 [inferred] -- the emulator ignores the bit; the suggested model is
2 x 2 rays per pixel averaged with equal weights. A pixel's four rays pass through the
centres of its quarters (start - size/4 + k size/2 for k = 0, 1 on each axis): the frame is
rendered at twice the width and height into a scratch framebuffer with the frame's word
packing, and each pixel's channels are the rounded mean of its four samples' bytes.
Does not model: adaptive rendering (OPTION.adaptive_render and adaptive_size: every pixel is
rendered, as 6.15 suggests); any sample pattern but the regular 2 x 2 grid.
Choices: the mean of the bytes, not of the float colours (within 1/255 of it), so that the
kernels are the same with and without the bit; REPORT and the SIMX counters count every
sample's rays; an error is reported at the pixel whose sample raised it.
"""
from __future__ import annotations

import numpy as np

from .abi import CAM_PIXEL_SIZE, CAM_START

FACTOR = 2
"""Samples per pixel along each axis."""


def sample_camera(cam: np.ndarray) -> np.ndarray:
    """The camera vector of the sample grid: pixel size halved, start a quarter pixel back."""
    out = cam.copy()
    size = cam[CAM_PIXEL_SIZE:CAM_PIXEL_SIZE + 2]
    out[CAM_PIXEL_SIZE:CAM_PIXEL_SIZE + 2] = size / FACTOR
    out[CAM_START:CAM_START + 2] = cam[CAM_START:CAM_START + 2] - size / (2 * FACTOR)
    return out


def box_average(samples: np.ndarray, width: int, height: int, shifts) -> np.ndarray:
    """(height, width) words: each pixel's R, G, B bytes (at bit ``shifts[0..2]``) the rounded
    mean of its FACTOR x FACTOR samples in ``samples`` ((FACTOR height) x (FACTOR width) words,
    row-major); the other bits 0, as the pipeline writes them."""
    s = np.asarray(samples, dtype=np.uint32).reshape(FACTOR * height, FACTOR * width)
    n = FACTOR * FACTOR
    out = np.zeros((height, width), dtype=np.uint32)
    for shift in shifts[:3]:
        ch = ((s >> np.uint32(shift)) & np.uint32(0xFF)).astype(np.uint32)
        total = sum(ch[i::FACTOR, j::FACTOR] for i in range(FACTOR) for j in range(FACTOR))
        out |= ((total + n // 2) // n) << np.uint32(shift)
    return out


def sample_index_to_pixel(index: int, width: int) -> int:
    """The pixel (y * width + x) of sample ``index`` of the sample grid (FACTOR width wide)."""
    y, x = divmod(int(index), FACTOR * width)
    return (y // FACTOR) * width + x // FACTOR
