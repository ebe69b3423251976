"""Shadow acne in f24: the black speckles near the light/shadow boundary of a finely tessellated
curved surface, bounded per precision variant.

The scene: a UV sphere of 39,600 triangles (examples.assets.uv_sphere with 100 stacks and
200 slices, smooth vertex normals, turned so that its poles are on the y axis), radius 1,
seen from (0, 0, 4) at 200x150, lit by a point light at (20, 0.3, 0), so that the
terminator runs down the middle of the disc and the silhouette is lit at grazing angles.
A pixel is **lit** when f64 puts more than LIT (sum of the three channels, in 1/255 steps)
above the ambient-only frame (the same scene with the light's diffuse at 0), and
**speckled** in a variant when that variant gives it less than half of f64's light.

Measured (2026-12-18, this file's scene): of 5102 lit pixels, f24 speckles 8 (0.16%),
f24x 14 (0.27%), f32 0 and f64 0 by definition. Every speckle lies within 9 pixels of the
silhouette (the disc's radius is 61), where the view ray grazes the surface. The cause is
the board's, not a model
error: the shadow ray starts at the hit point moved per axis against the view direction by a
few f24 ULPs of the coordinate (ALGORITHMS 6.2, units/secondary.offset_origin), which at a
grazing view can put it under the surface by about 6e-5, and the minimum hit distance the
DDK programs (AST.min_dist = 2^-15 = 3.05e-5) is smaller than that, so the shadow ray counts
the neighbouring triangle as an occluder. f24x (the board's arithmetic) shows the same share;
f32 and f64 move the origin by 2^-24-scale steps, far below 2^-15. Raising min_dist to 2^-10
removes the speckles of f24 (2^-26, the vendor emulator's constant: 0.24%; 2^-12: 0.08%;
a 4x larger offset multiplies them instead: 0.90%), so the remedy is the application's: a
minimum distance matched to the scene's scale.

Bounds: f24 and f24x between MIN_SHARE and MAX_SHARE (the measurements with a margin of
2.5 each way); f32 at most one pixel; with rcMinDistance(2^-10), f24 at most one pixel.
"""
from __future__ import annotations

import numpy as np
import pytest

from examples.assets import uv_sphere
from rcapi import *  # noqa: F401,F403
from rcapi import Context

W, H = 200, 150
STACKS, SLICES = 100, 200
EYE, LIGHT = (0.0, 0.0, 4.0), (20.0, 0.3, 0.0)
LIT = 24
MIN_SHARE, MAX_SHARE = 0.0006, 0.007   # measured 0.0016 (f24), 0.0027 (f24x)
ONE_PIXEL = 1.0 / 5000                 # about one of the ~5100 lit pixels


def fine_sphere() -> tuple[np.ndarray, np.ndarray]:
    """The guide's UV sphere (examples.assets, poles on x, smooth normals), finely cut."""
    verts, normals, _ = uv_sphere(STACKS, SLICES)
    return verts, normals


def render_variants(variants, min_distance: float | None = None) -> dict[str, np.ndarray]:
    """Channel sums (H, W) of the ambient-only f64 frame ("ambient") and of the lit frame in
    f64 and in each variant, the sphere uploaded once (set_precision keeps the scene);
    ``min_distance`` is given to rcMinDistance when not None."""
    verts, normals = fine_sphere()
    out = {}
    with Context(W, H, device="inproc://", precision="f64") as ctx:
        if min_distance is not None:
            rcMinDistance(min_distance)
        rcViewport(0, 0, W, H)
        rcuPerspective(35.0, W / H, 0.1, 100.0)
        rcuLookAt(*EYE, 0, 0, 0, 0, 1, 0)
        rcEnable(RC_LIGHTING)
        rcEnable(RC_LIGHT0)
        rcLightfv(RC_LIGHT0, RC_POSITION, [*LIGHT, 1.0])
        rcLightfv(RC_LIGHT0, RC_AMBIENT, [0.1, 0.1, 0.1, 1.0])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, [0.9, 0.9, 0.9, 1.0])
        rcStaticSceneBegin()
        rcRotatef(90.0, 0, 0, 1)  # the poles from the x axis to the y axis
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_NORMAL_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, verts)
        rcNormalPointer(RC_FLOAT, 0, normals)
        rcDrawArrays(RC_TRIANGLES, 0, len(verts))
        rcStaticSceneEnd()

        def frame(diffuse: float) -> np.ndarray:
            rcLightfv(RC_LIGHT0, RC_DIFFUSE, [diffuse, diffuse, diffuse, 1.0])
            rcFinish()
            assert rcGetError() == RC_NO_ERROR, ctx.errors.why
            return rcReadPixels(0, 0, W, H, RC_RGB, RC_UNSIGNED_BYTE).astype(np.int32).sum(-1)
        out["ambient"] = frame(0.0)
        out["f64"] = frame(1.0)
        for v in variants:
            ctx.set_precision(v)
            out[v] = frame(1.0)
    return out


def speckled_share(frames: dict, variant: str) -> tuple[float, np.ndarray]:
    light64 = frames["f64"] - frames["ambient"]
    lit = light64 > LIT
    speckled = lit & (frames[variant] - frames["ambient"] < 0.5 * light64)
    return float(speckled.sum() / lit.sum()), speckled


@pytest.fixture(scope="module")
def frames():
    return render_variants(("f24", "f24x", "f32"))


def test_scene_has_a_long_lit_boundary(frames):
    lit = (frames["f64"] - frames["ambient"]) > LIT
    assert 4000 < lit.sum() < 7000  # about half of the disc of radius ~61 pixels


@pytest.mark.parametrize("variant", ["f24", "f24x"])
def test_f24_speckles_bounded(frames, variant):
    share, speckled = speckled_share(frames, variant)
    assert MIN_SHARE <= share <= MAX_SHARE, f"{variant}: {100 * share:.3f}% speckled"
    # where they are: at the silhouette, the disc's edge (radius in pixels from the view)
    r_disc = (H / 2) * np.tan(np.arcsin(1 / 4)) / np.tan(np.radians(35 / 2))
    ys, xs = np.nonzero(speckled)
    r = np.hypot(xs + 0.5 - W / 2, ys + 0.5 - H / 2)
    assert np.all(r > r_disc - 10), f"{variant}: speckles away from the silhouette: {r}"


def test_f32_has_no_speckles(frames):
    share, _ = speckled_share(frames, "f32")
    assert share <= ONE_PIXEL


def test_a_larger_min_distance_removes_them():
    """The cause: AST.min_dist (the driver's 2^-15) below the shadow-ray origin offset; the
    application's remedy is rcMinDistance."""
    share, _ = speckled_share(render_variants(("f24",), min_distance=2.0 ** -10), "f24")
    assert share <= ONE_PIXEL
