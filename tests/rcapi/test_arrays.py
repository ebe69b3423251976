"""Client arrays (API.md 4): pointer checks, every type, strides, interleaving, the reading
of buffers as the type says, bounds, and reading at draw time."""
import array

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from .rcapi_state import no_error, snapshot

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


def draw3(mode=RC_TRIANGLES, count=3):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcDrawArrays(mode, 0, count)
    return current_context().pending_triangles()


from rcapi import current_context  # noqa: E402


def test_pointer_checks(ctx):
    p = TRI.ravel()
    before = snapshot(ctx)
    rcVertexPointer(3, RC_UNSIGNED_BYTE, 0, p)
    assert rcGetError() == RC_INVALID_ENUM
    rcVertexPointer(5, RC_FLOAT, 0, p)
    assert rcGetError() == RC_INVALID_VALUE
    rcVertexPointer(3, RC_FLOAT, -4, p)
    assert rcGetError() == RC_INVALID_VALUE
    rcTexCoordPointer(1, RC_FLOAT, 0, p)
    assert rcGetError() == RC_INVALID_VALUE
    rcColorPointer(3, RC_FLOAT, 0, p)
    assert rcGetError() == RC_INVALID_VALUE
    rcNormalPointer(RC_UNSIGNED_SHORT, 0, p)
    assert rcGetError() == RC_INVALID_ENUM
    rcWeightPointerOES(1, RC_FLOAT, 0, p)
    assert rcGetError() == RC_INVALID_OPERATION
    rcEnableClientState(RC_FOG)
    assert rcGetError() == RC_INVALID_ENUM
    assert snapshot(ctx) == before
    with pytest.raises(TypeError):
        rcVertexPointer(3, RC_FLOAT, 0, 1234)
    with pytest.raises(TypeError):
        rcVertexPointer(3, RC_FLOAT, 0, np.zeros((3, 4), np.float32)[:, :3])  # not contiguous


@pytest.mark.parametrize("type_,dtype,scale", [(RC_FLOAT, "<f4", 1.0), (RC_FIXED, "<i4", 65536.0),
                                              (RC_SHORT, "<i2", 1.0), (RC_BYTE, "i1", 1.0)])
def test_vertex_types(ctx, type_, dtype, scale):
    v = np.array([[-1, 2, -3], [4, -5, 6], [-7, 8, 9]], float)
    rcVertexPointer(3, type_, 0, (v * scale).astype(dtype))
    t = draw3()
    np.testing.assert_allclose(t.vertices[0], v)   # RC_BYTE and fixed are signed
    no_error(ctx)


def test_sizes_2_and_4(ctx):
    rcVertexPointer(2, RC_FLOAT, 0, np.array([0, 0, 1, 0, 0, 1], np.float32))
    np.testing.assert_allclose(draw3().vertices[0], TRI)
    ctx.frame.dynamic = []
    rcVertexPointer(4, RC_FLOAT, 0, np.array([0, 0, 0, 2, 2, 0, 0, 2, 0, 2, 0, 2], np.float32))
    np.testing.assert_allclose(draw3().vertices[0], TRI)


def test_buffer_bytes_are_read_as_the_type_says(ctx):
    """An interleaved uint8 buffer passed with RC_SHORT is read as int16 values."""
    rec = np.zeros(3, dtype=[("pos", "<i2", 3), ("pad", "u1", 2), ("uv", "<f4", 2)])
    rec["pos"] = [[1, 2, 3], [-4, 5, 6], [7, -8, 9]]
    rec["uv"] = [[0.5, 0.25], [1, 0], [0, 1]]
    raw = np.frombuffer(rec.tobytes(), np.uint8)
    assert rec.itemsize == 16
    rcVertexPointer(3, RC_SHORT, 16, raw)
    rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
    rcTexCoordPointer(2, RC_FLOAT, 16, raw[8:])
    t = draw3()
    np.testing.assert_allclose(t.vertices[0], rec["pos"])
    np.testing.assert_allclose(t.uvs[0], rec["uv"])
    no_error(ctx)


@pytest.mark.parametrize("make", [bytes, bytearray, memoryview,
                                  lambda b: array.array("f", np.frombuffer(b, "<f4").tolist())])
def test_every_python_buffer(ctx, make):
    rcVertexPointer(3, RC_FLOAT, 0, make(TRI.tobytes()))
    np.testing.assert_allclose(draw3().vertices[0], TRI)


def test_too_short_array_is_invalid_value(ctx):
    rcVertexPointer(3, RC_FLOAT, 16, TRI.ravel())       # stride 16: the third vertex ends at 44 > 36
    before = snapshot(ctx)
    rcEnableClientState(RC_VERTEX_ARRAY)
    before = snapshot(ctx)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    assert rcGetError() == RC_INVALID_VALUE
    assert snapshot(ctx) == before
    rcVertexPointer(3, RC_FLOAT, 12, TRI.ravel())
    rcDrawArrays(RC_TRIANGLES, 1, 3)
    assert rcGetError() == RC_INVALID_VALUE
    rcDrawArrays(RC_TRIANGLES, -1, 3)
    assert rcGetError() == RC_INVALID_VALUE
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, bytes([0, 1, 3]))
    assert rcGetError() == RC_INVALID_VALUE
    assert len(ctx.pending_triangles()) == 0


