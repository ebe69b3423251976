"""Values at the f24 flush and saturation limits (2^-62, 2^64) entering through the API, in
every precision variant. f24 flushes magnitudes below 2^-62 to 0 and saturates those of
2^65 and more to 0x7FFFFF (3.69e19); float32 overflows at 2^128; every frame must still
finish with no NaN or infinity in the framebuffer (SIMX error 10, raised by the driver)."""
import numpy as np
import pytest

from rcapi import (RC_AMBIENT, RC_AMBIENT_AND_DIFFUSE, RC_ATTENUATION_RANGE,
                   RC_CONSTANT_ATTENUATION, RC_DIFFUSE,
                   RC_FRONT_AND_BACK, RC_LIGHT0, RC_LIGHTING, RC_MODELVIEW, RC_POSITION,
                   RC_REFRACTION_INDEX, RC_SHININESS, RC_SPECULAR, RC_SPECULAR_LEVEL,
                   RC_TRANSMITTANCE, rcBindMaterial, rcClearColor, rcEnable, rcLightf, rcLightfv,
                   rcLoadIdentity, rcMaterialf, rcMaterialfv, rcMatrixMode, rcScalef,
                   rcStaticSceneBegin, rcStaticSceneEnd, rcTranslatef)

from .ext_helpers import VARIANTS, api_camera, api_context, api_draw, api_frame

W, H = 32, 24
BIG, TINY = 2.0 ** 64, 2.0 ** -62
TRIANGLE = np.array([[[0, 1, 0], [-1, -1, 0], [1, -1, 0]]], np.float32)
CLEAR = (0.1, 0.2, 0.3)


