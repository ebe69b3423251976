"""Viewing (API.md 8): viewport, frustum, perspective, look-at, and what the driver gets."""
import math

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context
from .rcapi_state import no_error, snapshot


def cam(ctx):
    rcFinish()
    return ctx.last_frame.camera, ctx.last_frame.width, ctx.last_frame.height


def test_initial_camera(ctx):
    c, w, h = cam(ctx)
    assert (w, h) == (64, 48)
    assert c.eye == (0, 0, 0) and c.center == (0, 0, -1) and c.up == (0, 1, 0) and c.near == 1
    assert c.view_width == pytest.approx(1.1045696) and c.view_height == pytest.approx(0.8284272)


def test_viewport_errors_and_limits(ctx):
    rcViewport(0, 0, 2048, 2048)
    no_error(ctx)
    assert list(rcGetIntegerv(RC_VIEWPORT)) == [0, 0, 2048, 2048]
    before = snapshot(ctx)
    for w, h in ((-1, 10), (10, -1), (2049, 1), (1, 2049)):
        rcViewport(0, 0, w, h)
        assert rcGetError() == RC_INVALID_VALUE
    assert snapshot(ctx) == before
    rcViewport(3, 4, 37, 21)
    assert list(rcGetIntegerv(RC_VIEWPORT)) == [3, 4, 37, 21]
    assert rcGetIntegerv(RC_MAX_VIEWPORT_DIMS).tolist() == [2048, 2048]


def test_perspective_extent(ctx):
    rcViewport(0, 0, 400, 200)
    rcuPerspective(90.0, 2.0, 0.5, 10.0)
    c, w, h = cam(ctx)
    assert (w, h) == (400, 200)
    assert c.near == 0.5
    assert c.view_height == pytest.approx(2 * 0.5 * math.tan(math.radians(45)))
    assert c.view_width == pytest.approx(2 * c.view_height)
    for args in ((60, 1, 0, 10), (60, 1, 1, 0), (60, 1, 2, 2), (60, 1, -1, 5)):
        rcuPerspective(*args)
        assert rcGetError() == RC_INVALID_VALUE


def test_pixel_size_is_latched_at_the_call(ctx):
    """The vendor computes the pixel size from the viewport at rcuPerspective time."""
    rcViewport(0, 0, 100, 100)
    rcuPerspective(90.0, 1.0, 1.0, 10.0)
    rcViewport(0, 0, 200, 100)
    c, w, h = cam(ctx)
    assert c.view_width == pytest.approx(4.0) and c.view_height == pytest.approx(2.0)


def test_frustum_variants(ctx):
    rcViewport(0, 0, 64, 48)
    rcFrustumf(-2, 2, -1, 1, 1.5, 10)
    c, _, _ = cam(ctx)
    assert (c.view_width, c.view_height, c.near) == pytest.approx((4, 2, 1.5))
    rcFrustumx(-65536, 65536, -2 * 65536, 2 * 65536, 65536, 10 * 65536)
    c, _, _ = cam(ctx)
    assert (c.view_width, c.view_height, c.near) == pytest.approx((2, 4, 1))
    rcFrustum(-0.5, 0.5, -0.25, 0.25, 0.1, 5.0)
    c, _, _ = cam(ctx)
    assert (c.view_width, c.view_height, c.near) == pytest.approx((1, 0.5, 0.1))
    no_error(ctx)
    for a in ((1, 1, -1, 1, 1, 2), (-1, 1, 1, 1, 1, 2), (-1, 1, -1, 1, 0, 2), (-1, 1, -1, 1, 1, 1),
              (-1, 1, -1, 1, 1, -2)):
        before = snapshot(ctx)
        rcFrustumf(*a)
        assert rcGetError() == RC_INVALID_VALUE
        assert snapshot(ctx) == before


def test_look_at(ctx):
    rcuLookAt(1, 2, 3, 1, 2, 0, 0, 1, 0)
    c, _, _ = cam(ctx)
    assert c.eye == (1, 2, 3) and c.center == (1, 2, 0) and c.up == (0, 1, 0)
    np.testing.assert_array_equal(rcGetFloatv(RC_MODELVIEW_MATRIX), np.eye(4).ravel())
    rcuLookAt(1, 1, 1, 1, 1, 1, 0, 1, 0)   # eye == center
    assert rcGetError() == RC_INVALID_VALUE
    rcuLookAt(0, 0, 1, 0, 0, 0, 0, 0, 1)   # up parallel to the view direction
    assert rcGetError() == RC_INVALID_VALUE


def test_any_viewport_size_renders_and_crops():
    with Context(64, 48):
        rcViewport(0, 0, 37, 21)
        rcClearColor(0.5, 0.25, 0.0, 1.0)
        rcFinish()
        img = rcReadPixels(0, 0, 37, 21, RC_RGB, RC_UNSIGNED_BYTE)
        assert img.shape == (21, 37, 3)
        assert np.all(img == [128, 64, 0])
        sub = rcReadPixels(30, 15, 10, 10, RC_RGBA, RC_UNSIGNED_BYTE)
        assert sub.shape == (10, 10, 4)
        assert np.all(sub[4:, :7] == [128, 64, 0, 255])   # inside: rows y 15..20, cols 30..36
        assert np.all(sub[:4] == 0) and np.all(sub[:, 7:] == 0)
        assert rcGetError() == RC_NO_ERROR
