"""Every switch of the convention profiles (rcapi.compat, docs/api.md): one test each, named
``test_<switch>``, on a call sequence whose state or image differs between the profiles by
what the fact sheets say the vendor does, against expectations computed by hand here.

Each test runs four profiles: ``gl`` and ``vendor,-S`` must behave as GL, ``vendor`` and
``gl,+S`` as the vendor, so the switch is shown to be the one thing that moves it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context
from rcddk.encode import light_values, transmit_values
from rcddk.scene import DIRECTIONAL, POINT
from rchal.spec.registers import LIGHT, OPTION


def profiles(switch: str) -> list[tuple[str, bool]]:
    """(profile, switch on) for the four ways of writing the switch off and on."""
    return [("gl", False), (f"vendor,-{switch}", False), ("vendor", True), (f"gl,+{switch}", True)]


def state(profile: str) -> Context:
    """A context without a device (rcFinish records what the driver would be given)."""
    return Context(64, 48, render=False, compat=profile, error_checking=False)


def draw(ctx, verts, type_=RC_FLOAT, size=3, mode=RC_TRIANGLES, count=None):
    ctx.rcEnableClientState(RC_VERTEX_ARRAY)
    ctx.rcVertexPointer(size, type_, 0, verts)
    ctx.rcDrawArrays(mode, 0, len(verts) if count is None else count)


TRI = np.array([[0, 0, -2], [1, 0, -2], [0, 1, -2]], np.float32)


def ok(ctx) -> None:
    assert ctx.rcGetError() == RC_NO_ERROR, ctx.rcGetErrorReason()


# the driver kit's switches ---------------------------------------------------------------

def _quad(ctx, x0, x1, y0, y1, z):
    q = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], np.float32)
    draw(ctx, q, mode=RC_QUADS)


def test_pixel_corners():
    """A quad whose left and top edges lie a quarter pixel right of / below a pixel border:
    through centres the first covered column and row are the border's, through corners
    (the vendor) one further: half a pixel of shift, checked on the whole mask."""
    w, h, e = 32, 24, 0.25
    for profile, on in profiles("pixel_corners"):
        with Context(w, h, device="inproc://", compat=profile, error_checking=False) as ctx:
            ctx.rcuLookAt(0, 0, 0, 0, 0, -1, 0, 1, 0)
            ctx.rcuPerspective(60, w / h, 1, 100)
            view_h = 2 * math.tan(math.radians(30))
            p = view_h / h                                 # pixel size on the plane at distance 1
            z = -2.0                                       # world = 2 x image-plane coordinates
            left = 2 * (-w * p / 2 + (w / 2 + e) * p)      # image x at pixel coordinate w/2 + e
            top = 2 * (h * p / 2 - (h / 2 + e) * p)        # image y (up) at row coordinate h/2 + e
            _quad(ctx, left, 10, -10, top, z)
            ctx.rcFinish()
            ok(ctx)
            covered = ctx.rcReadPixels(0, 0, w, h, RC_RGB, RC_UNSIGNED_BYTE).max(axis=2) > 0
        # a sample at pixel coordinate c (x + 0.5 through centres, x through corners) is inside
        # when c > w / 2 + e
        shift = 0.0 if on else 0.5
        cols = np.arange(w) + shift > w / 2 + e
        rows = np.arange(h) + shift > h / 2 + e
        want = rows[:, None] & cols[None, :]
        assert (covered == want).all(), (profile, np.argwhere(covered != want)[:5])


def test_lookat():
    """up (0, 1, 1) with the view along -z: gluLookAt's basis has up (0, 1, 0); the vendor's
    keeps normalize(up) = (0, 0.7071, 0.7071) (API.md 8); the OPTION registers the device
    holds after the frame carry basis1 = -up (the Linux DDK's)."""
    r = 1 / math.sqrt(2)
    for profile, on in profiles("lookat"):
        with Context(8, 8, device="inproc://", compat=profile, error_checking=False) as ctx:
            ctx.rcuLookAt(0, 0, 5, 0, 0, 0, 0, 1, 1)
            ctx.rcFinish()
            ok(ctx)
            regs = ctx.driver.hal.read_block(OPTION)
        want_up = (0, r, r) if on else (0, 1, 0)
        got = [regs[f"basis1_{c}"] for c in "xyz"]
        np.testing.assert_allclose(got, -np.array(want_up), atol=1e-4, err_msg=profile)
        np.testing.assert_allclose([regs[f"basis0_{c}"] for c in "xyz"], [1, 0, 0], atol=1e-4)
        np.testing.assert_allclose([regs[f"basis2_{c}"] for c in "xyz"], [0, 0, 1], atol=1e-4)


def test_directional():
    """A GL-style directional light (position (0, 0, 1, 0), no spot direction) on a white
    quad facing it: GL lights it (ambient 0.2 + diffuse 0.5, byte trunc(0.7 * 256) = 179);
    the vendor's direction register is the zero spot direction: ambient only (51). The LIGHT
    registers hold the direction as each profile programs it."""
    for profile, on in profiles("directional"):
        with Context(16, 16, device="inproc://", compat=profile, error_checking=False) as ctx:
            ctx.rcEnable(RC_LIGHTING)
            ctx.rcEnable(RC_LIGHT0)
            ctx.rcLightfv(RC_LIGHT0, RC_AMBIENT, [0.2, 0.2, 0.2, 1])
            ctx.rcLightfv(RC_LIGHT0, RC_DIFFUSE, [0.5, 0.5, 0.5, 1])
            ctx.rcLightfv(RC_LIGHT0, RC_POSITION, [0, 0, 1, 0])
            _quad(ctx, -10, 10, -10, 10, -3)
            ctx.rcFinish()
            ok(ctx)
            px = ctx.rcReadPixels(0, 0, 16, 16, RC_RGB, RC_UNSIGNED_BYTE)
            regs = ctx.driver.hal.read_block(LIGHT, 0)
            light = ctx.last_frame.lights[0]
        want = 51 if on else 179
        assert abs(int(px[8, 8, 0]) - want) <= 1 and (px == px[8, 8]).all(), (profile, px[8, 8])
        direction = [regs[f"direction_{c}"] for c in "xyz"]
        np.testing.assert_allclose(direction, [0, 0, 0] if on else [0, 0, -1], atol=1e-5, err_msg=profile)
        assert light.type == DIRECTIONAL and light.direction_as_given == on
    # the vendor's way of writing one: the direction it travels and a plane point behind the scene
    v = light_values(type(light)(DIRECTIONAL, (0, 0, 50), (0, 0, -2), direction_as_given=True))
    assert (v["direction_z"], v["position_z"]) == (-1.0, 50)


# fixed point and array readings ------------------------------------------------------------

def test_fixed_unsigned():
    """-1.0 in S15.16 is 0xFFFF0000; read unsigned it is 65535.0 (API.md 0.2): in an x
    function, an x parameter array and an RC_FIXED vertex array."""
    minus_one = -65536
    for profile, on in profiles("fixed_unsigned"):
        ctx = state(profile)
        want = 65535.0 if on else -1.0
        ctx.rcTranslatex(minus_one, 0, 0)
        assert ctx.matrices.modelview[0, 3] == want, profile   # (the vendor's query is a switch too)
        ctx.rcLoadIdentity()
        ctx.rcLightxv(RC_LIGHT0, RC_DIFFUSE, [minus_one, 0, 0, 65536])
        assert ctx.rcGetLightfv(RC_LIGHT0, RC_DIFFUSE)[0] == want
        draw(ctx, np.array([[minus_one, 0, 0], [65536, 0, 0], [0, 65536, 0]], np.int32), RC_FIXED)
        ok(ctx)
        assert ctx.pending_triangles().vertices[0, 0, 0] == want
        ctx.close()


def test_fixed_texcoords():
    """An RC_FIXED texture coordinate 0x8000 is 0.5; the vendor forgot the 2^-16: 32768."""
    for profile, on in profiles("fixed_texcoords"):
        ctx = state(profile)
        ctx.rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        ctx.rcTexCoordPointer(2, RC_FIXED, 0, np.array([[0x8000, 0x10000]] * 3, np.int32))
        draw(ctx, TRI)
        ok(ctx)
        want = [32768.0, 65536.0] if on else [0.5, 1.0]
        np.testing.assert_array_equal(ctx.pending_triangles().uvs[0, 0], want, err_msg=profile)
        ctx.close()


def test_byte_unsigned():
    """An RC_BYTE position -1 (and texture coordinate -2) read as unsigned bytes: 255, 254."""
    for profile, on in profiles("byte_unsigned"):
        ctx = state(profile)
        ctx.rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        ctx.rcTexCoordPointer(2, RC_BYTE, 0, np.array([[-2, 1]] * 3, np.int8))
        draw(ctx, np.array([[-1, 0, 0], [1, 0, 0], [0, 1, 0]], np.int8), RC_BYTE)
        ok(ctx)
        t = ctx.pending_triangles()
        assert t.vertices[0, 0, 0] == (255 if on else -1), profile
        assert t.uvs[0, 0, 0] == (254 if on else -2)
        ctx.close()


def test_normals_float():
    """A normal array declared RC_SHORT whose memory holds float32 (1, 0, 0) at stride 12:
    GL reads three shorts (0, 0x3F80, 0) normalised (2c + 1) / 65535; the vendor reads 3
    floats whatever the type (API.md 4). A byte array too narrow for 3 floats is
    RC_INVALID_VALUE under the switch (never a read past the end)."""
    mem = np.array([[1, 0, 0]] * 3, np.float32).tobytes()
    gl = np.array([1, 2 * 0x3F80 + 1, 1]) / 65535
    for profile, on in profiles("normals_float"):
        ctx = state(profile)
        ctx.rcEnableClientState(RC_NORMAL_ARRAY)
        ctx.rcNormalPointer(RC_SHORT, 12, mem)
        draw(ctx, TRI)
        ok(ctx)
        np.testing.assert_allclose(ctx.pending_triangles().normals[0, 0], [1, 0, 0] if on else gl,
                                   rtol=1e-6, err_msg=profile)
        ctx.rcNormalPointer(RC_BYTE, 0, np.zeros(9, np.int8))   # 3 bytes a vertex
        draw(ctx, TRI)
        assert ctx.rcGetError() == (RC_INVALID_VALUE if on else RC_NO_ERROR)
        ctx.close()


def test_flat_normal_y():
    """(0,0,0), (1,0,0), (0,0,-1): (v1 - v0) x (v2 - v0) = (0, 1, 0); the vendor negates y."""
    for profile, on in profiles("flat_normal_y"):
        ctx = state(profile)
        draw(ctx, np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1]], np.float32))
        ok(ctx)
        np.testing.assert_array_equal(ctx.pending_triangles().normals[0], [[0, -1 if on else 1, 0]] * 3,
                                      err_msg=profile)
        ctx.close()


