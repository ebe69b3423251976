"""rcapi against Mesa's OpenGL ES 1.1 (the oracle in gles1.py).

Matrices: random sequences of transforms, load / mult and push / pop give the modelview
glGetFloatv gives (relative difference <= 1e-6).

Geometry: random client arrays of every vertex type (BYTE, SHORT, FIXED, FLOAT), sizes 2..4,
strides and interleaving, every index type, strips, fans and quads (split in two triangles
for ES, which has no quads): the world-space triangles rcapi hands to the driver, projected
with rcapi's camera by a numpy rasteriser sampling pixel centres (not the device: this
tests the API layer), cover the pixels Mesa rasterises at 400x240, IoU >= 0.999 per scene.
The scenes come from scenes.py; test_device_coverage.py holds the device's own image of
the same scenes to Mesa.

If the oracle cannot start, these tests fail with the reason; they never skip.
"""
from __future__ import annotations


import numpy as np
import pytest

from rcapi import *  # noqa: E402,F401,F403
from rcapi import Context  # noqa: E402
from rcddk.encode import camera_basis  # noqa: E402

from .scenes import CAMERA, SCENES, apply_ops, close_oracles, draw_scene, oracle, random_ops, \
    random_scene

W, H = 400, 240


def teardown_module(module):
    close_oracles()


@pytest.mark.parametrize("seed", range(40))
def test_modelview_matches_mesa(seed):
    rng = np.random.default_rng(seed)
    ops = random_ops(rng, int(rng.integers(1, 14)))
    want = oracle(W, H).modelview_after(ops)
    with Context(8, 8, render=False):
        apply_ops(ops)
        assert rcGetError() == RC_NO_ERROR
        got = rcGetFloatv(RC_MODELVIEW_MATRIX).astype(np.float64).reshape(4, 4).T
    rel = np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1.0)
    assert rel <= 1e-6, f"ops {ops}: relative difference {rel:.2e}\n{got}\n{want}"


# geometry

def rasterise(tris, cam, width: int, height: int) -> np.ndarray:
    """(H, W) bool: pixel centres inside the pinhole projection of any triangle."""
    right, up, back = camera_basis(cam)
    eye = np.asarray(cam.eye, np.float64)
    d = tris.vertices.astype(np.float64) - eye
    depth = -(d @ back)
    x = d @ right * cam.near / depth
    y = d @ up * cam.near / depth
    # pixel coordinates, origin top-left, pixel centres at + 0.5
    px = (x + cam.view_width / 2) / cam.view_width * width
    py = (cam.view_height / 2 - y) / cam.view_height * height
    out = np.zeros((height, width), bool)
    for (x0, x1, x2), (y0, y1, y2), dz in zip(px, py, depth, strict=True):
        if np.any(dz <= 0):
            raise AssertionError("test geometry must lie in front of the camera")
        lo_x, hi_x = max(int(np.floor(min(x0, x1, x2))), 0), min(int(np.ceil(max(x0, x1, x2))), width)
        lo_y, hi_y = max(int(np.floor(min(y0, y1, y2))), 0), min(int(np.ceil(max(y0, y1, y2))), height)
        if lo_x >= hi_x or lo_y >= hi_y:
            continue
        X, Y = np.meshgrid(np.arange(lo_x, hi_x) + 0.5, np.arange(lo_y, hi_y) + 0.5)
        e0 = (x1 - x0) * (Y - y0) - (y1 - y0) * (X - x0)
        e1 = (x2 - x1) * (Y - y1) - (y2 - y1) * (X - x1)
        e2 = (x0 - x2) * (Y - y2) - (y0 - y2) * (X - x2)
        inside = ((e0 >= 0) & (e1 >= 0) & (e2 >= 0)) | ((e0 <= 0) & (e1 <= 0) & (e2 <= 0))
        out[lo_y:hi_y, lo_x:hi_x] |= inside
    return out


@pytest.mark.parametrize("seed,mode,vtype,index_type", SCENES)
def test_coverage_matches_mesa(seed, mode, vtype, index_type):
    draws = random_scene(seed, mode, vtype, index_type)
    want = oracle(W, H).coverage([t for _, t in draws], CAMERA)
    with Context(W, H, render=False) as ctx:
        draw_scene(draws, W, H)
        rcFinish()
        assert rcGetError() == RC_NO_ERROR
        got = rasterise(ctx.last_frame.triangles, ctx.last_frame.camera, W, H)
    union = np.count_nonzero(got | want)
    assert union > 2000, "scene too small to say anything"
    iou = np.count_nonzero(got & want) / union
    assert iou >= 0.999, f"IoU {iou:.5f}: {np.count_nonzero(got & ~want)} pixels only ours, " \
                         f"{np.count_nonzero(want & ~got)} only Mesa's"
