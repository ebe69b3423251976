"""Lights (API.md 7): parameters, errors, the modelview at the call, the type rule and what
the driver receives."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcddk.scene import DIRECTIONAL, POINT, SPOT
from .rcapi_state import no_error, snapshot


def lights(ctx):
    rcFinish()
    return ctx.last_frame.lights


def test_defaults(ctx):
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT3, RC_AMBIENT)[:3], 1)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT3, RC_DIFFUSE)[:3], 0.1, rtol=1e-6)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT3, RC_SPECULAR)[:3], 0)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT3, RC_POSITION), [0, 0, 1, 0])
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT3, RC_SPOT_DIRECTION), [0, 0, 0])
    assert rcGetLightfv(RC_LIGHT3, RC_SPOT_CUTOFF)[0] == 180
    assert rcGetLightfv(RC_LIGHT3, RC_SPOT_INNER_CONE)[0] == 0
    assert rcGetLightfv(RC_LIGHT3, RC_CONSTANT_ATTENUATION)[0] == 1
    assert rcGetIntegerv(RC_MAX_LIGHTS)[0] == 8
    assert lights(ctx) == []                 # lighting off: the driver's default light
    rcEnable(RC_LIGHTING)
    assert lights(ctx) == []                 # no light enabled: the default light too


def test_enabled_lights_in_enable_order(ctx):
    rcEnable(RC_LIGHTING)
    for i, light in enumerate((RC_LIGHT5, RC_LIGHT1)):
        rcLightfv(light, RC_DIFFUSE, [i, 0.5, 0.25, 1])
        rcLightfv(light, RC_POSITION, [0, 0, 1, 1])
    rcEnable(RC_LIGHT5)
    rcEnable(RC_LIGHT1)
    assert rcIsEnabled(RC_LIGHT5) and rcGetBooleanv(RC_LIGHT1)[0] and not rcIsEnabled(RC_LIGHT0)
    ls = lights(ctx)
    assert [light.diffuse[0] for light in ls] == [0, 1]
    rcDisable(RC_LIGHT5)
    assert [light.diffuse[0] for light in lights(ctx)] == [1]
    no_error(ctx)


def test_positions_and_directions_use_the_modelview_at_the_call(ctx):
    rcTranslatef(10, 0, 0)
    rcRotatef(90, 0, 0, 1)
    rcLightfv(RC_LIGHT0, RC_POSITION, [1, 0, 0, 1])
    rcLightfv(RC_LIGHT0, RC_SPOT_DIRECTION, [1, 0, 0])
    rcLightfv(RC_LIGHT1, RC_POSITION, [1, 0, 0, 0])
    rcLoadIdentity()
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT0, RC_POSITION), [10, 1, 0, 1], atol=1e-6)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT0, RC_SPOT_DIRECTION), [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT1, RC_POSITION), [0, 1, 0, 0], atol=1e-6)
    no_error(ctx)


def test_type_rule(ctx):
    rcEnable(RC_LIGHTING)
    rcEnable(RC_LIGHT0)
    assert lights(ctx)[0].type == DIRECTIONAL          # default w = 0
    rcLightfv(RC_LIGHT0, RC_POSITION, [0, 5, 0, 1])
    assert lights(ctx)[0].type == POINT
    rcLightfv(RC_LIGHT0, RC_SPOT_DIRECTION, [0, -1, 0])
    assert lights(ctx)[0].type == POINT                # outer cone 180: no spot
    rcLightf(RC_LIGHT0, RC_SPOT_CUTOFF, 30)
    rcLightf(RC_LIGHT0, RC_SPOT_INNER_CONE, 20)
    rcLightf(RC_LIGHT0, RC_SPOT_EXPONENT, 2)
    light = lights(ctx)[0]
    assert light.type == SPOT and (light.outer_cone, light.inner_cone, light.falloff) == (30, 20, 2)
    assert light.position == (0, 5, 0) and light.direction == (0, -1, 0)
    rcLightfv(RC_LIGHT0, RC_POSITION, [0, 10, 0, 2])   # homogeneous: divided by w
    assert lights(ctx)[0].position == (0, 5, 0)
    no_error(ctx)


def test_attenuation(ctx):
    rcEnable(RC_LIGHTING)
    rcEnable(RC_LIGHT2)
    rcLightfv(RC_LIGHT2, RC_POSITION, [0, 0, 0, 1])
    assert lights(ctx)[0].attenuation is None
    rcLightx(RC_LIGHT2, RC_LINEAR_ATTENUATION, 65536 // 2)
    rcLightfv(RC_LIGHT2, RC_ATTENUATION_RANGE, [1, 20])
    light = lights(ctx)[0]
    assert light.attenuation == (1, 0.5, 0) and (light.atten_start, light.atten_end) == (1, 20)
    rcLightf(RC_LIGHT2, RC_START_ATTENUATION, 2)
    rcLightf(RC_LIGHT2, RC_END_ATTENUATION, 3)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT2, RC_ATTENUATION_RANGE), [2, 3])
    assert rcGetLightxv(RC_LIGHT2, RC_END_ATTENUATION)[0] == 3 * 65536
    rcLightf(RC_LIGHT2, RC_LINEAR_ATTENUATION, 0)
    rcLightf(RC_LIGHT2, RC_CONSTANT_ATTENUATION, 0)
    assert lights(ctx)[0].attenuation is None          # (0, 0, 0) is off
    no_error(ctx)


@pytest.mark.parametrize("call,args,err", [
    ("rcLightf", (RC_LIGHT0, RC_SPOT_EXPONENT, -1), RC_INVALID_VALUE),
    ("rcLightf", (RC_LIGHT0, RC_SPOT_CUTOFF, 91), RC_INVALID_VALUE),
    ("rcLightf", (RC_LIGHT0, RC_SPOT_INNER_CONE, -1), RC_INVALID_VALUE),
    ("rcLightf", (RC_LIGHT0, RC_SPOT_OUTER_CONE, 179), RC_INVALID_VALUE),
    ("rcLightf", (RC_LIGHT0 + 8, RC_SPOT_CUTOFF, 95), RC_INVALID_VALUE),  # value before light
    ("rcLightf", (RC_LIGHT0, RC_START_ATTENUATION, -1), RC_INVALID_VALUE),
    ("rcLightf", (RC_LIGHT0, RC_QUADRATIC_ATTENUATION, -1), RC_INVALID_VALUE),
    ("rcLightf", (RC_LIGHT0 + 8, RC_SPOT_CUTOFF, 45), RC_INVALID_ENUM),
    ("rcLightf", (RC_LIGHT0, RC_POSITION, 1), RC_INVALID_ENUM),
    ("rcLightf", (RC_LIGHT0, 0x1206 + 0x100, 1), RC_INVALID_ENUM),
    ("rcLightfv", (RC_LIGHT0, RC_POSITION, [1, 2, 3]), RC_INVALID_VALUE),
    ("rcLightfv", (RC_LIGHT0, RC_SPOT_DIRECTION, [1, 2]), RC_INVALID_VALUE),
    ("rcLightfv", (RC_LIGHT0, RC_ATTENUATION_RANGE, [1]), RC_INVALID_VALUE),
    ("rcLightfv", (RC_LIGHT0, RC_ATTENUATION_RANGE, [-1, 2]), RC_INVALID_VALUE),
    ("rcLightfv", (RC_LIGHT0, RC_AMBIENT, [1, 1]), RC_INVALID_VALUE),
    ("rcLightfv", (0x1234, RC_AMBIENT, [1, 1, 1, 1]), RC_INVALID_ENUM),
    ("rcLightfv", (RC_LIGHT0, 0x1234, [1, 1, 1, 1]), RC_INVALID_ENUM),
    ("rcLightxv", (RC_LIGHT0, RC_SPOT_CUTOFF, [100 * 65536]), RC_INVALID_VALUE),
    ("rcGetLightfv", (RC_LIGHT0, 0x1234), RC_INVALID_ENUM),
    ("rcGetLightxv", (RC_LIGHT0 - 1, RC_AMBIENT), RC_INVALID_ENUM),
])
def test_errors_change_nothing(ctx, call, args, err):
    import rcapi
    before = snapshot(ctx)
    getattr(rcapi, call)(*args)
    assert rcGetError() == err
    assert snapshot(ctx) == before


def test_every_vector_parameter_and_fixed(ctx):
    rcLightxv(RC_LIGHT4, RC_AMBIENT, [65536, 0, -65536, 65536])
    rcLightfv(RC_LIGHT4, RC_SPECULAR, [0.5, 0.5, 0.5, 1])
    rcLightf(RC_LIGHT4, RC_SPOT_OUTER_CONE, 60)
    np.testing.assert_allclose(rcGetLightfv(RC_LIGHT4, RC_AMBIENT), [1, 0, -1, 1])
    np.testing.assert_allclose(rcGetLightxv(RC_LIGHT4, RC_SPECULAR)[:3], [32768] * 3)
    assert rcGetLightfv(RC_LIGHT4, RC_SPOT_CUTOFF)[0] == 60
    no_error(ctx)