# lights --------------------------------------------------------------------------------------

def test_light_position():
    """Under translate(1, 2, 3): GL keeps a w = 0 position untranslated; the vendor
    transforms xyz as a point (API.md 7). A w = 2 position: GL divides, the vendor not."""
    for profile, on in profiles("light_position"):
        ctx = state(profile)
        ctx.rcTranslatef(1, 2, 3)
        ctx.rcLightfv(RC_LIGHT0, RC_POSITION, [0, 0, 1, 0])
        ctx.rcLoadIdentity()
        ctx.rcLightfv(RC_LIGHT1, RC_POSITION, [2, 4, 6, 2])
        np.testing.assert_allclose(ctx.rcGetLightfv(RC_LIGHT0, RC_POSITION),
                                   [1, 2, 4, 0] if on else [0, 0, 1, 0], err_msg=profile)
        ctx.rcEnable(RC_LIGHTING)
        ctx.rcEnable(RC_LIGHT1)
        ctx.rcFinish()
        ok(ctx)
        assert ctx.last_frame.lights[0].position == ((2, 4, 6) if on else (1, 2, 3))
        ctx.close()


def test_spot_direction():
    """Under translate(1, 2, 3) a spot direction (0, 0, -1): GL (0, 0, -1), the vendor adds
    the translation: (1, 2, 2)."""
    for profile, on in profiles("spot_direction"):
        ctx = state(profile)
        ctx.rcTranslatef(1, 2, 3)
        ctx.rcLightfv(RC_LIGHT0, RC_SPOT_DIRECTION, [0, 0, -1])
        ok(ctx)
        np.testing.assert_allclose(ctx.rcGetLightfv(RC_LIGHT0, RC_SPOT_DIRECTION),
                                   [1, 2, 2] if on else [0, 0, -1], err_msg=profile)
        ctx.close()


