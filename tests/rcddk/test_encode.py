"""Encoders against byte images computed by hand, and decode(encode(scene)) round trips."""
import numpy as np
from hypothesis import given, settings, strategies as st

from rchal.spec.numformats import f24_quantize_array
from rchal.spec.records import PRIMITIVE_INFO, TRIANGLE, mip_level_offset
from rcddk.encode import light_block, material_block, primitive_info_records, triangle_records
from rcddk.heap import DeviceHeap
from rcddk.scene import SPOT, Light, Material, TriangleSet
from rcddk.textures import mip_chain, texture_image, texture_word, upload_texture


def test_triangle_record_by_hand():
    # v0 (2,3,5), v1 (3,3,5), v2 (2,4,5): n = (v2-v0) x (v1-v0) = (0,0,-1), k = z,
    # beta = x - 2, gamma = y - 3: bd -2, cd -3, bnu 1, bnv -0, cnu -0, cnv 1, nd 5, nu nv 0
    v = np.array([[[2, 3, 5], [3, 3, 5], [2, 4, 5]]], np.float32)
    w = triangle_records(TriangleSet(v, material=np.array([3])))
    assert [int(x) for x in w[0]] == [0x00C00000, 0x0000C080, 0x0000003F, 0x00000000,
                                      0x40003F00, 0x00000041, 0x00000000, 0x00002003]


def test_degenerate_triangle_is_never_hit():
    v = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]]], np.float32)
    f = TRIANGLE.unpack(triangle_records(TriangleSet(v)))
    assert f["bd"][0] == f["cd"][0] == f["nd"][0] == 10000.0
    assert all(f[k][0] == 0 for k in ("bnu", "bnv", "cnu", "cnv", "nu", "nv"))


def test_material_block_by_hand():
    m = Material(ambient=(1.0, 0.5, 0.0), diffuse=(0.0, 0.0, 2.0), specular=(0.25, 0, 0),
                 specular_level=256.0, shininess=0.0, reflectance=0.5, transmittance=0.0,
                 refraction_index=2.0)
    assert [int(x) for x in material_block(m)] == [
        0x3F0000, 0x3E0000, 0, 0, 0, 0x400000, 0x3D0000, 0, 0,
        0x470000, 0, 0x3E0000, 0, 0x3E0000,  # level 256, exponent 0, reflectance, t, 1/eta
        0x0C000000, 0x0C000000]


def test_light_block_by_hand():
    light = Light(type=SPOT, position=(1, 2, 0), direction=(0, 0, -1), ambient=(0.5, 0, 0),
                  diffuse=(1, 1, 1), specular=(0, 0, 0), inner_cone=0.0, outer_cone=60.0,
                  falloff=2.0, attenuation=(0.5, 0.25, 0.0), atten_start=1.0, atten_end=256.0)
    w = [int(x) for x in light_block(light)]
    assert w[0:6] == [0x3F0000, 0x400000, 0, 0, 0, 0xBF0000]
    assert w[6:9] == [0x3F0000, 0x3E0000, 0x400000]      # cos 0, cos 60, falloff 2
    assert w[9:18] == [0x3E0000, 0, 0, 0x3F0000, 0x3F0000, 0x3F0000, 0, 0, 0]
    assert w[18:23] == [0x3F0000, 0x470000, 0x3E0000, 0x3D0000, 0]
    assert w[23] == 0b110                                 # spot, attenuation on


def decode_vertices(rec):
    """Vertices back from a Wald record: where (beta, gamma) = (0,0), (1,0), (0,1)."""
    k = int(rec["axis"][0])
    u, v = (k + 1) % 3, (k + 2) % 3
    g = {n: float(rec[n][0]) for n in ("bd", "cd", "bnu", "bnv", "cnu", "cnv", "nd", "nu", "nv")}
    a = np.array([[g["bnu"], g["bnv"]], [g["cnu"], g["cnv"]]])
    out = []
    for beta, gamma in ((0, 0), (1, 0), (0, 1)):
        hu, hv = np.linalg.solve(a, [beta - g["bd"], gamma - g["cd"]])
        p = np.zeros(3)
        p[u], p[v] = hu, hv
        p[k] = g["nd"] - g["nu"] * hu - g["nv"] * hv
        out.append(p)
    return np.array(out)


coord = st.floats(-50, 50, width=32)


@settings(max_examples=200, deadline=None)
@given(st.lists(coord, min_size=9, max_size=9))
def test_decode_encode_triangle_within_f24(vals):
    v = np.array(vals, np.float64).reshape(1, 3, 3)
    e1, e2 = v[0, 1] - v[0, 0], v[0, 2] - v[0, 0]
    area2 = np.linalg.norm(np.cross(e1, e2))
    size = max(np.linalg.norm(e1), np.linalg.norm(e2))
    if size < 1 or area2 < 0.3 * size * size:       # keep triangles well shaped
        return
    rec = TRIANGLE.unpack(triangle_records(TriangleSet(v.astype(np.float32))))
    back = decode_vertices(rec)
    # f24 keeps 16 fraction bits; offsets from the origin are amplified by the plane terms
    scale = np.abs(v).max() + size
    assert np.abs(back - v[0]).max() <= 2.0 ** -10 * scale * (size * size / area2)


