"""rcGet*v (API.md 10): every listed pname in the four getters, and their conversions."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import queries as Q
from .rcapi_state import no_error

ALL = sorted(set(Q.CONSTANT_INTS) | Q.BOOL_CAPS | Q.ZERO_PNAMES | set(Q.MATRIX_PNAMES)
             | set(Q.DEPTH_PNAMES) | set(Q.ARRAY_PNAMES)
             | {RC_ARRAY_BUFFER_BINDING, RC_ELEMENT_ARRAY_BUFFER_BINDING, RC_COLOR_CLEAR_VALUE,
                RC_CURRENT_COLOR, RC_CURRENT_AMBIENT, RC_CURRENT_DIFFUSE, RC_CURRENT_SPECULAR,
                RC_CURRENT_NORMAL, RC_MATERIAL_BINDING, RC_TEXTURE_BINDING_2D, RC_MATRIX_MODE,
                RC_VIEWPORT})


@pytest.mark.parametrize("pname", ALL)
def test_every_pname_in_every_getter(ctx, pname):
    f = rcGetFloatv(pname)
    i = rcGetIntegerv(pname)
    x = rcGetFixedv(pname)
    no_error(ctx)
    assert f.dtype == np.float32 and i.dtype == np.int32 and x.dtype == np.int32
    assert len(f) == len(i) == len(x) >= 1
    b = rcGetBooleanv(pname)
    if pname in Q.NOT_BOOLEAN:
        assert b is None and rcGetError() == RC_INVALID_ENUM
    else:
        assert b.dtype == np.uint8 and np.array_equal(b, (f != 0).astype(np.uint8))


def test_conversions(ctx):
    rcClearColor(0.5, -0.25, 1.5, 0.75)
    assert rcGetIntegerv(RC_COLOR_CLEAR_VALUE).tolist() == [127, 0, 382, 191]
    assert rcGetFixedv(RC_COLOR_CLEAR_VALUE).tolist() == [32768, -16384, 98304, 49152]
    assert rcGetFixedv(RC_MAX_LIGHTS).tolist() == [8]           # integers are not scaled
    assert rcGetFixedv(RC_MATRIX_MODE).tolist() == [RC_MODELVIEW]
    assert rcGetFloatv(RC_CURRENT_NORMAL).tolist() == [0, 0, 1]
    assert rcGetIntegerv(RC_ACTIVE_TEXTURE)[0] == RC_TEXTURE0
    assert rcGetIntegerv(RC_CULL_FACE_MODE)[0] == RC_BACK
    assert rcGetIntegerv(RC_MULTISAMPLE)[0] == 1 and rcIsEnabled(RC_MULTISAMPLE) == 0
    out = np.zeros(16, np.float32)
    assert rcGetFloatv(RC_MODELVIEW_MATRIX, out) is out and out[0] == 1
    lst = [0] * 4
    rcGetIntegerv(RC_VIEWPORT, lst)
    assert lst == [0, 0, 64, 48]
    no_error(ctx)


def test_unknown_pnames(ctx):
    for q in (rcGetFloatv, rcGetIntegerv, rcGetFixedv, rcGetBooleanv):
        assert q(RC_CURRENT_PALETTE_MATRIX_OES) is None
        assert rcGetError() == RC_INVALID_ENUM
        assert q(0x1234) is None
        assert rcGetError() == RC_INVALID_ENUM
    with pytest.raises(TypeError):
        rcGetFloatv("RC_VIEWPORT")
