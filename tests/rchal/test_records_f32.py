"""The f32 extension records (precision variants f32 / f64) against hand-computed words."""
import numpy as np
import pytest

from rchal.spec.records import (F32_STATE_BYTES, F32_STATE_LIGHTS, F32_STATE_MATERIALS, FRAME_F32,
                                GROUP_BOX_F32, LIGHT_F32, MATERIAL_COUNT, MATERIAL_F32,
                                PRIMITIVE_INFO_F32, TRIANGLE, TRIANGLE_F32, Record, RField)
from rchal.spec.registers import SIMX

U = np.uint32


def test_triangle_f32_keeps_float32_and_the_flag_word_of_the_f24_record():
    kw = dict(mat_index=np.array([7], U), axis=np.array([2], U), texture_only=np.array([1], U))
    w = TRIANGLE_F32.pack(bd=np.array([1.5]), nv=np.array([0.1]), **kw)
    assert w.shape == (1, 10)
    assert int(w[0, 0]) == 0x3FC00000 and int(w[0, 8]) == 0x3DCCCCCD  # float32(0.1), no truncation
    assert int(w[0, 9]) == int(TRIANGLE.pack(**kw)[0, 7]) == 0x0000A007
    back = TRIANGLE_F32.unpack(w)
    assert back["nv"][0] == np.float32(0.1) and back["mat_index"][0] == 7


def test_group_box_f32():
    w = GROUP_BOX_F32.pack(min_x=np.array([-1e5]), max_z=np.array([2.0]), root=np.array([9], U))
    assert [int(x) for x in w[0]] == [0xC7C35000, 0, 0, 0, 0, 0x40000000, 9, 0, 0, 0x00020000]


def test_info_frame_light_material_layouts():
    assert PRIMITIVE_INFO_F32.size == 64 and PRIMITIVE_INFO_F32.field("base_lod").bit == 15 * 32
    assert FRAME_F32.field("eye_x").bit == 0 and FRAME_F32.field("max_z").bit == 32 * 32
    assert LIGHT_F32.field("atten_w2").bit == 22 * 32
    assert MATERIAL_F32.field("transmit_b").bit == 16 * 32
    assert F32_STATE_LIGHTS >= FRAME_F32.size and F32_STATE_MATERIALS >= F32_STATE_LIGHTS + 8 * LIGHT_F32.size
    assert F32_STATE_BYTES == F32_STATE_MATERIALS + MATERIAL_COUNT * MATERIAL_F32.size


def test_raw_float_bits_pass_unchanged():
    w = PRIMITIVE_INFO_F32.pack(u0=np.array([0x7F800000], U))  # +inf as a raw pattern
    assert int(w[0, 9]) == 0x7F800000


def test_f32_fields_are_whole_dwords():
    with pytest.raises(ValueError, match="whole DWORD"):
        Record("bad", 8, (RField("x", 16, 32, "f32"),))


def test_simx_extension_fields():
    assert SIMX.dwords == 32
    assert [SIMX.field(n).offset for n in ("units_used", "f32_enable", "f32_primitive",
                                           "f32_primitive_info", "f32_state")] == [0x30, 0x34, 0x38, 0x3C, 0x40]