@given(st.lists(st.floats(-4, 4, width=32), min_size=15, max_size=15))
def test_decode_encode_primitive_info(vals):
    n = np.array(vals[:9], np.float32).reshape(1, 3, 3)
    uv = np.array(vals[9:], np.float32).reshape(1, 3, 2)
    tris = TriangleSet(np.eye(3, dtype=np.float32)[None], normals=n, uvs=uv, material=np.array([511]))
    f = PRIMITIVE_INFO.unpack(primitive_info_records(tris))
    got_n = np.array([[f[f"n{i}_{c}"][0] for c in "xyz"] for i in range(3)])
    got_uv = np.array([[f[f"{c}{i}"][0] for c in "uv"] for i in range(3)])
    np.testing.assert_array_equal(got_n, f24_quantize_array(n[0]))
    np.testing.assert_array_equal(got_uv, f24_quantize_array(uv[0]))
    assert f["mat_index"][0] == 511 and f["base_lod"][0] == 1.0


def gradient_texture():
    y, x = np.mgrid[0:16, 0:16]
    return np.stack([x, y, np.zeros_like(x), np.full_like(x, 255)], axis=-1).astype(np.uint8)


def test_texture_16x16_with_mips_by_hand():
    levels = mip_chain(gradient_texture())
    assert [lv.shape[:2] for lv in levels] == [(16, 16), (8, 8)]   # down to min side 8
    words, lw, lh = texture_image(levels)
    assert (lw, lh) == (4, 4) and words.size == 256 + 64
    # level 0 texel (5, 2): tile 0, top-right quad (16), row 2 (8), column 1 -> 25
    assert int(words[25]) == (5 << 24) | (2 << 16) | 255
    # level 0 texel (9, 12): tile (1, 1) = 64 * (1 + 2) = 192, bottom-left quad 32, row 0, col 1
    assert int(words[192 + 32 + 1]) == (9 << 24) | (12 << 16) | 255
    # level 1 texel (1, 1) averages x, y in {2, 3}: (2+3+2+3) >> 2 = 2; index 5 after 256
    assert mip_level_offset(1, 4, 4) == 256
    assert int(words[256 + 5]) == (2 << 24) | (2 << 16) | 255


class _FakeDriver:
    def __init__(self):
        self.heap = DeviceHeap(1 << 20)
        self.writes = []
        self.hal = self

    def write_mem(self, addr, data):
        self.writes.append((addr, np.asarray(data).copy()))


def test_texture_upload_word_and_memory_reuse():
    d = _FakeDriver()
    d.heap.alloc(100)                            # something before it
    up = upload_texture(d, mip_chain(gradient_texture()))
    assert up.address % 0x2000 == 0 and up.nbytes == 320 * 4
    word = texture_word(up, enable=True)
    assert word == (up.address >> 12) | (4 << 18) | (4 << 22) | (1 << 26) | (1 << 27) \
        | (1 << 30) | (1 << 31)
    from rcddk.textures import release_texture
    release_texture(d, up)
    again = upload_texture(d, mip_chain(gradient_texture()))
    assert again.address == up.address           # the freed range is reused


@given(st.lists(st.floats(-1e6, 1e6, width=32), min_size=6, max_size=6))
def test_boxes_are_rounded_outward(vals):
    from rchal.spec.numformats import f24_decode_array
    from rcddk.encode import f24_box_words
    lo = np.minimum(vals[:3], vals[3:]).astype(np.float32)
    hi = np.maximum(vals[:3], vals[3:]).astype(np.float32)
    lw, hw = f24_box_words(lo, hi)
    dl, dh = f24_decode_array(lw), f24_decode_array(hw)
    assert np.all(dl <= lo) and np.all(dh >= hi)
    # and never by more than one ULP of the value (2^-16 relative, or the smallest f24)
    assert np.all(lo - dl <= np.abs(lo) * 2.0 ** -15 + 2.0 ** -61)
    assert np.all(dh - hi <= np.abs(hi) * 2.0 ** -15 + 2.0 ** -61)


def test_box_rounding_examples():
    from rcddk.encode import f24_box_words
    lw, hw = f24_box_words(np.array([-100000.7, 1.0, 0.0]), np.array([100000.7, 2.0, 0.0]))
    from rchal.spec.numformats import f24_decode_array
    assert f24_decode_array(lw)[0] < -100000.7 and f24_decode_array(hw)[0] > 100000.7
    assert f24_decode_array(lw)[1] == 1.0 and f24_decode_array(hw)[1] == 2.0  # exact stays
    assert lw[2] == 0 and hw[2] == 0