def test_light_default_point():
    """An enabled light never set: directional from +z by GL's rule (w = 0), a point light
    at (0, 0, 1) in the vendor's code until a parameter is set (API.md 7)."""
    for profile, on in profiles("light_default_point"):
        ctx = state(profile)
        ctx.rcEnable(RC_LIGHTING)
        ctx.rcEnable(RC_LIGHT0)
        ctx.rcFinish()
        assert ctx.last_frame.lights[0].type == (POINT if on else DIRECTIONAL), profile
        ctx.rcLightf(RC_LIGHT0, RC_SPOT_EXPONENT, 0)
        ok(ctx)
        assert ctx.lights.driver_lights(ctx.compat)[0].type == DIRECTIONAL  # what the next frame gets
        ctx.close()


# transforms ------------------------------------------------------------------------------

def test_texture_matrix():
    """Texture matrix rows (1 2 0 5), (3 4 0 6), (s, t) = (1, 2): GL (1 + 4 + 5, 3 + 8 + 6) =
    (10, 17); the vendor's 2x2 part in sequence: s' = 1 + 4 = 5, t' = 3 * 5 + 4 * 2 = 23."""
    m = np.array([[1, 2, 0, 5], [3, 4, 0, 6], [0, 0, 1, 0], [0, 0, 0, 1]], np.float64)
    for profile, on in profiles("texture_matrix"):
        ctx = state(profile)
        ctx.rcMatrixMode(RC_TEXTURE)
        ctx.rcLoadMatrixf(m.T.ravel())
        ctx.rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        ctx.rcTexCoordPointer(2, RC_FLOAT, 0, np.array([[1, 2]] * 3, np.float32))
        draw(ctx, TRI)
        ok(ctx)
        np.testing.assert_array_equal(ctx.pending_triangles().uvs[0, 0], [5, 23] if on else [10, 17],
                                      err_msg=profile)
        ctx.close()


