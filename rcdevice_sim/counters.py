"""The frame's counters in the registers: REPORT.tick_count and ray_count_*, the SIMX counters.

The kernels count per tile (abi.C_*); the device sums the tiles and writes the sums here.
Counters saturate at 2^32 - 1: they never wrap, so a huge frame cannot read as a small one.
"""
from __future__ import annotations

import numpy as np

from rchal.spec.registers import REPORT, SIMX, SIMX_COUNTERS
from .abi import (C_NODES, C_PIXELS, C_RAY, C_TEXELS, C_TRIS, KIND_OTHER, KIND_REFLECTION,
                  KIND_REFRACTION, KIND_SHADOW, KIND_TEXTURE_SHADOW, N_KINDS)
from .regfile import RegisterFile

U32_MAX = 0xFFFFFFFF

TICKS_PER_PIXEL, TICKS_PER_RAY, TICKS_PER_NODE, TICKS_PER_TRIANGLE, TICKS_PER_TEXEL = 4, 8, 1, 2, 1
"""Cost model of REPORT.tick_count (a monotone figure, not a cycle-exact count): 4 ticks per
pixel (generation and write), 8 per ray of any kind (setup, hit point, shading of its hit),
1 per kd-node step, 2 per triangle test, 1 per texel read."""

SIMX_COUNTER_SLOTS = {
    "node_visits": (C_NODES,),
    "triangle_tests": (C_TRIS,),
    "texel_fetches": (C_TEXELS,),
    "shadow_rays": (C_RAY + KIND_SHADOW, C_RAY + KIND_TEXTURE_SHADOW),
    "secondary_rays": (C_RAY + KIND_REFLECTION, C_RAY + KIND_REFRACTION, C_RAY + KIND_OTHER),
}
"""Each SIMX counter as the sum of these tile counter slots."""
if tuple(SIMX_COUNTER_SLOTS) != SIMX_COUNTERS:
    raise ValueError(f"SIMX_COUNTER_SLOTS names {tuple(SIMX_COUNTER_SLOTS)}: expected "
                     f"SIMX_COUNTERS {SIMX_COUNTERS}")


def saturate(v: int) -> int:
    """``v`` clamped to a counter register's range 0 .. 2^32 - 1."""
    return int(min(max(int(v), 0), U32_MAX))


def tick_count(totals: np.ndarray) -> int:
    """REPORT.tick_count of a frame's summed counters (the cost model above)."""
    rays = int(totals[C_RAY:C_RAY + N_KINDS].sum())
    return (int(totals[C_PIXELS]) * TICKS_PER_PIXEL + rays * TICKS_PER_RAY
            + int(totals[C_NODES]) * TICKS_PER_NODE + int(totals[C_TRIS]) * TICKS_PER_TRIANGLE
            + int(totals[C_TEXELS]) * TICKS_PER_TEXEL)


def write_counters(regs: RegisterFile, totals: np.ndarray) -> None:
    """REPORT.tick_count, REPORT.ray_count_* and the SIMX counters from ``totals``."""
    regs.set(REPORT, "tick_count", saturate(tick_count(totals)))
    for k in range(N_KINDS):
        regs.set(REPORT, f"ray_count_{k}", saturate(totals[C_RAY + k]))
    for name, slots in SIMX_COUNTER_SLOTS.items():
        regs.set(SIMX, name, saturate(sum(int(totals[s]) for s in slots)))
