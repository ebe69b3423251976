"""Memory records packed against byte images computed by hand from HARDWARE.md section 4."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from rchal.spec.records import (FRAMEBUFFER_PACKING, GROUP_BOX, INFO_VALUES, KD_NODE, LIST_ENTRY,
                                PRIMITIVE_INFO, TRANSMIT, TRI_COEFFICIENTS, TRIANGLE, framebuffer_rgb,
                                mip_level_offset, texel_index)
from rchal.spec.numformats import f24_quantize_array

U = np.uint32


def words(a):
    return [int(w) for w in a.reshape(-1)]


def test_kd_inner_node():
    # axis y, split 2.0 (0x400000), right child 0x000105
    w = KD_NODE.pack(number=np.array([0x400000], U), index=np.array([0x105], U), axis=np.array([1], U))
    assert words(w) == [0x05400000, 0x00010001]


def test_kd_leaf():
    w = KD_NODE.pack(number=np.array([3], U), index=np.array([0x123456], U), axis=np.array([3], U))
    assert words(w) == [0x56000003, 0x00031234]


def test_list_entry():
    assert words(LIST_ENTRY.pack(primitive=np.array([0xDEADBEEF], U))) == [0xDEADBEEF]


def test_triangle():
    w = TRIANGLE.pack(bd=np.array([1.0]), cd=np.array([0.5]), bnu=np.array([-1.0]),
                      bnv=np.array([2.0]), mat_index=np.array([7], U), axis=np.array([2], U),
                      texture_only=np.array([1], U))
    assert words(w) == [0x003F0000, 0x00003E00, 0x400000BF, 0, 0, 0, 0, 0x0000A007]


def test_primitive_info():
    w = PRIMITIVE_INFO.pack(n0_x=np.array([1.0]), base_lod=np.array([1.0]),
                            mat_index=np.array([5], U), texture_alpha_shadow=np.array([1], U))
    expect = [0] * 16
    expect[0] = 0x003F0000
    expect[11] = 0x3F000000
    expect[12] = 0x00010005
    assert words(w) == expect


def test_group_box():
    w = GROUP_BOX.pack(max_z=np.array([1.0]), root=np.array([9], U))
    assert words(w) == [0x003F0000, 0, 0, 0x09000000, 0, 0, 0, 0x00020000]


def test_transmit():
    w = TRANSMIT.pack(r=np.array([0xF000], U), g=np.array([0xE000], U), b=np.array([0xD000], U))
    assert words(w) == [0xE000F000, 0x0000D000]


def test_values_that_do_not_fit_are_refused():
    import pytest
    with pytest.raises(ValueError, match="does not fit"):
        KD_NODE.pack(axis=np.array([8], U))
    with pytest.raises(ValueError, match="unsigned"):
        KD_NODE.pack(index=np.array([-1]))


names = [f.name for f in TRIANGLE.fields if f.kind == "f24"]


@given(st.lists(st.floats(min_value=-1e6, max_value=1e6, width=32), min_size=9, max_size=9),
       st.integers(0, 511), st.integers(0, 2))
def test_triangle_round_trip(vals, mat, axis):
    w = TRIANGLE.pack(**{n: np.array([v], np.float32) for n, v in zip(names, vals)},
                      mat_index=np.array([mat], U), axis=np.array([axis], U))
    back = TRIANGLE.unpack(w)
    for n, v in zip(names, vals):
        assert back[n][0] == f24_quantize_array(np.array([v], np.float32))[0]
    assert back["mat_index"][0] == mat and back["axis"][0] == axis


def test_texel_tiling():
    # 8x8 tiles of 64 texels; inside a tile four 4x4 quads TL, TR, BL, BR, each row-major
    w = 16
    assert texel_index(0, 0, w) == 0
    assert texel_index(3, 0, w) == 3
    assert texel_index(0, 1, w) == 4
    assert texel_index(4, 0, w) == 16       # top-right quad
    assert texel_index(0, 4, w) == 32       # bottom-left quad
    assert texel_index(7, 7, w) == 63
    assert texel_index(8, 0, w) == 64       # second tile of the first tile row
    assert texel_index(0, 8, w) == 128      # first tile of the second tile row
    idx = texel_index(*np.meshgrid(np.arange(w), np.arange(w)), w)
    assert sorted(idx.reshape(-1)) == list(range(w * w))


def test_mip_offsets():
    # 64x32: level 0 2048 texels, level 1 512, level 2 128
    assert mip_level_offset(0, 6, 5) == 0
    assert mip_level_offset(1, 6, 5) == 2048
    assert mip_level_offset(2, 6, 5) == 2048 + 512
    assert mip_level_offset(3, 6, 5) == 2048 + 512 + 128


@pytest.mark.parametrize("record, names", [(TRIANGLE, TRI_COEFFICIENTS), (PRIMITIVE_INFO, INFO_VALUES),
                                           (GROUP_BOX, ("max_z", "max_y", "min_z"))],
                         ids=lambda v: getattr(v, "name", None) or "fields")
@pytest.mark.parametrize("n", [0, 1, 7])
def test_raw_run_equals_field_by_field(record, names, n):
    """The one-pass read of a run of fields gives each field's raw bits, the last record's too."""
    w = np.random.default_rng(n).integers(0, 2**32, size=(n, record.dwords), dtype=np.uint32)
    expect = np.stack([record.raw(w, k) for k in names], axis=1).reshape(n, len(names))
    got = record.raw_run(w, names)
    assert got.dtype == np.uint32 and got.shape == (n, len(names))
    assert np.array_equal(got, expect)


@pytest.mark.parametrize("names", [("bd", "bnu"), ("bd", "mat_index"), ("mat_index", "axis")])
def test_raw_run_refuses_fields_that_are_not_a_byte_run(names):
    with pytest.raises(ValueError, match="not a byte-aligned run"):
        TRIANGLE.raw_run(np.zeros((2, TRIANGLE.dwords), np.uint32), names)


@pytest.mark.parametrize("mode", sorted(FRAMEBUFFER_PACKING))
def test_framebuffer_rgb_reads_each_channel_at_its_bit_position(mode: int) -> None:
    rng = np.random.default_rng(mode)
    words = rng.integers(0, 1 << 32, size=(37, 53), dtype=np.uint64).astype(np.uint32)
    shifts = FRAMEBUFFER_PACKING[mode]
    for raw in (words, words[:30, :41]):  # whole, and cropped as the driver crops a padded surface
        want = np.empty(raw.shape + (3,), np.uint8)
        for c in range(3):  # the rule itself, word by word
            want[..., c] = [[(int(w) >> shifts[c]) & 0xFF for w in row] for row in raw]
        got = framebuffer_rgb(raw, mode)
        assert got.dtype == np.uint8 and got.flags.c_contiguous and np.array_equal(got, want)