def _skinned(ctx, palettes, weights, indices, normals=None, weight_type=RC_FLOAT):
    ctx.rcEnable(RC_MATRIX_PALETTE_OES)
    ctx.rcMatrixMode(RC_MATRIX_PALETTE_OES)
    for i, p in enumerate(palettes):
        ctx.rcCurrentPaletteMatrixOES(i)
        ctx.rcLoadMatrixf(np.asarray(p, np.float64).T.ravel())
    ctx.rcMatrixMode(RC_MODELVIEW)
    k = len(weights)
    ctx.rcMatrixIndexPointerOES(k, RC_UNSIGNED_BYTE, 0, np.array([indices] * 3, np.uint8))
    ctx.rcWeightPointerOES(k, weight_type, 0, np.array([weights] * 3))
    if normals is not None:
        ctx.rcEnableClientState(RC_NORMAL_ARRAY)
        ctx.rcNormalPointer(RC_FLOAT, 0, np.array([normals] * 3, np.float32))
    draw(ctx, TRI)
    ok(ctx)
    return ctx.pending_triangles()


def _translate(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def test_palette():
    """Modelview translate(10, 0, 0), palette translate(0, 1, 0), weight 1: GL's P v moves
    the vertex by (0, 1, 0), the vendor's P M v by (10, 1, 0) (API.md 9). Normals of the
    blend 0.5 diag(2, 1, 1) + 0.5 I: GL blends the inverse transposes (0.5 * 0.5 + 0.5 =
    0.75 in x), the vendor inverts the blend (1 / 1.5)."""
    for profile, on in profiles("palette"):
        ctx = state(profile)
        ctx.rcTranslatef(10, 0, 0)
        t = _skinned(ctx, [_translate(0, 1, 0)], [1.0], [0])
        np.testing.assert_allclose(t.vertices[0, 0], TRI[0] + ([10, 1, 0] if on else [0, 1, 0]), err_msg=profile)
        ctx.rcFinish()                  # the frame consumed, the modelview back to identity
        t = _skinned(ctx, [np.diag([2.0, 1, 1, 1]), np.eye(4)], [0.5, 0.5], [0, 1], normals=[1, 0, 0])
        np.testing.assert_allclose(t.normals[0, 0, 0], 1 / 1.5 if on else 0.75, rtol=1e-6, err_msg=profile)
        ctx.close()


def test_weights_float():
    """RC_FIXED weight words 0x8000 and 0x40000000: S15.16 0.5 and 16384; read as float32
    (the vendor) ~4.6e-41 and 2.0. Palettes translate(0, 2, 0) and translate(0, 4, 0): the
    vertex moves by the weighted mean sum w_i t_i / sum w_i of each reading."""
    words = np.array([0x8000, 0x40000000], np.int32)
    shifts = np.array([2.0, 4.0])
    for profile, on in profiles("weights_float"):
        ctx = state(profile)
        w = words.view(np.float32).astype(np.float64) if on else words / 65536.0
        t = _skinned(ctx, [_translate(0, 2, 0), _translate(0, 4, 0)], words, [0, 1], weight_type=RC_FIXED)
        np.testing.assert_allclose(t.vertices[0, 0, 1], TRI[0, 1] + (w * shifts).sum() / w.sum(), rtol=1e-6,
                                   err_msg=profile)
        ctx.close()


def test_singular_modelview():
    """scale(1, 0, 1) is singular: GL flattens y; the vendor draws the vertices untransformed."""
    for profile, on in profiles("singular_modelview"):
        ctx = state(profile)
        ctx.rcScalef(1, 0, 1)
        draw(ctx, TRI)
        ok(ctx)
        np.testing.assert_array_equal(ctx.pending_triangles().vertices[0, 2], [0, 1 if on else 0, -2],
                                      err_msg=profile)
        ctx.close()


# buffers, arrays, textures ------------------------------------------------------------------

def _vbo(ctx):
    (b,) = ctx.rcGenBuffers(1)
    ctx.rcBindBuffer(RC_ARRAY_BUFFER, b)
    ctx.rcBufferData(RC_ARRAY_BUFFER, TRI.nbytes, TRI, RC_STATIC_DRAW)
    ctx.rcEnableClientState(RC_VERTEX_ARRAY)
    ctx.rcVertexPointer(3, RC_FLOAT, 0, 0)
    return b


def test_buffer_pointer_reset():
    """bind / set the pointer / unbind / draw (the usual GL pattern) draws in GL; the
    vendor's rcBindBuffer(target, 0) reset the pointer: nothing drawn, no error, the array's
    binding 0. rcBufferData on the bound buffer resets it too."""
    for profile, on in profiles("buffer_pointer_reset"):
        ctx = state(profile)
        b = _vbo(ctx)
        ctx.rcBindBuffer(RC_ARRAY_BUFFER, 0)
        ctx.rcDrawArrays(RC_TRIANGLES, 0, 3)
        ok(ctx)
        assert len(ctx.pending_triangles()) == (0 if on else 1), profile
        assert ctx.rcGetIntegerv(RC_VERTEX_ARRAY_BUFFER_BINDING)[0] == (0 if on else b)
        ctx.rcBindBuffer(RC_ARRAY_BUFFER, b)
        ctx.rcVertexPointer(3, RC_FLOAT, 0, 0)
        ctx.rcBufferData(RC_ARRAY_BUFFER, TRI.nbytes, TRI, RC_STATIC_DRAW)
        ctx.rcDrawArrays(RC_TRIANGLES, 0, 3)
        ok(ctx)
        assert len(ctx.pending_triangles()) == (0 if on else 2)
        ctx.close()


def test_buffer_null_data():
    """rcBufferData(size 16, NULL): a zeroed 16-byte store (the spec), RC_INVALID_VALUE for
    the vendor with the store unchanged."""
    for profile, on in profiles("buffer_null_data"):
        ctx = state(profile)
        ctx.rcBindBuffer(RC_ARRAY_BUFFER, 1)
        ctx.rcBufferData(RC_ARRAY_BUFFER, 16, None, RC_STATIC_DRAW)
        assert ctx.rcGetError() == (RC_INVALID_VALUE if on else RC_NO_ERROR), profile
        assert ctx.rcGetBufferParameteriv(RC_ARRAY_BUFFER, RC_BUFFER_SIZE)[0] == (0 if on else 16)
        ctx.close()


def test_element_offset_zero():
    """With an element buffer bound, indices offset 0 draws in GL; the vendor reads it as
    NULL: RC_INVALID_OPERATION, nothing drawn. Offset 1 draws in both."""
    for profile, on in profiles("element_offset_zero"):
        ctx = state(profile)
        ctx.rcBindBuffer(RC_ELEMENT_ARRAY_BUFFER, 1)
        ctx.rcBufferData(RC_ELEMENT_ARRAY_BUFFER, 4, np.array([0, 1, 2, 0], np.uint8), RC_STATIC_DRAW)
        ctx.rcEnableClientState(RC_VERTEX_ARRAY)
        ctx.rcVertexPointer(3, RC_FLOAT, 0, TRI)
        ctx.rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, 0)
        assert ctx.rcGetError() == (RC_INVALID_OPERATION if on else RC_NO_ERROR), profile
        assert len(ctx.pending_triangles()) == (0 if on else 1)
        ctx.rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, 1)
        ok(ctx)
        assert len(ctx.pending_triangles()) == (1 if on else 2)
        ctx.close()


