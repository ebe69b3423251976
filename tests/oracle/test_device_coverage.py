"""The device's own image against Mesa's OpenGL ES 1.1 (the oracle in gles1.py).

test_api.py holds the triangles rcapi hands the driver to Mesa; this module holds what the
device makes of them: the 60 scenes of ``scenes.SCENES`` (each mode, vertex type and index
type; random sizes, strides, interleaving and transforms; 2..4 draws each) rendered through
the whole stack (rcapi -> rcddk -> the inproc device) in f24, f32 and f64, and 16 of them in
f24x (one per mode and vertex type, index types in turn: f24x reads the records f24 reads
and costs 10x), and by Mesa, all at W x H = 400 x 240 (96 000 pixels; the scenes cover 2 900
to 25 000 of them) with the same projection: 196 device frames in all.

Coverage: the scene is unlit (the default light's ambient 1 times the white default
material), without shadows or secondary rays, on the black background, so every covered
pixel is white whatever side of a triangle it sees and every other pixel black; each image
is checked to hold no third colour before it is compared. Mesa covers the pixels its
``red > 127`` says (``Gles1Oracle.coverage``).

Bounds, per variant:

* Edges, per scene: every pixel where the device and Mesa differ has its centre within
  EDGE_PX of an edge of the scene's triangles (the world-space triangles rcapi hands the
  driver, projected with Mesa's projection matrix): 0.05 pixel in f32 and f64, 1 pixel in
  f24 and f24x.
* IoU (pixels covered by both / by either), pooled over the variant's scenes (the sums of
  the intersections and of the unions): >= 0.9995 in f32 and f64, >= 0.999 in f24 and f24x
  (issue 17). Pooled, not per scene: the device's Wald test accepts barycentrics down to
  -2^-14 (ALGORITHMS 5.7's float model, units/traversal.py BARY_EPS) and beta + gamma up to
  1 + 2^-13 (the two error bounds summed, each at least 2^-14), and for f24 records down to
  minus their error bound; it covers a band of that fraction of a triangle's height beyond
  each outline edge, which Mesa does not: about 8 * 2^-14 = 0.05% of a lone triangle's
  area in f32 and f64. On a scene of 3 000 pixels that is one or two pixels, and one pixel
  is 0.03% of IoU: per scene the ratio counts a handful of pixels (docs/precision.md gives
  the per-scene minimum of each variant). The edge check is the per-scene bound.

If the oracle cannot start, these tests fail with the reason; they never skip.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

from rcapi import (RC_LIGHTING, RC_NO_ERROR, RC_RGB, RC_UNSIGNED_BYTE, RC_USE_SHADOW, Context,
                   rcDisable, rcFinish, rcGetError, rcReadPixels)

from . import gles1 as g
from .scenes import CAMERA, SCENES, close_oracles, draw_scene, oracle, random_scene

W, H = 400, 240
EDGE_PX = {"f24": 1.0, "f24x": 1.0, "f32": 0.05, "f64": 0.05}
"""Largest distance, in pixels, of a differing pixel's centre from a projected edge."""
MIN_IOU = {"f24": 0.999, "f24x": 0.999, "f32": 0.9995, "f64": 0.9995}
WHITE, BLACK = (255, 255, 255), (0, 0, 0)


def teardown_module(module):
    mesa_coverage.cache_clear()
    close_oracles()


