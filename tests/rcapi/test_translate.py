"""The guide's Translate sample through the whole stack (rcapi -> rcddk -> rchal -> device).

The yellow triangle must cover the pixels of the analytically projected triangle: pixel
centres inside the triangle projected with the pinhole camera of rcuLookAt +
rcuPerspective; at most 1% of the covered pixels may differ.
"""
import math

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context
from examples.guide_3_2_translate import TRIANGLE_POS, on_initialize

W, H = 800, 480


def analytic_mask(tri_world, eye, near, fovy, width, height):
    """Pixel centres inside the projection of a triangle, camera looking down -z, up +y."""
    vh = 2 * near * math.tan(math.radians(fovy) / 2)
    vw = vh * width / height
    p = np.asarray(tri_world, float) - np.asarray(eye, float)
    depth = -p[:, 2]
    img = near * p[:, :2] / depth[:, None]  # image-plane x (right), y (up)
    xs = -vw / 2 + (np.arange(width) + 0.5) * vw / width
    ys = vh / 2 - (np.arange(height) + 0.5) * vh / height
    X, Y = np.meshgrid(xs, ys)

    def edge(a, b):
        return (b[0] - a[0]) * (Y - a[1]) - (b[1] - a[1]) * (X - a[0])

    e = [edge(img[0], img[1]), edge(img[1], img[2]), edge(img[2], img[0])]
    return ((e[0] >= 0) & (e[1] >= 0) & (e[2] >= 0)) | ((e[0] <= 0) & (e[1] <= 0) & (e[2] <= 0))


def test_translate_geometry_handed_to_the_driver():
    with Context(W, H, render=False) as ctx:
        on_initialize(W, H)
        rcFinish()
        assert rcGetError() == RC_NO_ERROR
        tris = ctx.last_frame.triangles
        assert len(tris) == 1
        np.testing.assert_allclose(tris.vertices[0], TRIANGLE_POS + [1, 1, 0])
        assert tris.material[0] == 1
        cam = ctx.last_frame.camera
        assert cam.eye == (0, 0, 4) and cam.near == pytest.approx(0.1)
        assert cam.view_height == pytest.approx(2 * 0.1 * math.tan(math.radians(30)))
        assert cam.view_width == pytest.approx(cam.view_height * W / H)
        assert ctx.last_frame.materials[1].diffuse == (1.0, 1.0, 0.0)


def test_translate_renders_the_projected_triangle():
    with Context(W, H):
        on_initialize(W, H)
        rcFinish()
        assert rcGetError() == RC_NO_ERROR
        img = rcReadPixels(0, 0, W, H, RC_RGB, RC_UNSIGNED_BYTE)
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    yellow = (img[..., 0] > 200) & (img[..., 1] > 200) & (img[..., 2] < 60)
    expect = analytic_mask(TRIANGLE_POS + [1, 1, 0], (0, 0, 4), 0.1, 60.0, W, H)
    assert expect.sum() > 1000
    diff = np.count_nonzero(yellow != expect)
    assert diff <= 0.01 * expect.sum(), f"{diff} of {expect.sum()} covered pixels differ"
    # the background is the clear colour (0.73, 0.2, 0.23): trunc(c * 256)
    bg = img[~expect & ~yellow]
    assert np.all(np.abs(bg.astype(int) - [186, 51, 58]) <= 1)