def test_array_sizes():
    """Vertex size 2 and texture-coordinate size 3 are GL's; the vendor takes 3 and 2 only."""
    for profile, on in profiles("array_sizes"):
        ctx = state(profile)
        ctx.rcVertexPointer(2, RC_FLOAT, 0, TRI)
        assert ctx.rcGetError() == (RC_INVALID_VALUE if on else RC_NO_ERROR), profile
        assert ctx.rcGetIntegerv(RC_VERTEX_ARRAY_SIZE)[0] == (4 if on else 2)   # 4: the initial size
        ctx.rcTexCoordPointer(3, RC_FLOAT, 0, TRI)
        assert ctx.rcGetError() == (RC_INVALID_VALUE if on else RC_NO_ERROR)
        ctx.rcVertexPointer(3, RC_FLOAT, 0, TRI)
        ctx.rcTexCoordPointer(2, RC_FLOAT, 0, TRI)
        ok(ctx)
        ctx.close()


def test_teximage_null():
    """rcTexImage2D with NULL pixels: GL checks the size (8 is RC_INVALID_VALUE) and gives a
    valid one a black image; the vendor returns silently after the format checks."""
    for profile, on in profiles("teximage_null"):
        ctx = state(profile)
        ctx.rcBindTexture(RC_TEXTURE_2D, 1)
        ctx.rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 8, 8, 0, RC_RGB, RC_UNSIGNED_BYTE, None)
        assert ctx.rcGetError() == (RC_NO_ERROR if on else RC_INVALID_VALUE), profile
        ctx.rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, None)
        ok(ctx)
        tex = ctx.textures.current
        assert tex.has_image == (not on)
        if not on:
            assert not tex.levels[0][..., :3].any()
        ctx.rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGBA, RC_UNSIGNED_BYTE, None)
        assert ctx.rcGetError() == RC_INVALID_OPERATION  # checked before the NULL in both
        ctx.close()