def test_run_packer_equals_the_spec_packer_field_by_field():
    # the byte run of f24 (and f32) fields against Record.pack, one shift per field
    from rchal.spec.records import INFO_VALUES, PRIMITIVE_INFO_F32, TRI_COEFFICIENTS, TRIANGLE_F32
    from rcddk.encode import run_packer
    rng = np.random.default_rng(5)
    n = 300
    for record, names in ((TRIANGLE, TRI_COEFFICIENTS), (TRIANGLE_F32, TRI_COEFFICIENTS),
                          (PRIMITIVE_INFO, INFO_VALUES), (PRIMITIVE_INFO_F32, INFO_VALUES)):
        vals = (rng.normal(size=(n, len(names))) * 10.0 ** rng.integers(-25, 25, (n, 1)))
        vals = vals.astype(np.float32)
        vals[0, 0], vals[1, 1] = 0.0, -0.0
        others = {}
        if "mat_index" in {f.name for f in record.fields}:
            others = dict(mat_index=rng.integers(0, 512, n).astype(np.uint32),
                          texture_only=rng.integers(0, 2, n).astype(np.uint32))
        expect = record.pack(n, **{nm: vals[:, i] for i, nm in enumerate(names)}, **others)
        assert np.array_equal(run_packer(record, names)(vals, **others), expect), record.name


def test_run_packer_refuses_fields_that_are_not_a_run():
    import pytest
    from rcddk.encode import field_run
    with pytest.raises(ValueError, match="triangle: fields cd, bd are not a DWORD-aligned run"):
        field_run(TRIANGLE, ("cd", "bd"))
    with pytest.raises(ValueError, match="primitive_info"):
        field_run(PRIMITIVE_INFO, ("base_lod", "mat_index"))


def test_records_do_not_depend_on_the_chunking():
    # a scene longer than several chunks: every record equals that triangle encoded alone
    from rcddk.encode import CHUNK
    rng = np.random.default_rng(11)
    n = 2 * CHUNK + 37
    v = rng.normal(size=(n, 3, 3)).astype(np.float32)
    tris = TriangleSet(v, material=rng.integers(0, 512, n), flags=rng.integers(0, 8, n),
                       uvs=rng.random((n, 3, 2)), base_lod=rng.random(n) * 4)
    recs, infos = triangle_records(tris), primitive_info_records(tris)
    for i in (0, CHUNK - 1, CHUNK, CHUNK + 1, 2 * CHUNK, n - 1):
        one = TriangleSet(v[i:i + 1], material=tris.material[i:i + 1], flags=tris.flags[i:i + 1],
                          normals=tris.normals[i:i + 1], uvs=tris.uvs[i:i + 1],
                          base_lod=tris.base_lod[i:i + 1])
        assert np.array_equal(recs[i], triangle_records(one)[0]), i
        assert np.array_equal(infos[i], primitive_info_records(one)[0]), i
    f = PRIMITIVE_INFO.unpack(infos)
    assert np.array_equal(f["mat_index"], tris.material)
    assert np.array_equal(f["u2"], f24_quantize_array(tris.uvs[:, 2, 0]))


class _LogHal:
    def __init__(self):
        self.sent = []

    def write_mem(self, addr, data):
        self.sent.append((addr, bytes(data)))


def test_region_sends_only_the_bursts_that_changed():
    from rcddk.regions import Region
    r = Region("node", _LogHal(), DeviceHeap(1 << 20))
    r.ensure(10_000)
    data = np.arange(10_000, dtype=np.uint32).view(np.uint8)[:10_000].copy()
    assert r.write(0, data) == 10_048             # a fresh region: every burst, rounded up
    r.hal.sent.clear()
    assert r.write(0, data) == 0 and r.hal.sent == []
    changed = data.copy()
    changed[130] ^= 1              # burst 2 (128..191)
    changed[9_000] ^= 1            # burst 140 (8960..9023)
    assert r.write(0, changed) == 9024 - 128
    assert [(a - r.addr, len(b)) for a, b in r.hal.sent] == [(128, 9024 - 128)]
    assert r.hal.sent[0][1] == changed[128:9024].tobytes()


def test_first_last_difference_against_a_listing_of_all_differences():
    from rcddk.regions import _first_last_difference
    rng = np.random.default_rng(2)
    for size in (1, 7, 8, 9, 63, 64, 65, 1000):
        for _ in range(30):
            a = rng.integers(0, 4, size, dtype=np.uint8)
            b = a.copy()
            b[rng.random(size) < rng.choice([0.0, 0.01, 0.3])] += 1
            d = np.flatnonzero(a != b)
            expect = (int(d[0]), int(d[-1])) if d.size else (-1, -1)
            assert _first_last_difference(a, b) == expect, (size, d)
