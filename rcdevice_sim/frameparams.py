"""The frame parameters of the kernels (camera vector, fp, ip) from either source of values.

The frame's values come from the f24 registers (OPTION, CONTROL, AST) or, for the f32 and
f64 variants with SIMX.f32_enable, from the FRAME_F32 record of the f32 state block
(f32records.py). The record repeats the registers under the same names, so one builder
takes either as a mapping from those names (``register_values`` makes it for the
registers) and fills the layouts of abi.py by name; only what depends on the records'
format (the secondary-ray offset, the barycentric error bound) differs between the two.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rchal.spec.records import FRAME_F32_VALUES, FRAMEBUFFER_PACKING
from .abi import CAM, FP, IP
from .units.secondary import OFFSET_REL, OFFSET_REL_F32
from .units.traversal import BARY_ERR_F24, BARY_ERR_F32

T_MIN_EMULATOR = 2.0 ** -26
"""The minimum hit distance when AST.min_dist is 0 (the emulator's)."""
DEFAULT_WATCHDOG = 1 << 20
"""Steps per ray when SIMX.watchdog is 0."""


def register_values(*blocks: Mapping[str, float]) -> dict[str, float]:
    """The frame's values by their FRAME_F32 names, from the unpacked register blocks that
    hold them (OPTION, CONTROL, AST)."""
    merged: dict[str, float] = {}
    for b in blocks:
        merged.update(b)
    missing = [k for k in FRAME_F32_VALUES if k not in merged]
    if missing:
        raise ValueError(f"register values {missing} not in the blocks given")
    return {k: merged[k] for k in FRAME_F32_VALUES}


def frame_params(ft, values: Mapping[str, float], opt: Mapping[str, int], f32_records: bool,
                 grid: tuple[int, int, int], units: int, watchdog: int,
                 row0: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cam, fp, ip) of a frame: ``values`` by FRAME_F32 name (f24 registers or f32 record),
    ``opt`` the unpacked OPTION block (switches and the framebuffer packing), ``f32_records``
    whether the values and the scene come from the f32 records, ``grid`` (width, height,
    row stride) of the rendered grid, ``units`` the SIMX_UNITS bits, ``watchdog``
    SIMX.watchdog (0: the default), ``row0`` the full frame's row of the grid's row 0 (a
    card's band with several boards: its rays are the full frame's, bit for bit)."""
    min_dist = float(values["min_dist"])
    cam = CAM.pack(ft, values)
    fp = FP.pack(ft, values, TMIN=min_dist if min_dist > 0 else T_MIN_EMULATOR,
                 OFFSET=OFFSET_REL_F32 if f32_records else OFFSET_REL,
                 BARY_ERR=BARY_ERR_F32 if f32_records else BARY_ERR_F24)
    w, h, stride = grid
    ip = IP.pack(np.int64, opt, W=w, H=h, STRIDE=stride, WATCHDOG=int(watchdog) or DEFAULT_WATCHDOG,
                 UNITS=units, SHIFTS=FRAMEBUFFER_PACKING[int(opt["rgba_mode"])][:3], ROW0=row0)
    return cam, fp, ip