# materials ---------------------------------------------------------------------------------

def test_ambient_and_diffuse():
    """RC_AMBIENT_AND_DIFFUSE (1, 0, 0) on a material with ambient 0.2, diffuse 0.8 grey and
    transmittance 0.5: both registers get red in both profiles; the vendor's own diffuse
    stays grey (API.md 2), so rcGetMaterial(RC_DIFFUSE) and the shadow-transmit record
    (grey: t for every channel; red: t^(5 - 4 d) = 0.5, 0.5^5, 0.5^5) differ, and a material
    made from it copies the grey."""
    red = (1.0, 0.0, 0.0)
    for profile, on in profiles("ambient_and_diffuse"):
        ctx = state(profile)
        ctx.rcBindMaterial(1)
        ctx.rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, [0.2, 0.2, 0.2, 1])
        ctx.rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [0.8, 0.8, 0.8, 1])
        ctx.rcMaterialf(RC_FRONT_AND_BACK, RC_TRANSMITTANCE, 0.5)
        ctx.rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [*red, 1])
        ok(ctx)
        np.testing.assert_allclose(ctx.rcGetMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE)[:3],
                                   0.8 if on else red, rtol=1e-6, err_msg=profile)
        ctx.rcBindMaterial(2)           # a copy of material 1
        ctx.rcFinish()
        mats = ctx.last_frame.materials
        assert mats[1].diffuse == red and mats[1].ambient == red
        np.testing.assert_allclose(transmit_values(mats[1]), [0.5] * 3 if on else [0.5, 0.5 ** 5, 0.5 ** 5])
        np.testing.assert_allclose(mats[2].diffuse, 0.8 if on else red, rtol=1e-6)
        # the same ambient again: the vendor's short-circuit does not trigger, both update
        ctx.rcBindMaterial(1)
        ctx.rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [*red, 1])
        np.testing.assert_allclose(ctx.rcGetMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE)[:3], red)
        ctx.close()