def test_arrays_are_read_at_draw_time(ctx):
    v = TRI.copy()
    rcVertexPointer(3, RC_FLOAT, 0, v)
    v[0] = (5, 5, 5)
    np.testing.assert_allclose(draw3().vertices[0, 0], (5, 5, 5))


def test_normals_honour_their_type_and_the_inverse_transpose(ctx):
    rcEnableClientState(RC_NORMAL_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    rcNormalPointer(RC_BYTE, 0, np.array([0, 0, 127] * 3, np.int8))
    rcScalef(1, 1, 2)
    t = draw3()
    np.testing.assert_allclose(t.normals[0, 0], (1 / 255, 1 / 255, 0.5), rtol=1e-6)
    ctx.frame.dynamic = []
    rcLoadIdentity()
    rcNormalPointer(RC_FIXED, 0, np.array([0, -65536, 0] * 3, np.int32))
    np.testing.assert_allclose(draw3().normals[0, 1], (0, -1, 0))
    ctx.frame.dynamic = []
    rcNormalPointer(RC_SHORT, 0, np.array([32767, 0, 0] * 3, np.int16))
    np.testing.assert_allclose(draw3().normals[0, 2], (1, 1 / 65535, 1 / 65535), rtol=1e-6)


def test_flat_normals_without_a_normal_array(ctx):
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    np.testing.assert_allclose(draw3().normals[0], [[0, 0, 1]] * 3)   # not negated in y


def test_null_pointer_of_an_enabled_array_draws_nothing(ctx):
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    rcEnableClientState(RC_COLOR_ARRAY)
    assert len(draw3()) == 0
    rcDisableClientState(RC_COLOR_ARRAY)
    rcDisableClientState(RC_VERTEX_ARRAY)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    assert len(ctx.pending_triangles()) == 0
    no_error(ctx)


def test_texture_coordinates_types_and_texture_matrix(ctx):
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
    rcTexCoordPointer(2, RC_FIXED, 0, np.array([0, 0, 65536, 0, 0, 32768], np.int32))
    rcMatrixMode(RC_TEXTURE)
    rcRotatef(90, 0, 0, 1)
    rcTranslatef(0.5, 0, 0)
    rcMatrixMode(RC_MODELVIEW)
    t = draw3()
    # (s, t) -> R90 (s + 0.5, t): (x, y) -> (-y, x)
    np.testing.assert_allclose(t.uvs[0], [[0, 0.5], [0, 1.5], [-0.5, 0.5]], atol=1e-12)
    ctx.frame.dynamic = []
    rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
    rcTexCoordPointer(2, RC_SHORT, 0, np.array([1, 2] * 3, np.int16))
    rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
    rcMatrixMode(RC_TEXTURE)
    rcLoadIdentity()
    np.testing.assert_allclose(draw3().uvs[0], [[1, 2]] * 3)


def test_color_array_is_checked_and_unused(ctx):
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    rcEnableClientState(RC_COLOR_ARRAY)
    rcColorPointer(4, RC_UNSIGNED_BYTE, 0, bytes(12))
    assert len(draw3()) == 1
    assert rcGetIntegerv(RC_COLOR_ARRAY_SIZE)[0] == 4
    rcColorPointer(4, RC_UNSIGNED_BYTE, 0, bytes(11))
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    assert rcGetError() == RC_INVALID_VALUE


def test_array_queries(ctx):
    p = TRI.ravel()
    rcVertexPointer(3, RC_SHORT, 0, p)
    assert rcGetIntegerv(RC_VERTEX_ARRAY_SIZE)[0] == 3
    assert rcGetIntegerv(RC_VERTEX_ARRAY_TYPE)[0] == RC_SHORT
    assert rcGetIntegerv(RC_VERTEX_ARRAY_STRIDE)[0] == 6        # the effective stride
    assert rcGetPointerv(RC_VERTEX_ARRAY_POINTER) is p
    assert rcGetPointerv(RC_NORMAL_ARRAY_POINTER) is None
    assert rcGetPointerv(RC_POINT_SIZE_ARRAY_POINTER_OES) is None
    assert not rcIsEnabled(RC_VERTEX_ARRAY)
    rcEnableClientState(RC_VERTEX_ARRAY)
    assert rcIsEnabled(RC_VERTEX_ARRAY) and rcGetBooleanv(RC_VERTEX_ARRAY)[0] == 1
    rcEnableClientState(RC_POINT_SIZE_ARRAY_OES)
    assert rcIsEnabled(RC_POINT_SIZE_ARRAY_OES) == 0
    rcGetPointerv(RC_VERTEX_ARRAY_SIZE)
    assert rcGetError() == RC_INVALID_ENUM
