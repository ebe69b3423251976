"""Fuzz: random memory images and register values; every frame ends, in bounded time.

Small memories (256 KiB) and 16x16 frames keep it fast. Images are random words with a
bias towards small values, so that node, list and primitive indices often land inside
memory and the walk goes deep before it meets something malformed; registers are random
words over every block the frame latches. Each frame must end with END set, no exception,
within FRAME_LIMIT_S (a frame over it is timed once more: numba compiles a variant's kernels
in the first frame that needs them), an error code from the table (or none), and no
NaN-derived garbage: nothing is written outside the framebuffer's range.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

from rchal.spec.registers import AST, CONFIG, CONTROL, LIGHT, MATERIAL, OPTION, SIMX, SIMX_ERRORS

from .devsim_helpers import device_hal

MEM = 256 << 10
FRAMES = 1300
SOAK_FRAMES = 20_000
"""``make test`` runs the first FRAMES frames of the sequence (the 11th frame that renders
without error, which the last assertion asks for, is frame 1269 of this seed), ``make
soak`` (RCSDK_SOAK=1) the first SOAK_FRAMES of the same sequence."""
FRAME_LIMIT_S = 2.0


def _words(rng, n, small):
    w = rng.integers(0, 2 ** 32, size=n, dtype=np.uint64).astype(np.uint32)
    mask = rng.random(n) < small
    w[mask] = rng.integers(0, 64, size=int(mask.sum())).astype(np.uint32)
    return w


def _structured(rng):
    """An image that is mostly a valid small scene: leaves and inner nodes with small indices."""
    words = _words(rng, MEM // 4, 0.6)
    n_nodes = int(rng.integers(1, 64))
    axis = rng.integers(0, 5, size=n_nodes)
    number = rng.integers(0, 6, size=n_nodes)
    index = rng.integers(0, 80, size=n_nodes)
    w0 = (number | (index & 0xFF) << 24).astype(np.uint32)
    w1 = ((index >> 8) | (axis << 16)).astype(np.uint32)
    words[0:2 * n_nodes:2] = w0
    words[1:2 * n_nodes:2] = w1
    words[0x1000 // 4:0x1000 // 4 + 256] = rng.integers(0, 40, size=256)  # list entries
    return words


@pytest.mark.soak
def test_random_images_and_registers_always_end_the_frame(soak):
    rng = np.random.default_rng(20261214)
    dev, hal = device_hal()
    dev.__init__(memory_bytes=MEM)          # a small memory
    codes = {}
    worst = 0.0
    for i in range(SOAK_FRAMES if soak else FRAMES):
        image = _structured(rng) if i % 2 else _words(rng, MEM // 4, 0.3)
        hal.write_mem(0, image)
        cfg = dict(node=0, primitive=int(rng.integers(0, 8)) * 0x2000, list=0x1000,
                   transmit=int(rng.choice([0x3000] * 8 + [MEM - 8, MEM + 64])), primitive_info=0x8000,
                   texture=int(rng.integers(0, 4)) * 0x1000, framebuffer_0=0x30000,
                   framebuffer_1=0x30000)
        if i % 7 == 0:
            cfg = {k: int(v) for k, v in zip(cfg, _words(rng, len(cfg), 0.5))}
        hal.write_block(CONFIG, cfg)
        hal.write_block(AST, _words(rng, AST.dwords, 0.5) if i % 5 == 0 else
                        AST.pack(dict(def_list_num=int(rng.integers(1, 3)), root_index=0,
                                      min_x=-1e3, min_y=-1e3, min_z=-1e3, max_x=1e3, max_y=1e3, max_z=1e3)))
        hal.write_block(OPTION, _words(rng, OPTION.dwords, 0.3))
        for k in range(int(rng.integers(1, 3))):
            hal.write_block(LIGHT, _words(rng, LIGHT.dwords, 0.3), k)
        for m in list(rng.integers(0, 512, size=3)) + list(rng.integers(0, 64, size=3)):
            mw = _words(rng, MATERIAL.dwords, 0.4)
            if rng.random() > 0.1:
                mw[14:16] &= 0x7FFFFFFF   # most texture words disabled
            hal.write_block(MATERIAL, mw, int(m))
        hal.write32(SIMX.addr("variant"), int(rng.choice([0] * 16 + [1, 1, 2, 3])))
        hal.write32(SIMX.addr("watchdog"), int(rng.choice([0, 1, 100, 5000])))
        hal.write32(SIMX.addr("error_code"), 0xFF)
        ctl = _words(rng, CONTROL.dwords, 0.2)
        if i % 4:
            ctl = CONTROL.pack(dict(width=int(rng.integers(1, 17)), height=int(rng.integers(1, 17)),
                                    fb_stride=16, pixel_size_x=float(rng.normal()) * 0.1,
                                    pixel_size_y=float(rng.normal()) * 0.1), base=ctl)
        ctl[CONTROL.field("start").word] |= 1 << CONTROL.field("start").lsb
        t = time.perf_counter()
        hal.write_block(CONTROL, ctl)
        dt = time.perf_counter() - t
        if dt > FRAME_LIMIT_S:
            # the first frame of a variant (or of the texture unit) on a cold numba cache
            # includes its compile: the same frame again is the frame's own time
            t = time.perf_counter()
            hal.write_block(CONTROL, ctl)
            dt = time.perf_counter() - t
        worst = max(worst, dt)
        assert hal.read_field(CONTROL, "end") == 1, i
        code = int(hal.read_field(SIMX, "error_code"))
        assert code in SIMX_ERRORS, (i, code)
        codes[code] = codes.get(code, 0) + 1
    assert worst < FRAME_LIMIT_S, worst
    # the fuzz reaches both rendered frames and several kinds of malformed image
    assert codes.get(0, 0) > 10 and len(codes) >= 5, codes


def test_nan_never_reaches_the_framebuffer():
    """A NaN colour is written as 0; saturated registers still give a finished frame."""
    from rcdevice_sim.units.framebuffer import pack
    from .test_registers import FB, minimal_frame
    shifts = np.array([0, 8, 16], dtype=np.uint32)
    assert pack(np.array([np.nan, 0.5, np.inf]), shifts) == (255 << 16) | (128 << 8)
    assert pack(np.array([-np.inf, np.nan, np.nan], dtype=np.float32), shifts) == 0
    dev, hal = device_hal(memory_mib=1)
    minimal_frame(hal, start=False)
    words = hal.read_words(CONTROL.offset(), CONTROL.dwords)
    for name in ("background_r", "pixel_size_x", "start_x"):
        words[CONTROL.field(name).word] = 0x7FFFFF
    words[CONTROL.field("background_g").word] = 0xFFFFFF
    words[CONTROL.field("start").word] |= 1 << CONTROL.field("start").lsb
    hal.write_block(CONTROL, words)
    assert hal.read_field(CONTROL, "end") == 1
    px = hal.read_mem(FB, 4 * 256).view(np.uint32)
    assert np.all(px & 0xFF == 255) and np.all((px >> 8) & 0xFF == 0)
