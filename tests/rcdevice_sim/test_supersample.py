"""Super sampling (OPTION.super_sampling, rcdevice_sim/supersample.py) and the rendering hint.

Expectations: hand-computed byte means; the sample rays through the quarter-pixel centres of
the pinhole formula; a super-sampled frame against the frame of the sample grid rendered
without the bit at twice the size (its 2 x 2 means in numpy); an edge placed on a column of
pixel centres, whose pixels then hold the mean of two covered and two open samples. The
rendering hint through rcapi: tests/rcapi/test_rendering_hint.py.
"""
from __future__ import annotations

import numpy as np
import pytest

from rcddk.driver import Driver
from rcddk.scene import TriangleSet
from rchal.spec.records import FRAMEBUFFER_PACKING
from rchal.spec.registers import OPTION
from rcdevice_sim import supersample
from rcdevice_sim.units.raygen import pixel_direction

from .devsim_helpers import camera, device_hal, project, quad


def test_box_average_is_the_rounded_mean_of_each_channel():
    shifts = FRAMEBUFFER_PACKING[3][:3]          # RGBA: R at bit 24
    r = np.array([[10, 11], [12, 14]])           # mean 11.75 -> 12
    g = np.array([[0, 0], [0, 2]])               # 0.5 -> 1 (half rounds up)
    b = np.array([[255, 255], [255, 254]])       # 254.75 -> 255
    words = ((r << 24) | (g << 16) | (b << 8) | 0x7F).astype(np.uint32)   # alpha bits dropped
    out = supersample.box_average(words, 1, 1, shifts)
    assert out.shape == (1, 1) and int(out[0, 0]) == (12 << 24) | (1 << 16) | (255 << 8)


def test_sample_index_maps_to_its_pixel():
    w = 5
    for y in range(6):
        for x in range(10):
            assert supersample.sample_index_to_pixel(y * 10 + x, w) == (y // 2) * w + x // 2


def test_sample_rays_pass_through_the_quarter_pixel_centres():
    rng = np.random.default_rng(5)
    cam = rng.normal(size=17)
    cam[13:15] = np.abs(cam[13:15]) * 0.01
    sub = supersample.sample_camera(cam)
    for x, y in [(0, 0), (3, 7), (12, 2)]:
        for i in range(2):
            for j in range(2):
                d = np.array(pixel_direction(sub, 2 * x + i, 2 * y + j))
                px = cam[15] + x * cam[13] + (i - 0.5) * cam[13] / 2
                py = cam[16] + y * cam[14] + (j - 0.5) * cam[14] / 2
                want = px * cam[3:6] + py * cam[6:9] - cam[12] * cam[9:12]
                np.testing.assert_allclose(d, want / np.linalg.norm(want), rtol=1e-12, atol=1e-12)


def _scene(d):
    tris = np.concatenate([quad((0, 0, -3), (0.9, 0, 0), (0, 0.6, 0)),
                           np.array([[[-1.5, -1.2, -4], [1.7, -0.9, -4.5], [0.1, 1.3, -3.5]]], np.float32)])
    d.set_static(TriangleSet(tris))


def _driver(w, h, ss=False, precision="f24"):
    dev, hal = device_hal(precision=precision)
    d = Driver(hal, w, h)
    d.camera = camera((0.05, 0.02, 0), (0, 0, -1), w, h, fov_y=70.0)
    d.options.shadow = False
    d.options.super_sampling = ss
    d.options.background = (0.1, 0.2, 0.9)
    return d


@pytest.mark.parametrize("precision", ["f24", "f64"])
def test_a_super_sampled_frame_is_the_mean_of_the_frame_at_twice_the_size(precision):
    w, h = 48, 32
    d = _driver(w, h, ss=True, precision=precision)
    _scene(d)
    img = d.render().astype(int)
    assert d.hal.read_field(OPTION, "super_sampling") == 1
    assert d.report()["ray_count_0"] == 4 * w * h
    big = _driver(2 * w, 2 * h, precision=precision)
    _scene(big)
    ref = big.render().astype(int)
    mean = (ref[0::2, 0::2] + ref[1::2, 0::2] + ref[0::2, 1::2] + ref[1::2, 1::2] + 2) // 4
    # the same sample rays up to the f24 rounding of the two frames' pixel geometry registers
    off = np.abs(img - mean).max(axis=-1)
    assert (off > 0).mean() <= 0.01 and off.max() <= 64
    # the edges are blended: with one ray per pixel the frame has two colours (the objects
    # are lit to white), with four the 1/4, 2/4 and 3/4 blends of them too
    one = _driver(w, h, precision=precision)
    _scene(one)
    plain = one.render().reshape(-1, 3)
    assert len(np.unique(plain, axis=0)) == 2
    assert len(np.unique(img.reshape(-1, 3), axis=0)) == 5


def test_an_edge_on_a_column_of_pixel_centres_gives_the_half_tone():
    w, h = 40, 30
    cam = camera((0, 0, 0), (0, 0, -1), w, h, fov_y=60.0)
    col = 13
    # the world x at depth 3 of column 13's pixel centres: the quad's right edge lies on it
    x_edge = ((col + 0.5) / w - 0.5) * cam.view_width / cam.near * 3.0
    left, right = -4.0, x_edge
    tris = quad(((left + right) / 2, 0, -3), ((right - left) / 2, 0, 0), (0, 4, 0))
    for ss in (False, True):
        dev, hal = device_hal()
        d = Driver(hal, w, h)
        d.camera = cam
        d.options.shadow = False
        d.options.super_sampling = ss
        d.options.background = (0.0, 0.0, 0.0)
        d.set_static(TriangleSet(tris))
        img = d.render().astype(int)
        inside, outside = img[h // 2, col - 3], img[h // 2, col + 3]
        assert inside.max() > 40 and outside.max() == 0
        if ss:  # two of the four samples covered: (2 inside + 2 background + 2) // 4
            np.testing.assert_array_equal(img[2:-2, col], np.tile((2 * inside + 2) // 4, (h - 4, 1)))
            assert (img[:, :col - 1] == inside).all() and (img[:, col + 1:] == 0).all()
        else:  # one ray per pixel: the edge column is covered or open, nothing between
            edge = img[2:-2, col]
            assert (edge == inside).all() or (edge == 0).all()
    assert project(cam, w, h, (x_edge - 1e-3, 0, -3))[0] == col