def device_image(draws: list, precision: str) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) uint8 image of the device, rows top to bottom, and the frame's world-space
    triangles (N, 3, 3)."""
    with Context(W, H, precision=precision) as ctx:
        rcDisable(RC_LIGHTING)
        rcDisable(RC_USE_SHADOW)
        draw_scene(draws, W, H)
        rcFinish()
        assert rcGetError() == RC_NO_ERROR
        assert ctx.last_frame is not None
        return (rcReadPixels(0, 0, W, H, RC_RGB, RC_UNSIGNED_BYTE),
                ctx.last_frame.triangles.vertices.astype(np.float64))


def edge_distance(tris: np.ndarray, proj: np.ndarray, pixels: np.ndarray) -> np.ndarray:
    """Distance of each pixel centre (``pixels``: (N, 2) rows and columns, row 0 at the top)
    to the nearest edge of the triangles ``tris`` (M, 3, 3) projected by ``proj`` (GL's
    projection times modelview) into W x H window coordinates."""
    clip = np.c_[tris.reshape(-1, 3), np.ones(3 * len(tris))] @ proj.T
    if not np.all(clip[:, 3] > 0):
        raise AssertionError("the scene must lie in front of the camera")
    win = np.c_[(clip[:, 0] / clip[:, 3] + 1) * W / 2,
                (1 - clip[:, 1] / clip[:, 3]) * H / 2].reshape(-1, 3, 2)
    a = win.reshape(-1, 2)
    b = np.roll(win, -1, axis=1).reshape(-1, 2)
    ab = b - a
    p = (pixels[:, ::-1] + 0.5)[:, None, :]
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-30), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1).min(axis=1)


@functools.lru_cache(maxsize=None)
def mesa_coverage(scene: tuple) -> np.ndarray:
    """Mesa's (H, W) coverage of ``scene``, once for all variants."""
    return oracle(W, H).coverage([theirs for _, theirs in random_scene(*scene)], CAMERA)


def compare(scene: tuple, precision: str) -> dict:
    """The device's coverage against Mesa's for ``scene`` in ``precision``: IoU, the pixels
    only one side covers, and the largest edge distance of a differing pixel."""
    draws = random_scene(*scene)
    want = mesa_coverage(scene)
    img, tris = device_image(draws, precision)
    white = np.all(img == WHITE, axis=2)
    others = ~white & ~np.all(img == BLACK, axis=2)
    assert not others.any(), (f"{np.count_nonzero(others)} pixels neither background nor "
                              f"white, e.g. {img[others][0]}: coverage is ambiguous")
    diff = np.argwhere(white != want)
    dist = edge_distance(tris, g.camera_projection(CAMERA, W, H), diff)
    union = np.count_nonzero(white | want)
    inter = np.count_nonzero(white & want)
    return dict(iou=inter / union, inter=inter, union=union,
                only_device=np.count_nonzero(white & ~want),
                only_mesa=np.count_nonzero(want & ~white),
                worst_edge=float(dist.max()) if len(dist) else 0.0,
                far=diff[dist > EDGE_PX[precision]])


def scenes_of(precision: str) -> list:
    """The scenes a variant renders: all of them, but for f24x (about 10x slower) one per
    mode and vertex type, the index type taken in turn (f24x reads the records f24 reads)."""
    if precision != "f24x":
        return SCENES
    firsts = {}
    for sc in SCENES:
        firsts.setdefault(sc[1:3], []).append(sc)
    return [group[i % len(group)] for i, group in enumerate(firsts.values())]


@pytest.mark.parametrize("precision", sorted(MIN_IOU))
def test_device_coverage_matches_mesa(precision):
    results = [(sc, compare(sc, precision)) for sc in scenes_of(precision)]
    small = [sc for sc, r in results if r["union"] <= 2000]
    assert not small, f"scenes too small to say anything: {small}"
    far = [(sc, len(r["far"]), r["far"][0].tolist(), round(r["worst_edge"], 3))
           for sc, r in results if len(r["far"])]
    assert not far, (f"{precision}: differing pixels farther than {EDGE_PX[precision]} px from "
                     f"every edge (scene, count, first row/col, farthest): {far}")
    inter = sum(r["inter"] for _, r in results)
    union = sum(r["union"] for _, r in results)
    worst_sc, worst = min(results, key=lambda x: x[1]["iou"])
    assert inter / union >= MIN_IOU[precision], (
        f"{precision}: IoU {inter / union:.5f} over {len(results)} scenes < "
        f"{MIN_IOU[precision]}; the worst scene {worst_sc}: {worst['iou']:.5f}, "
        f"{worst['only_device']} pixels only the device's, {worst['only_mesa']} only Mesa's")