def frame(variant, scale=1.0, offset=(0, 0, 0), colour=(0.8, 0.4, 0.2), clear=CLEAR, light=None,
          material=None):
    """The frame of one triangle (default light unless ``light``): (centre pixel, corner)."""
    with api_context(variant, W, H):
        rcClearColor(*clear, 1.0)
        api_camera(W, H)
        if light is not None:
            rcEnable(RC_LIGHTING)
            rcEnable(RC_LIGHT0)
            for k, v in light.items():
                (rcLightfv if isinstance(v, list) else rcLightf)(RC_LIGHT0, k, v)
        rcStaticSceneBegin()
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcTranslatef(*offset)
        rcScalef(scale, scale, scale)
        rcBindMaterial(1)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [*colour, 1])
        for k, v in (material or {}).items():
            (rcMaterialfv if isinstance(v, list) else rcMaterialf)(RC_FRONT_AND_BACK, k, v)
        api_draw(TRIANGLE)
        rcStaticSceneEnd()
        img = api_frame(W, H).astype(int)
    return img[H // 2, W // 2], img[1, 1]


def byte(c):
    return int(256 * min(max(c, 0.0), 0.99999237))


# the default light (DESIGN 5): ambient 1, diffuse 0.1 at (0, 0, 1); n.l = 1 at the centre
def lit(c):
    return byte(c * 1.1)


@pytest.mark.parametrize("variant", VARIANTS)
def test_colours_saturate_and_flush(variant):
    """Bound: a colour of 2^64 (or 1e30, saturated) shows as 255, one of 2^-62 / 2 flushes to
    0 (f24) or stays below 1/256 (f32, f64): both are byte 0; the other channel exact."""
    c, _ = frame(variant, colour=(BIG, TINY / 2, 0.5))
    assert c.tolist() == [255, 0, lit(0.5)]
    c, _ = frame(variant, colour=(1e30, TINY, 0.5))
    assert c.tolist() == [255, 0, lit(0.5)]


@pytest.mark.parametrize("variant", VARIANTS)
def test_clear_colour_limits(variant):
    """Bound: a background of (2^64, 0.5, 2^-62) is (255, 128, 0)."""
    _c, corner = frame(variant, clear=(BIG, 0.5, TINY))
    assert corner.tolist() == [255, 128, 0]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("scale", [TINY, 2.0 ** -40])
def test_vanishing_triangle(variant, scale):
    """Bound: a triangle scaled by 2^-62 (its vertices flush to 0 in f24) or 2^-40 (smaller
    than any pixel's footprint) is not seen: every probed pixel is the background."""
    c, corner = frame(variant, scale=scale)
    assert c.tolist() == corner.tolist() == [byte(v) for v in CLEAR]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("scale", [2.0 ** 40, BIG])
def test_huge_triangle(variant, scale):
    """Bound: a triangle scaled by 2^40 or 2^64 around the view axis (the camera is inside
    it, its Wald coefficients near the f24 limits) covers the whole view in its colour: the
    centre exactly lit by the default light, the corner between its ambient and that."""
    c, corner = frame(variant, scale=scale)
    assert c.tolist() == [lit(0.8), lit(0.4), lit(0.2)]
    assert all(byte(v) <= k <= lit(v) for v, k in zip((0.8, 0.4, 0.2), corner.tolist(), strict=True)), corner


@pytest.mark.parametrize("variant", VARIANTS)
def test_light_at_two_to_the_64(variant):
    """Bound: a point light at (2^64, 2^64, 2^64) is a light from direction (1, 1, 1) / sqrt 3;
    only f64 computes that: ambient + diffuse * n.l within 2/255. The others cannot hold
    |L|^2 = 3 * 2^128 and each fails its own way, all without NaN: f24 and f32 (float32)
    overflow it to infinity, the normalised L becomes 0 and the diffuse term vanishes (the
    ambient term only); f24x, the hardware's arithmetic, saturates it at 2^65, so that the
    "unit" vector L / |L| has components near 2^31.5 and the diffuse term saturates to white
    (hardware behaviour: the board would light the surface fully)."""
    light = {RC_POSITION: [BIG, BIG, BIG, 1.0], RC_DIFFUSE: [1.0, 1.0, 1.0, 1.0],
             RC_AMBIENT: [0.25, 0.25, 0.25, 1.0]}
    c, _ = frame(variant, colour=(0.8, 0.4, 0.2), light=light)
    want = {"f64": [byte((0.25 + 3 ** -0.5) * v) for v in (0.8, 0.4, 0.2)],
            "f24x": [255, 255, 255]}.get(variant, [byte(0.25 * v) for v in (0.8, 0.4, 0.2)])
    assert np.abs(c - want).max() <= 2, (c, want)


@pytest.mark.parametrize("variant", VARIANTS)
def test_light_colour_and_attenuation_limits(variant):
    """Bound: a light diffuse of (2^64, 1, 2^-62) saturates red and flushes blue; a constant
    attenuation of 2^64 leaves the ambient term only; one of 2^-62 (a gain of 2^62)
    saturates every lit channel; all within 1/255."""
    base = {RC_POSITION: [0, 0, 5, 1.0], RC_AMBIENT: [0.25, 0.25, 0.25, 1.0],
            RC_ATTENUATION_RANGE: [0.0, 100.0]}
    c, _ = frame(variant, colour=(0.5, 0.5, 0.5), light={**base, RC_DIFFUSE: [BIG, 1.0, TINY, 1.0]})
    assert np.abs(c - [255, byte(0.5 * 1.25), byte(0.125)]).max() <= 1, c
    c, _ = frame(variant, colour=(0.5, 0.5, 0.5), light={**base, RC_CONSTANT_ATTENUATION: BIG})
    assert np.abs(c - [byte(0.125)] * 3).max() <= 1, c
    c, _ = frame(variant, colour=(0.5, 0.5, 0.5), light={**base, RC_CONSTANT_ATTENUATION: TINY})
    assert c.tolist() == [255, 255, 255], c


@pytest.mark.parametrize("variant", VARIANTS)
def test_specular_and_refraction_limits(variant):
    """Bound: a specular colour of 2^64 saturates the highlight to white; refraction indices
    2^64 and 2^-62 on a half-transmitting triangle finish and stay within the colours of
    the triangle and the background mixed half and half (no NaN, no black hole)."""
    light = {RC_POSITION: [0, 0, 5, 1.0], RC_SPECULAR: [1.0, 1.0, 1.0, 1.0]}
    c, _ = frame(variant, light=light, material={RC_SPECULAR: [BIG, BIG, BIG, 1.0],
                                                 RC_SPECULAR_LEVEL: 1.0, RC_SHININESS: 128.0})
    assert c.tolist() == [255, 255, 255], c
    for eta in (BIG, TINY):
        c, _ = frame(variant, material={RC_TRANSMITTANCE: [0.5, 0.5, 0.5, 1.0],
                                        RC_REFRACTION_INDEX: eta})
        want = [byte(0.5 * lit(v) / 256 + 0.5 * b) for v, b in zip((0.8, 0.4, 0.2), CLEAR, strict=True)]
        assert np.abs(c - want).max() <= 3, (eta, c, want)
