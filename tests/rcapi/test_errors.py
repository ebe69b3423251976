"""The error model (API.md 0.1): first error sticks, rcGetError clears, failing calls change
nothing, Python-level misuse is a TypeError; the unimplemented entry points."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi.unimplemented import UNIMPLEMENTED
from .rcapi_state import snapshot


def test_first_error_sticks_until_read(ctx):
    assert rcGetError() == RC_NO_ERROR
    rcMatrixMode(0x1234)          # INVALID_ENUM
    rcViewport(0, 0, -1, 5)       # INVALID_VALUE
    rcPopMatrix()                 # STACK_UNDERFLOW
    assert rcGetError() == RC_INVALID_ENUM
    assert rcGetError() == RC_NO_ERROR


def test_failing_calls_change_no_state(ctx):
    rcTranslatef(1, 2, 3)
    before = snapshot(ctx)
    rcMatrixMode(0x1234)
    rcViewport(0, 0, 4000, 10)
    rcMaterialf(RC_FRONT, RC_SHININESS, 3.0)
    rcLightfv(RC_LIGHT0, RC_POSITION, [1, 2, 3])  # short position: INVALID_VALUE
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 17, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, bytes(17 * 16 * 3))
    rcVertexPointer(3, RC_UNSIGNED_INT, 0, np.zeros(9, np.float32))
    assert snapshot(ctx) == before
    assert rcGetError() == RC_INVALID_ENUM


def test_python_misuse_is_a_type_error(ctx):
    with pytest.raises(TypeError, match="integer"):
        rcMatrixMode("RC_MODELVIEW")
    with pytest.raises(TypeError, match="number"):
        rcTranslatef("1", 0, 0)
    with pytest.raises(TypeError, match="buffer"):
        rcVertexPointer(3, RC_FLOAT, 0, [0.0, 1.0, 2.0])
    with pytest.raises(TypeError):
        rcLoadMatrixf("identity")
    assert rcGetError() == RC_NO_ERROR


@pytest.mark.parametrize("name", UNIMPLEMENTED)
def test_unimplemented_functions_answer_invalid_operation(ctx, name):
    import rcapi
    getattr(rcapi, name)(1, 2, 3)
    assert rcGetError() == RC_INVALID_OPERATION


def test_inert_and_extension_calls(ctx):
    rcClear(RC_COLOR_BUFFER_BIT)
    assert rcGetError() == RC_NO_ERROR
    rcTexSubImage2D(RC_TEXTURE_2D, 0, 0, 0, 16, 16, RC_RGB, RC_UNSIGNED_BYTE, bytes(768))
    assert rcGetError() == RC_INVALID_OPERATION
    px = rcReadPixels(0, 0, 4, 2, RC_RGBA, RC_UNSIGNED_BYTE)
    assert px.shape == (2, 4, 4) and rcGetError() == RC_NO_ERROR
    assert rcReadPixels(0, 0, 4, 2, RC_LUMINANCE, RC_UNSIGNED_BYTE) is None
    assert rcGetError() == RC_INVALID_ENUM
    rcReadPixels(0, 0, -1, 2, RC_RGB, RC_UNSIGNED_BYTE)
    assert rcGetError() == RC_INVALID_VALUE


def test_strings(ctx):
    assert rcGetString(RC_VENDOR) == "Siliconarts Inc."
    assert rcGetString(RC_RENDERER) == "RayCore"
    assert rcGetString(RC_VERSION) == "RayCore API 1.0"
    assert rcGetString(RC_EXTENSIONS) == "RC_SIMX_precision"  # docs/precision.md
    assert rcGetString(0x1234) is None
    assert rcGetError() == RC_INVALID_ENUM


def test_context_methods_and_current(ctx):
    from rcapi import Context, current_context
    assert current_context() is ctx
    with Context(16, 16, render=False) as other:
        assert current_context() is other
        other.rcViewport(0, 0, 8, 8)
        assert list(rcGetIntegerv(RC_VIEWPORT)) == [0, 0, 8, 8]
    assert current_context() is ctx
    assert list(ctx.rcGetIntegerv(RC_VIEWPORT)) == [0, 0, 64, 48]
    with pytest.raises(ValueError):
        Context(0, 10, render=False)
