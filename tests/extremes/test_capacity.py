"""Extremes of capacity, through the API, in every precision variant: 8 lights, 511
materials, a 1024 x 1024 texture, a 2048 x 2048 viewport.

Every frame must finish without a device error: a NaN or infinite colour would be SIMX
error 10, which the driver raises.
"""
import math

import numpy as np
import pytest

from rcapi import (RC_AMBIENT, RC_AMBIENT_AND_DIFFUSE, RC_CLAMP_TO_EDGE, RC_DIFFUSE,
                   RC_FRONT_AND_BACK, RC_GENERATE_MIPMAP, RC_LIGHT0, RC_LIGHTING, RC_POSITION,
                   RC_RGB, RC_TEXTURE_2D, RC_TEXTURE_WRAP_S, RC_TEXTURE_WRAP_T, RC_UNSIGNED_BYTE,
                   rcBindMaterial, rcBindTexture, rcClearColor, rcEnable, rcGenMaterials,
                   rcGenTextures, rcLightfv, rcMaterialfv,
                   rcStaticSceneBegin, rcStaticSceneEnd, rcTexImage2D, rcTexParameteri)

from .ext_helpers import VARIANTS, api_camera, api_context, api_draw, api_frame, quad


def flat_light():
    """Light 0 with ambient 1 and no diffuse: a surface shows its material's ambient exactly."""
    rcEnable(RC_LIGHTING)
    rcEnable(RC_LIGHT0)
    rcLightfv(RC_LIGHT0, RC_POSITION, [0, 0, 10, 1])
    rcLightfv(RC_LIGHT0, RC_AMBIENT, [1, 1, 1, 1])
    rcLightfv(RC_LIGHT0, RC_DIFFUSE, [0, 0, 0, 1])


