"""Matrix stacks (API.md 6): modes, load / mult, transforms, push / pop, fixed variants,
the palette mode, queries and the reset after a frame."""
import math

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from .rcapi_state import no_error, snapshot

FIX = 65536


def mv():
    return rcGetFloatv(RC_MODELVIEW_MATRIX).reshape(4, 4).T.astype(np.float64)


def gl_rot(angle, x, y, z):
    a = np.array([x, y, z], float)
    a /= np.linalg.norm(a)
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    r = np.eye(4)
    r[:3, :3] = c * np.eye(3) + s * k + (1 - c) * np.outer(a, a)
    return r


def test_initial_state(ctx):
    assert rcGetIntegerv(RC_MATRIX_MODE)[0] == RC_MODELVIEW
    for q in (RC_MODELVIEW_MATRIX, RC_PROJECTION_MATRIX, RC_TEXTURE_MATRIX):
        np.testing.assert_array_equal(rcGetFloatv(q), np.eye(4).ravel())
    for q in (RC_MODELVIEW_STACK_DEPTH, RC_PROJECTION_STACK_DEPTH, RC_TEXTURE_STACK_DEPTH):
        assert rcGetIntegerv(q)[0] == 1
    for q in (RC_MAX_MODELVIEW_STACK_DEPTH, RC_MAX_PROJECTION_STACK_DEPTH, RC_MAX_TEXTURE_STACK_DEPTH):
        assert rcGetIntegerv(q)[0] == 32


def test_transforms_post_multiply_as_gl(ctx):
    rcTranslatef(1, 2, 3)
    rcRotatef(30, 0, 0, 2)
    rcScalef(2, 3, 4)
    t = np.eye(4)
    t[:3, 3] = (1, 2, 3)
    expect = t @ gl_rot(30, 0, 0, 1) @ np.diag([2, 3, 4, 1])
    np.testing.assert_allclose(mv(), expect, atol=1e-6)
    no_error(ctx)


def test_load_and_mult_are_column_major(ctx):
    m = np.arange(16, dtype=np.float64).reshape(4, 4) + np.eye(4) * 5
    rcLoadMatrixf(m.T.ravel())            # GL order
    np.testing.assert_allclose(mv(), m)
    n = np.diag([1.0, 2.0, 3.0, 1.0])
    n[0, 3] = 7
    rcMultMatrixf(list(n.T.ravel()))
    np.testing.assert_allclose(mv(), m @ n)
    rcLoadIdentity()
    np.testing.assert_allclose(mv(), np.eye(4))
    rcLoadMatrixf(np.eye(4, dtype=np.float32).tobytes())  # raw C bytes work too
    np.testing.assert_allclose(mv(), np.eye(4))
    rcLoadMatrixf([1.0] * 15)
    assert rcGetError() == RC_INVALID_VALUE