# the frame ---------------------------------------------------------------------------------

def test_finish_skip():
    """Two rcFinish with nothing drawn between: GL renders both; the vendor the first only
    (m_bMustDoFinish is TRUE at creation), and again once triangles are drawn or after the
    framework's swap (API.md 0.4)."""
    for profile, on in profiles("finish_skip"):
        ctx = state(profile)
        ctx.rcFinish()
        first = ctx.last_frame
        ctx.rcTranslatef(1, 0, 0)
        ctx.rcFinish()
        assert (ctx.last_frame is first) == on, profile
        assert ctx.matrices.modelview[0, 3] == (1 if on else 0)  # a skip resets nothing
        draw(ctx, TRI)
        ctx.rcFinish()
        assert ctx.last_frame is not first and len(ctx.last_frame.dynamic) == 1
        second = ctx.last_frame
        ctx.frame.swapped()
        ctx.rcFinish()
        assert ctx.last_frame is not second
        ok(ctx)
        ctx.close()


def test_depth_bounce():
    """A new context's depth bounce: 10 (the spec), 0 for the vendor's uninitialised member
    (API.md 0.5); the framework calls rcDepthBounce(10) as the vendor's does, so its
    programs get 10 in both."""
    from rcapi import RCFramework

    class Probe(RCFramework):
        seen = None

        def on_draw(self):
            self.seen = self.context.options.depth_bounce
            return True

    for profile, on in profiles("depth_bounce"):
        ctx = state(profile)
        ctx.rcFinish()
        assert ctx.last_frame.options.ray_bounce == (0 if on else 10), profile
        ctx.close()
        probe = Probe(width=8, height=8)
        run = probe.run(frames=1, out_dir=None, device=f"inproc://?compat={profile}", keep_images=False)
        assert len(run.frames) == 1 and probe.seen == 10
    with Context(8, 8, device="inproc://?compat=vendor", error_checking=False) as ctx:
        ctx.rcFinish()
        assert ctx.driver.hal.read_block(OPTION)["ray_bounce"] == 0


# queries -------------------------------------------------------------------------------------

def _modelview(ctx) -> np.ndarray:
    """rcGetFloatv(RC_MODELVIEW_MATRIX) as a 4x4 in math orientation."""
    return ctx.rcGetFloatv(RC_MODELVIEW_MATRIX).reshape(4, 4).T


def test_matrix_query():
    """GL returns the current matrix; the vendor the stack slot at the current depth (API.md
    6): zeros at first and after a push, the pushed matrix after the pop that restored it."""
    t = np.eye(4)
    t[0, 3] = 3
    for profile, on in profiles("matrix_query"):
        ctx = state(profile)
        np.testing.assert_array_equal(_modelview(ctx), np.zeros((4, 4)) if on else np.eye(4), err_msg=profile)
        ctx.rcTranslatef(3, 0, 0)
        ctx.rcPushMatrix()
        ctx.rcScalef(2, 2, 2)
        np.testing.assert_array_equal(_modelview(ctx), np.zeros((4, 4)) if on else t @ np.diag([2, 2, 2, 1]))
        ctx.rcPopMatrix()
        np.testing.assert_array_equal(_modelview(ctx), t)
        ok(ctx)
        ctx.close()


def test_clear_value_query():
    """rcClearColor(0.25, 0.5, 0.75, 0.125): GL r, g, b, a; the vendor r, g, b in
    params[0..2], alpha in params[4], params[3] untouched (API.md 10.1)."""
    for profile, on in profiles("clear_value_query"):
        ctx = state(profile)
        ctx.rcClearColor(0.25, 0.5, 0.75, 0.125)
        got = ctx.rcGetFloatv(RC_COLOR_CLEAR_VALUE)
        want = [0.25, 0.5, 0.75, 0, 0.125] if on else [0.25, 0.5, 0.75, 0.125]
        np.testing.assert_array_equal(got, want, err_msg=profile)
        out = np.full(5, 9, np.int32)
        ctx.rcGetIntegerv(RC_COLOR_CLEAR_VALUE, out)
        np.testing.assert_array_equal(out, [63, 127, 191, 9, 31] if on else [63, 127, 191, 31, 9])
        ok(ctx)
        ctx.close()