@pytest.mark.parametrize("variant", VARIANTS)
def test_eight_lights_add_up(variant):
    """Bound: each of 8 shadowed point lights adds its diffuse * cos term: the centre pixel is
    floor(256 * sum) within 1/255, and every lit pixel traces 8 shadow rays."""
    w, h = 48, 32
    lights = [((2.5 * math.cos(k * math.pi / 4), 2.5 * math.sin(k * math.pi / 4), 3.0),
               0.04 + 0.02 * k) for k in range(8)]
    with api_context(variant, w, h) as ctx:
        api_camera(w, h, eye=(0, 0, 3))
        rcEnable(RC_LIGHTING)
        for k, (pos, dif) in enumerate(lights):
            rcEnable(RC_LIGHT0 + k)
            rcLightfv(RC_LIGHT0 + k, RC_POSITION, [*pos, 1])
            rcLightfv(RC_LIGHT0 + k, RC_DIFFUSE, [dif, dif, dif, 1])
            rcLightfv(RC_LIGHT0 + k, RC_AMBIENT, [0, 0, 0, 1])
        rcStaticSceneBegin()
        rcBindMaterial(1)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [1, 1, 1, 1])
        api_draw(quad((0, 0, 0), (3, 0, 0), (0, 3, 0)))
        rcStaticSceneEnd()
        img = api_frame(w, h)
        rep = ctx.driver.report()
    # the centre pixel's ray hits near the origin (pixel centres straddle it: use the 4 around)
    expect = sum(d * 3.0 / math.sqrt(2.5 ** 2 + 9.0) for _p, d in lights)
    centre = img[h // 2 - 1:h // 2 + 1, w // 2 - 1:w // 2 + 1, 0].astype(int)
    assert np.all(np.abs(centre - math.floor(256 * expect)) <= 1), (centre, expect)
    assert rep["ray_count_1"] == 8 * w * h == rep["shadow_rays"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_511_materials_each_show_their_colour(variant):
    """Bound: 511 quads, each with its own material 1..511 (colour (r, g, b) = k/8 + 1/16 from
    the name's octal digits, exact in f24): every quad's centre pixel is that colour exactly."""
    n, cell = 23, 6
    w = h = n * cell
    with api_context(variant, w, h):
        api_camera(w, h, eye=(0, 0, 1.0 / math.tan(math.radians(30))), fov_y=60.0)
        rcClearColor(0, 0, 0, 1)
        flat_light()
        names = rcGenMaterials(511)
        assert names == list(range(1, 512))
        rcStaticSceneBegin()
        for m in names:
            c = [((m >> s) & 7) / 8 + 1 / 16 for s in (0, 3, 6)]
            rcBindMaterial(m)
            rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, c + [1])
            i, j = divmod(m, n)
            cx, cy = -1 + (2 * j + 1) / n, 1 - (2 * i + 1) / n
            api_draw(quad((cx, cy, 0), (0.8 / n, 0, 0), (0, 0.8 / n, 0)))
        rcStaticSceneEnd()
        img = api_frame(w, h)
    for m in range(1, 512):
        i, j = divmod(m, n)
        got = img[i * cell + cell // 2, j * cell + cell // 2].astype(int)
        want = [int(256 * (((m >> s) & 7) / 8 + 1 / 16)) for s in (0, 3, 6)]
        assert got.tolist() == want, (m, got, want)


def texture_1024() -> np.ndarray:
    """RGB texel (x, y): R = x mod 256, G = y mod 256, B = 64 (x div 256) + 16 (y div 256)."""
    y, x = np.mgrid[0:1024, 0:1024]
    return np.stack([x & 255, y & 255, 64 * (x >> 8) + 16 * (y >> 8)], -1).astype(np.uint8)


@pytest.mark.parametrize("variant", VARIANTS)
def test_1024_texture_level_0_texel_for_texel(variant):
    """Bound: a 1024 x 1024 texture (no mip chain) on a quad that fills a 256 x 256 view, its
    texture coordinates shifted by a quarter texel so that pixel (i, j) samples a quarter of
    the way from texel 4 i + 2 to its neighbour (texel corners sit on integer coordinates; a
    pixel centre exactly on a corner, or half way, would make the result hinge on the last
    bit of the coordinate), clamped at the edges: at least 99% of pixels equal texel
    (4 i + 2, 4 j + 2) within 1/255 in every channel."""
    w = h = 256
    tex = texture_1024()
    with api_context(variant, w, h, mib=64):
        api_camera(w, h, eye=(0, 0, 1.0 / math.tan(math.radians(30))), fov_y=60.0)
        flat_light()
        t = rcGenTextures(1)[0]
        rcBindMaterial(1)
        rcEnable(RC_TEXTURE_2D)
        rcBindTexture(RC_TEXTURE_2D, t)
        rcTexParameteri(RC_TEXTURE_2D, RC_GENERATE_MIPMAP, 0)
        rcTexParameteri(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S, RC_CLAMP_TO_EDGE)
        rcTexParameteri(RC_TEXTURE_2D, RC_TEXTURE_WRAP_T, RC_CLAMP_TO_EDGE)
        rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 1024, 1024, 0, RC_RGB, RC_UNSIGNED_BYTE, tex)
        rcStaticSceneBegin()
        uv = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]]) + 0.25 / 1024
        api_draw(quad((0, 0, 0), (1, 0, 0), (0, 1, 0)), uv)
        rcStaticSceneEnd()
        img = api_frame(w, h).astype(int)
    ii, jj = np.mgrid[0:h, 0:w]
    ok = np.zeros((h, w), bool)
    for rows in (1023 - (4 * ii + 2), 4 * ii + 2):       # the API may store the rows either way
        want = tex[rows, 4 * jj + 2].astype(int)
        good = (np.abs(img - want) <= 1).all(axis=-1)
        ok = good if good.mean() > ok.mean() else ok
    assert ok.mean() >= 0.99, ok.mean()


@pytest.mark.parametrize("variant", [pytest.param(v, marks=pytest.mark.slow) if v == "f24x" else v
                                     for v in VARIANTS])
def test_2048_viewport(variant):
    """Bound: a 2048 x 2048 frame (the largest viewport) of a quad covering x < 0: columns
    below 1023 are the quad, above 1024 the background, in every row."""
    w = h = 2048
    with api_context(variant, w, h, mib=64):
        api_camera(w, h, eye=(0, 0, 1.0 / math.tan(math.radians(30))), fov_y=60.0)
        rcClearColor(0, 0, 1, 1)
        flat_light()
        rcStaticSceneBegin()
        rcBindMaterial(1)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [1, 0.5, 0, 1])
        api_draw(quad((-1, 0, 0), (1, 0, 0), (0, 1.5, 0)))
        rcStaticSceneEnd()
        img = api_frame(w, h)
    assert img.shape == (2048, 2048, 3)
    left, right = img[:, :1023], img[:, 1025:]
    assert (left[..., 0] == 255).all() and (left[..., 2] == 0).all()
    assert (right[..., 2] == 255).all() and (right[..., 0] == 0).all()
