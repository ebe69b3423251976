"""Register-level tests of the device through rchal.Hal, in the style of QEMU's qtest.

Write registers, START, read END, REPORT and SIMX; no driver kit involved except where a
scene is needed to make the frame do work.
"""
from __future__ import annotations

import numpy as np
import pytest

from rchal.spec.registers import (AST, CONFIG, CONTROL, INFO, MAGIC, OPTION, REPORT, SIMX,
                                  SIMX_ID)
from rcdevice_sim.counters import U32_MAX, saturate as _sat

from .devsim_helpers import device_hal

FB = 0x10000


def minimal_frame(hal, w=16, h=16, start=True):
    """Registers for an empty scene (one empty leaf at node 0) into a framebuffer at FB."""
    hal.write_mem(0x0, np.array([0, 3 << 16], dtype=np.uint32))  # node 0: empty leaf
    hal.write_block(CONFIG, dict(node=0, primitive=0x1000, list=0x2000, transmit=0x3000,
                                 primitive_info=0x5000, texture=0, framebuffer_0=FB,
                                 framebuffer_1=FB))
    hal.write_block(AST, dict(def_list_num=1, root_index=0))
    hal.write_block(OPTION, dict(light_number=1, distance=1.0, basis2_z=1.0, basis0_x=1.0,
                                 basis1_y=-1.0))
    hal.write_block(CONTROL, dict(width=w, height=h, fb_stride=w, pixel_size_x=0.01,
                                  pixel_size_y=0.01, background_r=0.5, background_g=0.25,
                                  background_b=1.0, start=int(start)))


def test_reset_values():
    dev, hal = device_hal()
    assert hal.read_field(INFO, "magic_code") == MAGIC
    assert hal.read_field(SIMX, "id") == SIMX_ID
    assert hal.read_field(SIMX, "version") == 2
    assert hal.read_field(SIMX, "clock_mhz") == 100 and hal.read_field(SIMX, "first_row") == 0
    assert hal.read_field(SIMX, "variant") == 0
    assert hal.read_field(SIMX, "error_code") == 0
    assert hal.read_field(CONTROL, "end") == 0
    assert hal.read_field(CONTROL, "ddr_init_done") == 1
    assert hal.read_field(REPORT, "tick_count") == 0
    assert hal.read_field(SIMX, "frame_count") == 0


def test_read_only_fields_ignore_writes():
    dev, hal = device_hal()
    hal.write32(INFO.addr("magic_code"), 0x12345678)
    hal.write32(SIMX.addr("id"), 0)
    hal.write32(REPORT.addr("tick_count"), 77)
    assert hal.read_field(INFO, "magic_code") == MAGIC
    assert hal.read_field(SIMX, "id") == SIMX_ID
    assert hal.read_field(REPORT, "tick_count") == 0


def test_start_end_handshake_and_background():
    dev, hal = device_hal()
    minimal_frame(hal, start=False)
    assert hal.read_field(CONTROL, "end") == 0            # a write without start does nothing
    minimal_frame(hal)
    assert hal.read_field(CONTROL, "end") == 1
    assert hal.read_field(CONTROL, "thread_end") == 1
    assert hal.read_field(SIMX, "error_code") == 0
    assert hal.read_field(SIMX, "frame_count") == 1
    assert hal.read_field(REPORT, "ray_count_0") == 256
    assert hal.read_field(REPORT, "tick_count") > 0
    fb = hal.read_mem(FB, 4 * 256).view(np.uint32)
    assert np.all(fb == (255 << 16) | (64 << 8) | 128)     # mode 0: B<<16 | G<<8 | R
    # the next CONTROL write with start is the next frame (the DDK never clears end)
    hal.write_block(CONTROL, hal.read_words(CONTROL.offset(), CONTROL.dwords))
    assert hal.read_field(SIMX, "frame_count") == 2


@pytest.mark.parametrize("mode, shifts", [(0, (0, 8, 16)), (1, (8, 16, 24)), (2, (16, 8, 0)),
                                          (3, (24, 16, 8))])
def test_rgba_modes(mode, shifts):
    dev, hal = device_hal()
    minimal_frame(hal, start=False)
    words = hal.read_words(OPTION.offset(), OPTION.dwords)
    hal.write_block(OPTION, OPTION.pack(dict(rgba_mode=mode), base=words))
    hal.write_block(CONTROL, hal.read_words(CONTROL.offset(), CONTROL.dwords) | (1 << 1))
    px = int(hal.read_mem(FB, 4).view(np.uint32)[0])
    assert [(px >> s) & 0xFF for s in shifts] == [128, 64, 255]


