"""Textures (API.md 3): names, binding through materials, rcTexImage2D checks and
decoding, mipmaps, parameters, and the device layout in rcddk.textures."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi.textures import decode_pixels
from rcddk.textures import mip_chain
from rcddk.textures import texture_image, texture_word, TextureUpload
from rchal.spec.records import texel_index
from .rcapi_state import no_error, snapshot


def img(w, h, c=3, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (h, w, c), dtype=np.uint8)


def test_names_and_binding(ctx):
    assert rcIsTexture(0)
    assert rcGenTextures(2) == [1, 2]
    rcBindTexture(RC_TEXTURE_2D, 2)
    assert rcGetIntegerv(RC_TEXTURE_BINDING_2D)[0] == 2
    rcBindTexture(RC_TEXTURE_2D_NORMAL, 9)
    assert rcIsTexture(9) and rcGetIntegerv(RC_TEXTURE_BINDING_2D)[0] == 9
    m0 = ctx.materials.cur
    assert m0.slots[0].texture.name == 2 and m0.slots[1].texture.name == 9
    rcBindMaterial(1)                              # copy: same textures
    assert ctx.materials.cur.slots[0].texture is m0.slots[0].texture
    assert rcGetIntegerv(RC_TEXTURE_BINDING_2D)[0] == 2   # the material's diffuse texture
    rcBindTexture(0x1234, 1)
    assert rcGetError() == RC_INVALID_ENUM
    rcDeleteTextures(1, [2])
    assert not rcIsTexture(2)
    assert rcGetIntegerv(RC_TEXTURE_BINDING_2D)[0] == 0
    assert ctx.materials.cur.slots[0].texture.name == 2   # materials keep it alive
    rcGenTextures(-1)
    assert rcGetError() == RC_INVALID_VALUE
    no_error(ctx)


@pytest.mark.parametrize("args,err", [
    ((0x1234, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_ENUM),
    ((RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_LUMINANCE, RC_UNSIGNED_BYTE), RC_INVALID_ENUM),
    ((RC_TEXTURE_2D, 0, RC_ALPHA, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGBA, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_OPERATION),
    ((RC_TEXTURE_2D, 1, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 1, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGB, 24, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGB, 8, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGB, 2048, 16, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGB, 16, 0, 0, RC_RGB, RC_UNSIGNED_BYTE), RC_INVALID_VALUE),
    ((RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_FLOAT), RC_INVALID_ENUM),
    ((RC_TEXTURE_2D, 0, RC_RGBA, 16, 16, 0, RC_RGBA, RC_UNSIGNED_SHORT), RC_INVALID_ENUM),
    ((RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_SHORT_5_6_5), RC_INVALID_ENUM),
])
def test_teximage_checks(ctx, args, err):
    rcBindTexture(RC_TEXTURE_2D, 1)
    before = snapshot(ctx)
    rcTexImage2D(*args, bytes(2048 * 16 * 4))
    assert rcGetError() == err
    assert snapshot(ctx) == before


def test_teximage_rgb_rgba_565_and_alpha(ctx):
    rcBindTexture(RC_TEXTURE_2D, 1)
    a = img(32, 16)
    rcTextureAlpha(200)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 32, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, a)
    t = ctx.textures.objects[1]
    assert t.size == (32, 16)
    np.testing.assert_array_equal(t.levels[0][..., :3], a)
    assert np.all(t.levels[0][..., 3] == 200)
    assert [lv.shape[:2] for lv in t.levels] == [(16, 32), (8, 16)]
    rgba = img(16, 16, 4)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGBA, 16, 16, 0, RC_RGBA, RC_BYTE, rgba.tobytes())
    np.testing.assert_array_equal(t.levels[0], rgba)
    v = np.full(256, (31 << 11) | (0 << 5) | 16, np.uint16)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_SHORT, v)
    assert t.levels[0][0, 0].tolist() == [255, 0, (16 << 3) | (16 >> 2), 200]
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, bytes(10))
    assert rcGetError() == RC_INVALID_VALUE                 # too few pixel bytes
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, None)
    assert t.levels[0][..., :3].max() == 0                  # NULL: a black image
    no_error(ctx)


def test_mip_chain_box_filter_truncates():
    lv0 = np.zeros((16, 64, 4), np.uint8)
    lv0[0::2, 0::2] = 3
    lv0[1::2, 1::2] = 2
    chain = mip_chain(lv0)
    assert [c.shape[:2] for c in chain] == [(16, 64), (8, 32)]
    assert np.all(chain[1] == (3 + 2) >> 2)


def test_generate_mipmap_off(ctx):
    rcTexParameteri(RC_TEXTURE_2D, RC_GENERATE_MIPMAP, 0)
    rcBindTexture(RC_TEXTURE_2D, 1)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 64, 64, 0, RC_RGB, RC_UNSIGNED_BYTE, img(64, 64))
    assert len(ctx.textures.objects[1].levels) == 1
    no_error(ctx)


def test_tex_parameters_per_material_slot(ctx):
    rcTexParameteri(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S, RC_CLAMP_TO_EDGE)
    rcTexParameterf(RC_TEXTURE_2D_NORMAL, RC_TEXTURE_WRAP_T, float(RC_MIRRORED_REPEAT))
    rcTexParameterx(RC_TEXTURE_2D, RC_TEXTURE_MIN_FILTER, RC_LINEAR)
    rcTexParameteriv(RC_TEXTURE_2D, RC_TEXTURE_MAG_FILTER, [RC_NEAREST])
    rcTexParameterfv(RC_TEXTURE_2D, RC_GENERATE_MIPMAP, [0.0])
    rcTexParameterxv(RC_TEXTURE_2D, RC_GENERATE_MIPMAP, [1])
    assert rcGetTexParameteriv(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S)[0] == RC_CLAMP_TO_EDGE
    assert rcGetTexParameteriv(RC_TEXTURE_2D, RC_TEXTURE_WRAP_T)[0] == RC_REPEAT
    assert rcGetTexParameterfv(RC_TEXTURE_2D_NORMAL, RC_TEXTURE_WRAP_T)[0] == RC_MIRRORED_REPEAT
    assert rcGetTexParameterxv(RC_TEXTURE_2D, RC_TEXTURE_MIN_FILTER)[0] == RC_LINEAR
    assert rcGetTexParameteriv(RC_TEXTURE_2D, RC_TEXTURE_MAG_FILTER)[0] == RC_NEAREST
    assert rcGetTexParameteriv(RC_TEXTURE_2D, RC_GENERATE_MIPMAP)[0] == 1
    rcBindMaterial(1)
    rcTexParameteri(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S, RC_REPEAT)
    rcBindMaterial(0)
    assert rcGetTexParameteriv(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S)[0] == RC_CLAMP_TO_EDGE
    no_error(ctx)
    before = snapshot(ctx)
    rcTexParameteri(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S, RC_LINEAR)
    assert rcGetError() == RC_INVALID_ENUM
    rcTexParameteri(0x1234, RC_TEXTURE_WRAP_S, RC_REPEAT)
    assert rcGetError() == RC_INVALID_ENUM
    rcTexParameteri(RC_TEXTURE_2D, 0x1234, RC_REPEAT)
    assert rcGetError() == RC_INVALID_ENUM
    rcGetTexParameteriv(RC_TEXTURE_2D, 0x1234)
    assert rcGetError() == RC_INVALID_ENUM
    assert snapshot(ctx) == before


def test_base_lod_latched_for_textured_triangles(ctx):
    rcViewport(0, 0, 64, 48)
    rcFrustumf(-0.64, 0.64, -0.48, 0.48, 1, 10)     # pixel size 0.02 x 0.02
    rcBindTexture(RC_TEXTURE_2D, 1)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 64, 32, 0, RC_RGB, RC_UNSIGNED_BYTE, img(64, 32))
    rcEnable(RC_TEXTURE_2D)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, np.array([0, 0, 0, 2, 0, 0, 0, 2, 0], np.float32))
    rcTexCoordPointer(2, RC_FLOAT, 0, np.array([0, 0, 1, 0, 0, 1], np.float32))
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    lod = ctx.pending_triangles().base_lod[0]
    assert lod == pytest.approx(np.sqrt(0.02 * 0.02 * 1 * 64 * 32 / 4))
    no_error(ctx)


def test_texture_layout_and_word():
    lv = img(16, 16, 4, seed=3)
    words, lw, lh = texture_image(mip_chain(lv))
    assert (lw, lh) == (4, 4) and words.size == 16 * 16 + 8 * 8
    y, x = 5, 13
    w = words[texel_index(np.array([x]), np.array([y]), 16)[0]]
    assert [(w >> s) & 0xFF for s in (24, 16, 8, 0)] == lv[y, x].tolist()
    up = TextureUpload(0x6000, words.nbytes, 4, 5, 2)
    word = texture_word(up, repeat_u=False, mirror_v=True)
    assert word & 0x3FFFF == 6 and (word >> 18) & 15 == 4 and (word >> 22) & 15 == 5
    assert (word >> 26) & 1 == 0 and (word >> 27) & 1 == 1 and (word >> 29) & 1 == 1
    assert (word >> 30) & 1 == 1 and (word >> 31) == 1
    assert texture_word(None) == 0x0C000000


def test_decode_rejects_short_input():
    from rcapi.errors import RCError
    with pytest.raises(RCError):
        decode_pixels(np.zeros(5, np.uint8), 16, 16, RC_RGB, RC_UNSIGNED_BYTE, 16)
