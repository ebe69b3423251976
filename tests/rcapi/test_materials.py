"""Materials (API.md 2, 11): names, copies of the current material, parameters, getters,
rcColor4*, and what the driver receives."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from .rcapi_state import no_error, snapshot


def get(pname, face=RC_FRONT_AND_BACK):
    return rcGetMaterialfv(face, pname).astype(np.float64)


def test_default_material_zero(ctx):
    assert rcIsMaterial(0) and rcGetIntegerv(RC_MATERIAL_BINDING)[0] == 0
    np.testing.assert_allclose(get(RC_AMBIENT), [1, 1, 1, 1])
    np.testing.assert_allclose(get(RC_DIFFUSE), [1, 1, 1, 1])
    np.testing.assert_allclose(get(RC_SPECULAR), [0, 0, 0, 1])
    assert get(RC_REFRACTION_INDEX)[0] == 1 and get(RC_SHININESS)[0] == 0
    np.testing.assert_allclose(rcGetFloatv(RC_CURRENT_COLOR), [1, 1, 1, 1])


def test_new_names_copy_the_current_material(ctx):
    rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [0.5, 0.25, 0.125, 1])
    rcMaterialf(RC_FRONT_AND_BACK, RC_REFLECTION, 0.7)
    names = rcGenMaterials(2)
    assert names == [1, 2]
    rcBindMaterial(2)
    np.testing.assert_allclose(get(RC_DIFFUSE)[:3], [0.5, 0.25, 0.125])
    assert get(RC_REFLECTION)[0] == pytest.approx(0.7)
    rcMaterialf(RC_FRONT_AND_BACK, RC_REFLECTION, 0.1)
    rcBindMaterial(40)                     # unknown name: created as a copy of material 2
    assert get(RC_REFLECTION)[0] == pytest.approx(0.1)
    assert rcGenMaterials(1) == [3]
    rcDeleteMaterials(2, [40, 0])
    assert not rcIsMaterial(40) and rcIsMaterial(0)
    assert rcGetIntegerv(RC_MATERIAL_BINDING)[0] == 0      # the current one was deleted
    no_error(ctx)


def test_material_limits(ctx):
    before = snapshot(ctx)
    rcBindMaterial(512)
    assert rcGetError() == RC_OUT_OF_MEMORY
    rcGenMaterials(-1)
    assert rcGetError() == RC_INVALID_VALUE
    assert snapshot(ctx) == before
    rcBindMaterial(511)
    assert len(rcGenMaterials(510)) == 510                 # 1..510: all 512 names used
    before = snapshot(ctx)
    assert rcGenMaterials(1) == []
    assert rcGetError() == RC_OUT_OF_MEMORY
    assert snapshot(ctx) == before


def test_parameter_errors(ctx):
    before = snapshot(ctx)
    rcMaterialf(RC_FRONT, RC_SHININESS, 1)
    assert rcGetError() == RC_INVALID_ENUM
    rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, -1)
    assert rcGetError() == RC_INVALID_VALUE
    rcMaterialf(RC_FRONT_AND_BACK, RC_SPECULAR_LEVEL, -0.5)
    assert rcGetError() == RC_INVALID_VALUE
    rcMaterialf(RC_FRONT_AND_BACK, RC_DIFFUSE, 1)
    assert rcGetError() == RC_INVALID_ENUM
    rcMaterialf(RC_FRONT_AND_BACK, RC_TEXTURE_ALPHA, 1)
    assert rcGetError() == RC_INVALID_ENUM
    rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [1, 0])
    assert rcGetError() == RC_INVALID_VALUE
    rcMaterialfv(RC_BACK, RC_DIFFUSE, [1, 0, 0, 1])
    assert rcGetError() == RC_INVALID_ENUM
    assert snapshot(ctx) == before
    rcGetMaterialfv(RC_FRONT, 0x1234)
    assert rcGetError() == RC_INVALID_ENUM
    rcGetMaterialfv(0x1234, RC_DIFFUSE)
    assert rcGetError() == RC_INVALID_ENUM


def test_every_parameter(ctx):
    rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [0.1, 0.2, 0.3, 0.0])
    rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, [0.4, 0.5, 0.6, 0.0])
    rcMaterialfv(RC_FRONT_AND_BACK, RC_EMISSION, [1, 1, 1, 1])   # accepted, ignored
    rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, 20)
    rcMaterialx(RC_FRONT_AND_BACK, RC_SPECULAR_LEVEL, 3 * 65536)
    rcMaterialfv(RC_FRONT_AND_BACK, RC_TRANSMITTANCE, [0.25])
    rcMaterialxv(RC_FRONT_AND_BACK, RC_REFRACTION_INDEX, [98304])
    rcMaterialf(RC_FRONT_AND_BACK, RC_REFLECTION, 0.5)
    for face in (RC_FRONT, RC_BACK, RC_FRONT_AND_BACK):
        np.testing.assert_allclose(get(RC_AMBIENT, face), [0.1, 0.2, 0.3, 1], rtol=1e-6)
        np.testing.assert_allclose(get(RC_DIFFUSE, face), [0.1, 0.2, 0.3, 1], rtol=1e-6)
    assert rcGetMaterialxv(RC_FRONT, RC_REFRACTION_INDEX)[0] == 98304
    rcFinish()
    m = ctx.last_frame.materials[0]
    assert m.diffuse == pytest.approx((0.1, 0.2, 0.3)) and m.specular == pytest.approx((0.4, 0.5, 0.6))
    assert (m.shininess, m.specular_level, m.transmittance, m.refraction_index, m.reflectance) == \
        pytest.approx((20, 3, 0.25, 1.5, 0.5))
    np.testing.assert_allclose(rcGetFloatv(RC_CURRENT_SPECULAR), [0.4, 0.5, 0.6, 1], rtol=1e-6)
    no_error(ctx)


@pytest.mark.parametrize("call,args,expect", [
    ("rcColor4f", (0.5, 0.25, -1.0, 1.0), (0.5, 0.25, -1.0)),
    ("rcColor4x", (32768, -65536, 131072, 0), (0.5, -1.0, 2.0)),
    ("rcColor4ub", (255, 0, 51, 255), (1.0, 0.0, 0.2)),
])
def test_color_sets_ambient_diffuse_and_zeroes_specular(ctx, call, args, expect):
    rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, [1, 1, 1, 1])
    import rcapi
    getattr(rcapi, call)(*args)
    np.testing.assert_allclose(get(RC_AMBIENT)[:3], expect, rtol=1e-6)
    np.testing.assert_allclose(get(RC_DIFFUSE)[:3], expect, rtol=1e-6)
    np.testing.assert_allclose(get(RC_SPECULAR)[:3], 0)
    c = rcGetIntegerv(RC_CURRENT_COLOR)
    assert list(c[:3]) == [max(0, int(255 * e)) for e in expect]
    no_error(ctx)
