"""Capabilities, hints and options (API.md 5, 11)."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi.options import INERT_CAPS, INERT_HINTS
from .rcapi_state import no_error, snapshot

STATEFUL = [RC_LIGHTING, RC_LIGHT0, RC_LIGHT7, RC_TEXTURE_2D, RC_TEXTURE_2D_NORMAL, RC_USE_SHADOW,
            RC_USE_COLOR_SHADOW, RC_USE_TEXTURE_ALPHA_SHADOW, RC_USE_TEXTURE_ONLY,
            RC_USE_TRANSMITTANCE_SHADOW, RC_MATRIX_PALETTE_OES]
INITIAL_ON = {RC_USE_SHADOW, RC_USE_COLOR_SHADOW}


@pytest.mark.parametrize("cap", STATEFUL)
def test_enable_disable_is_enabled(ctx, cap):
    assert rcIsEnabled(cap) == (cap in INITIAL_ON)
    rcEnable(cap)
    assert rcIsEnabled(cap) == 1 and rcGetBooleanv(cap)[0] == 1 and rcIsEnable(cap) == 1
    rcDisable(cap)
    assert rcIsEnabled(cap) == 0 and rcGetIntegerv(cap)[0] == 0
    no_error(ctx)


@pytest.mark.parametrize("cap", INERT_CAPS)
def test_inert_caps(ctx, cap):
    rcEnable(cap)
    rcDisable(cap)
    assert rcIsEnabled(cap) == 0
    no_error(ctx)


def test_unknown_caps(ctx):
    before = snapshot(ctx)
    for cap in (RC_VERTEX_ARRAY, 0x1234, RC_LIGHT0 + 8):
        rcEnable(cap)
        assert rcGetError() == RC_INVALID_ENUM
        rcDisable(cap)
        assert rcGetError() == RC_INVALID_ENUM
    assert rcIsEnabled(0x1234) == 0 and rcGetError() == RC_INVALID_ENUM
    assert snapshot(ctx) == before


def test_texture_enables_belong_to_the_material(ctx):
    rcEnable(RC_TEXTURE_2D)
    rcBindMaterial(1)                       # a copy: enabled too
    assert rcIsEnabled(RC_TEXTURE_2D)
    rcDisable(RC_TEXTURE_2D)
    rcBindMaterial(0)
    assert rcIsEnabled(RC_TEXTURE_2D)


def test_palette_enable_resets_the_index(ctx):
    rcEnable(RC_MATRIX_PALETTE_OES)
    rcCurrentPaletteMatrixOES(5)
    rcDisable(RC_MATRIX_PALETTE_OES)
    rcEnable(RC_MATRIX_PALETTE_OES)
    assert ctx.matrices.palette_index == 0


def test_options_reach_the_driver(ctx):
    rcDisable(RC_USE_SHADOW)
    rcHint(RC_MIPMAP_HINT, RC_NICEST)
    rcHint(RC_RAYBOUNCE_THRESHOLD_HINT, RC_THRESHOLD_LEVEL4)
    rcHint(RC_RENDERING_HINT, RC_FASTEST_AND_NICEST)
    rcDepthBounce(3)
    rcClearColorx(65536, 32768, 0, 65536)
    rcFinish()
    o = ctx.last_frame.options
    assert (o.shadow, o.color_shadow, o.lod, o.ray_bounce) == (False, True, False, 3)
    assert o.threshold_weight == pytest.approx(0.05)
    assert o.background == (1.0, 0.5, 0.0)
    assert (o.super_sampling, o.adaptive_render, o.adaptive_size) == (True, True, 16)
    np.testing.assert_allclose(rcGetFloatv(RC_COLOR_CLEAR_VALUE), [1, 0.5, 0, 1])
    rcHint(RC_MIPMAP_HINT, RC_FASTEST)
    rcHint(RC_RAYBOUNCE_THRESHOLD_HINT, RC_DONT_CARE)
    rcFinish()
    assert ctx.last_frame.options.lod and ctx.last_frame.options.threshold_weight == 0
    no_error(ctx)


def test_depth_bounce_default_and_clamp(ctx):
    rcFinish()
    assert ctx.last_frame.options.ray_bounce == 10
    for v, expect in ((20, 14), (-3, 0), (0, 0), (14, 14)):
        rcDepthBounce(v)
        rcFinish()
        assert ctx.last_frame.options.ray_bounce == expect
    no_error(ctx)


def test_hint_errors(ctx):
    for target in INERT_HINTS:
        rcHint(target, 0x9999)               # mode not validated
    no_error(ctx)
    before = snapshot(ctx)
    for t, m in ((RC_MIPMAP_HINT, 0x9999), (RC_RAYBOUNCE_THRESHOLD_HINT, RC_NICEST),
                 (RC_RENDERING_HINT, RC_THRESHOLD_LEVEL0), (0x1234, RC_DONT_CARE)):
        rcHint(t, m)
        assert rcGetError() == RC_INVALID_ENUM
    assert snapshot(ctx) == before