def test_w1c_error_code_and_interrupt_status():
    dev, hal = device_hal()
    minimal_frame(hal)
    hal.write32(CONTROL.addr("thread_end"), 1 << 30)
    assert hal.read_field(CONTROL, "thread_end") == 0
    assert hal.read_field(CONTROL, "fb_write_done") == 1   # only the written bit clears
    hal.write_mem(dev.mem.size - 2, np.zeros(8, np.uint8))  # out of range
    assert hal.read_field(SIMX, "error_code") == 1
    hal.write32(SIMX.addr("error_code"), 0)                 # writing 0 clears nothing
    assert hal.read_field(SIMX, "error_code") == 1
    hal.write32(SIMX.addr("error_code"), 0xFF)
    assert hal.read_field(SIMX, "error_code") == 0


def test_out_of_range_memory_access_is_reported_and_the_device_keeps_working():
    dev, hal = device_hal(memory_mib=1)
    minimal_frame(hal)
    before = hal.read_mem(FB, 64).copy()
    hal.write_mem(dev.mem.size - 4, np.arange(16, dtype=np.uint8))
    assert hal.read_field(SIMX, "error_code") == 1
    assert hal.read_field(SIMX, "error_address") == dev.mem.size - 4
    assert int(dev.mem.data[-4:].sum()) == 0                # nothing written
    out = hal.read_mem(dev.mem.size, 16)
    assert out.size == 16 and not out.any()
    hal.write32(SIMX.addr("error_code"), 0xFF)
    minimal_frame(hal)
    assert hal.read_field(CONTROL, "end") == 1 and hal.read_field(SIMX, "error_code") == 0
    assert np.array_equal(hal.read_mem(FB, 64), before)


def test_bad_framebuffer_and_resolution_end_the_frame_with_an_error():
    dev, hal = device_hal(memory_mib=1)
    minimal_frame(hal)
    hal.write_block(CONFIG, dict(node=0, primitive=0x1000, list=0x2000, transmit=0x3000,
                                 primitive_info=0x5000, framebuffer_0=dev.mem.size - 16))
    hal.write_block(CONTROL, hal.read_words(CONTROL.offset(), CONTROL.dwords))
    assert hal.read_field(CONTROL, "end") == 1
    assert hal.read_field(SIMX, "error_code") == 1
    hal.write32(SIMX.addr("error_code"), 0xFF)
    minimal_frame(hal, w=0)
    assert hal.read_field(CONTROL, "end") == 1 and hal.read_field(SIMX, "error_code") == 8


@pytest.mark.parametrize("code", [4, 7, 15])   # 0..3 are f24, f64, f24x, f32
def test_unimplemented_variants_answer_bad_register_value(code):
    dev, hal = device_hal()
    hal.write32(SIMX.addr("variant"), code)
    minimal_frame(hal)
    assert hal.read_field(CONTROL, "end") == 1
    assert hal.read_field(SIMX, "error_code") == 9
    assert hal.read_field(SIMX, "error_address") == SIMX.addr("variant")


def test_f64_variant_renders():
    dev, hal = device_hal()
    hal.write32(SIMX.addr("variant"), 1)
    minimal_frame(hal)
    assert hal.read_field(SIMX, "error_code") == 0
    assert int(hal.read_mem(FB, 4).view(np.uint32)[0]) == (255 << 16) | (64 << 8) | 128


def test_counters_saturate_instead_of_wrapping():
    assert _sat(2 ** 40) == U32_MAX
    assert _sat(U32_MAX) == U32_MAX
    assert _sat(-5) == 0
    assert _sat(12) == 12


def test_tree_walk_marks_hold_over_more_rescans_than_a_mark_has_values():
    """The decoder's tree walk marks the nodes and primitives of each scan with its own byte
    (rcdevice_sim/scene.py): a loop in the tree is ERR_NODE on every frame and the good tree
    renders on the others, over 600 rescans (the marks wrap after 255)."""
    from rchal.spec.registers import ERR_NODE
    dev, hal = device_hal(memory_mib=1)
    minimal_frame(hal, start=False)
    words = hal.read_words(CONTROL.offset(), CONTROL.dwords)
    words[CONTROL.field("start").word] |= 1 << CONTROL.field("start").lsb
    scans = dev.decoder.scans
    for k in range(600):
        looped = k % 3 == 1
        # node 0: an inner node whose children (0 and 1) lead back to it, or an empty leaf
        # whose list starts at entry 0 or 1 (two good trees, so each good frame rescans too)
        node = [0, 0] if looped else [(k % 3 // 2) << 24, 3 << 16]
        hal.write_mem(0x0, np.array(node, dtype=np.uint32))
        hal.write32(SIMX.addr("error_code"), 0xFF)
        hal.write_block(CONTROL, words)
        assert hal.read_field(CONTROL, "end") == 1
        assert hal.read_field(SIMX, "error_code") == (ERR_NODE if looped else 0), k
    assert dev.decoder.scans - scans == 600
