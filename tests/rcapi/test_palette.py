"""The OES matrix palette (API.md 9): pointer checks and skinning blended on the host."""
import numpy as np

from rcapi import *  # noqa: F401,F403
from .rcapi_state import no_error

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


def test_pointer_checks(ctx):
    rcMatrixIndexPointerOES(2, RC_UNSIGNED_BYTE, 0, bytes(6))
    assert rcGetError() == RC_INVALID_OPERATION
    rcEnable(RC_MATRIX_PALETTE_OES)
    rcMatrixIndexPointerOES(2, RC_SHORT, 0, bytes(6))
    assert rcGetError() == RC_INVALID_ENUM
    rcMatrixIndexPointerOES(0, RC_UNSIGNED_BYTE, 0, bytes(6))
    assert rcGetError() == RC_INVALID_VALUE
    rcWeightPointerOES(129, RC_FLOAT, 0, bytes(6))
    assert rcGetError() == RC_INVALID_VALUE
    rcWeightPointerOES(2, RC_UNSIGNED_BYTE, 0, bytes(6))
    assert rcGetError() == RC_INVALID_ENUM
    rcWeightPointerOES(2, RC_FIXED, -1, bytes(6))
    assert rcGetError() == RC_INVALID_VALUE
    rcMatrixIndexPointerOES(2, RC_UNSIGNED_INT, 0, bytes(24))
    assert rcGetIntegerv(RC_MATRIX_INDEX_ARRAY_SIZE_OES)[0] == 2
    assert rcGetIntegerv(RC_MATRIX_INDEX_ARRAY_TYPE_OES)[0] == RC_UNSIGNED_INT
    no_error(ctx)


def test_skinning_blends_palette_matrices(ctx):
    rcEnable(RC_MATRIX_PALETTE_OES)
    rcMatrixMode(RC_MATRIX_PALETTE_OES)
    rcCurrentPaletteMatrixOES(0)
    rcLoadIdentity()
    rcCurrentPaletteMatrixOES(1)
    rcLoadMatrixf([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 10, 1])   # translate z by 10
    rcCurrentPaletteMatrixOES(2)
    rcLoadMatrixf(np.diag([2.0, 2, 2, 1]).ravel())
    rcMatrixMode(RC_MODELVIEW)
    rcTranslatef(100, 0, 0)            # not applied to skinned vertices (GL semantics)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcEnableClientState(RC_MATRIX_INDEX_ARRAY_OES)
    rcEnableClientState(RC_WEIGHT_ARRAY_OES)
    rcEnableClientState(RC_NORMAL_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    rcNormalPointer(RC_FLOAT, 0, np.array([0, 0, 1] * 3, np.float32))
    rcMatrixIndexPointerOES(2, RC_UNSIGNED_BYTE, 0, bytes([0, 1, 1, 1, 2, 200]))
    rcWeightPointerOES(2, RC_FIXED, 0, np.array([32768, 32768, 65536, 0, 65536, 65536], np.int32))
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    t = ctx.pending_triangles()
    np.testing.assert_allclose(t.vertices[0], [[0, 0, 5], [1, 0, 10], [0, 2, 0]])
    np.testing.assert_allclose(t.normals[0], [[0, 0, 1], [0, 0, 1], [0, 0, 0.5]])
    no_error(ctx)