def test_fixed_variants_are_signed_16_16(ctx):
    rcTranslatex(-FIX, 2 * FIX, FIX // 2)
    np.testing.assert_allclose(mv()[:3, 3], [-1, 2, 0.5])
    rcLoadIdentity()
    rcRotatex(90 * FIX, 0, 0, FIX)
    np.testing.assert_allclose(mv(), gl_rot(90, 0, 0, 1), atol=1e-6)
    rcLoadIdentity()
    rcScalex(-2 * FIX, FIX, FIX)
    assert mv()[0, 0] == -2
    m = (np.eye(4) * -FIX).astype(np.int32)
    rcLoadMatrixx(m.ravel())
    np.testing.assert_allclose(mv(), -np.eye(4))
    rcMultMatrixx(list((np.eye(4) * 2 * FIX).astype(int).ravel()))
    np.testing.assert_allclose(mv(), -2 * np.eye(4))
    with pytest.raises(TypeError):
        rcLoadMatrixx(np.eye(4).ravel())  # floats where fixed integers go
    assert rcGetFixedv(RC_MODELVIEW_MATRIX)[0] == -2 * FIX
    no_error(ctx)


def test_rotation_about_a_null_axis_is_a_no_op(ctx):
    rcRotatef(45, 0, 0, 0)
    rcRotatef(45, 0, 0, 1e-5)
    np.testing.assert_array_equal(mv(), np.eye(4))
    no_error(ctx)


def test_push_pop_depths_and_errors(ctx):
    rcPopMatrix()
    assert rcGetError() == RC_STACK_UNDERFLOW
    rcTranslatef(1, 0, 0)
    for _ in range(31):
        rcPushMatrix()
    assert rcGetIntegerv(RC_MODELVIEW_STACK_DEPTH)[0] == 32
    before = snapshot(ctx)
    rcPushMatrix()
    assert rcGetError() == RC_STACK_OVERFLOW
    assert snapshot(ctx) == before
    rcTranslatef(5, 0, 0)
    rcPopMatrix()
    np.testing.assert_allclose(mv()[0, 3], 1)  # the current matrix is returned, also after a push
    for _ in range(30):
        rcPopMatrix()
    assert rcGetIntegerv(RC_MODELVIEW_STACK_DEPTH)[0] == 1
    no_error(ctx)


def test_stacks_are_per_mode(ctx):
    rcMatrixMode(RC_PROJECTION)
    rcPushMatrix()
    rcScalef(2, 2, 2)
    rcMatrixMode(RC_TEXTURE)
    rcTranslatef(0.5, 0, 0)
    assert rcGetIntegerv(RC_PROJECTION_STACK_DEPTH)[0] == 2
    assert rcGetIntegerv(RC_MODELVIEW_STACK_DEPTH)[0] == 1
    assert rcGetFloatv(RC_PROJECTION_MATRIX)[0] == 2
    assert rcGetFloatv(RC_TEXTURE_MATRIX)[12] == 0.5
    np.testing.assert_array_equal(rcGetFloatv(RC_MODELVIEW_MATRIX), np.eye(4).ravel())
    rcMatrixMode(0x1703)
    assert rcGetError() == RC_INVALID_ENUM


def test_palette_mode(ctx):
    rcMatrixMode(RC_MATRIX_PALETTE_OES)
    assert rcGetError() == RC_INVALID_OPERATION
    rcCurrentPaletteMatrixOES(1)
    assert rcGetError() == RC_INVALID_OPERATION
    rcEnable(RC_MATRIX_PALETTE_OES)
    rcMatrixMode(RC_MATRIX_PALETTE_OES)
    rcCurrentPaletteMatrixOES(3)
    rcLoadMatrixf(np.diag([2.0, 2, 2, 1]).ravel())
    rcTranslatef(9, 9, 9)     # ignored in palette mode
    rcPushMatrix()            # no-op
    rcPopMatrix()             # no-op, no underflow
    assert np.allclose(ctx.matrices.palette[3], np.diag([2.0, 2, 2, 1]))
    rcCurrentPaletteMatrixOES(128)
    assert rcGetError() == RC_INVALID_VALUE
    rcMatrixMode(RC_MODELVIEW)
    rcTranslatef(1, 0, 0)
    rcMatrixMode(RC_MATRIX_PALETTE_OES)
    rcLoadPaletteFromModelViewMatrixOES()
    assert ctx.matrices.palette[3][0, 3] == 1
    rcDisable(RC_MATRIX_PALETTE_OES)
    rcLoadIdentity()
    assert rcGetError() == RC_INVALID_OPERATION
    no_error(ctx)


def test_modelview_and_texture_reset_after_frame_and_static_end(ctx):
    rcMatrixMode(RC_PROJECTION)
    rcScalef(3, 3, 3)
    rcMatrixMode(RC_TEXTURE)
    rcScalef(2, 2, 2)
    rcMatrixMode(RC_MODELVIEW)
    rcTranslatef(1, 1, 1)
    rcFinish()
    np.testing.assert_array_equal(rcGetFloatv(RC_MODELVIEW_MATRIX), np.eye(4).ravel())
    np.testing.assert_array_equal(rcGetFloatv(RC_TEXTURE_MATRIX), np.eye(4).ravel())
    assert rcGetFloatv(RC_PROJECTION_MATRIX)[0] == 3
    rcTranslatef(1, 1, 1)
    rcStaticSceneBegin()
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, np.eye(3, dtype=np.float32))
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    rcStaticSceneEnd()
    np.testing.assert_array_equal(rcGetFloatv(RC_MODELVIEW_MATRIX), np.eye(4).ravel())
    no_error(ctx)


def test_integer_query_rounds(ctx):
    rcTranslatef(2.5, -2.5, 0.4)
    v = rcGetIntegerv(RC_MODELVIEW_MATRIX)
    assert list(v[12:15]) == [3, -2, 0]
