"""Fuzz: random device programs (fuzz/programs.py: random memory images and register values
through the HAL); every frame ends, in bounded time, with an error code of the table. ``make
soak`` runs the same generator at scale (``python -m fuzz.programs``)."""
from __future__ import annotations

import numpy as np
import pytest

from fuzz import programs
from rchal.spec.registers import CONTROL

from .devsim_helpers import device_hal

FRAMES = 1300
SOAK_FRAMES = 20_000
"""``make test`` runs the first FRAMES programs of the sequence (the 11th frame that renders
without error, which the last assertion asks for, is frame 1269 of this seed); with
RCSDK_SOAK=1 the first SOAK_FRAMES of the same sequence."""


@pytest.mark.soak
def test_random_images_and_registers_always_end_the_frame(soak):
    outcome = programs.run(SOAK_FRAMES if soak else FRAMES)   # asserts every frame's guarantees
    assert outcome.frames == (SOAK_FRAMES if soak else FRAMES)
    # the fuzz reaches both rendered frames and several kinds of malformed image
    assert outcome.codes.get(0, 0) > 10 and len(outcome.codes) >= 5, outcome.codes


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