def test_current_color_query():
    """rcColor4f(-0.5, 0.5, 1, 1): GL's float query returns it; the vendor's gives -1 for the
    negative component; the integer query clamps it to 0 in both."""
    for profile, on in profiles("current_color_query"):
        ctx = state(profile)
        ctx.rcColor4f(-0.5, 0.5, 1, 1)
        np.testing.assert_array_equal(ctx.rcGetFloatv(RC_CURRENT_COLOR), [-1 if on else -0.5, 0.5, 1, 1],
                                      err_msg=profile)
        assert ctx.rcGetFixedv(RC_CURRENT_COLOR)[0] == (-65536 if on else -32768)
        np.testing.assert_array_equal(ctx.rcGetIntegerv(RC_CURRENT_COLOR), [0, 127, 255, 255])
        ok(ctx)
        ctx.close()


def test_emission_query():
    """rcGetMaterialfv(RC_EMISSION): GL (0, 0, 0, 1); the vendor writes nothing."""
    for profile, on in profiles("emission_query"):
        ctx = state(profile)
        out = np.full(4, 7, np.float32)
        ctx.rcGetMaterialfv(RC_FRONT_AND_BACK, RC_EMISSION, out)
        np.testing.assert_array_equal(out, [7] * 4 if on else [0, 0, 0, 1], err_msg=profile)
        np.testing.assert_array_equal(ctx.rcGetMaterialxv(RC_FRONT_AND_BACK, RC_EMISSION),
                                      [0] * 4 if on else [0, 0, 0, 65536])
        ok(ctx)
        ctx.close()


@pytest.mark.parametrize("profile", ["gl", "vendor"])
def test_error_paths_are_the_same_in_both_profiles(profile):
    """The differences on error paths keep the project's behaviour (compat.SAME_IN_BOTH): a
    short parameter array, a bad draw mode, first < 0, a bad texel type, rcFinish inside the
    static scene, a degenerate rcuLookAt, negative attenuation: the error, no state change."""
    ctx = state(profile)
    ctx.rcLightfv(RC_LIGHT0, RC_POSITION, [1, 2, 3])
    assert ctx.rcGetError() == RC_INVALID_VALUE
    np.testing.assert_array_equal(ctx.rcGetLightfv(RC_LIGHT0, RC_POSITION), [0, 0, 1, 0])
    ctx.rcEnableClientState(RC_VERTEX_ARRAY)
    ctx.rcVertexPointer(3, RC_FLOAT, 0, TRI)
    ctx.rcDrawArrays(RC_POINTS, 0, 3)
    assert ctx.rcGetError() == RC_INVALID_ENUM
    ctx.rcDrawArrays(RC_TRIANGLES, -1, 3)
    assert ctx.rcGetError() == RC_INVALID_VALUE
    assert len(ctx.pending_triangles()) == 0
    ctx.rcBindTexture(RC_TEXTURE_2D, 1)
    ctx.rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, bytes(16 * 16 * 3))
    ctx.rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_FLOAT, bytes(16 * 16 * 12))
    assert ctx.rcGetError() == RC_INVALID_ENUM and ctx.textures.current.has_image
    ctx.rcStaticSceneBegin()
    ctx.rcFinish()
    assert ctx.rcGetError() == RC_INVALID_OPERATION and ctx.last_frame is None
    ctx.rcStaticSceneEnd()
    ctx.rcuLookAt(1, 1, 1, 1, 1, 1, 0, 1, 0)
    assert ctx.rcGetError() == RC_INVALID_VALUE
    ctx.rcLightf(RC_LIGHT0, RC_LINEAR_ATTENUATION, -1)
    assert ctx.rcGetError() == RC_INVALID_VALUE
    assert ctx.rcGetLightfv(RC_LIGHT0, RC_LINEAR_ATTENUATION)[0] == 0
    ctx.close()
