"""Extremes of the secondary rays, in every precision variant: refraction index 1.0 (the
image behind is unchanged) and very large indices, total internal reflection at the
critical angle, ray depth 0 and 14 between two facing mirrors."""
import dataclasses
import math

import numpy as np
import pytest

from rcddk.encode import pixel_geometry
from rcddk.scene import Light, Material

from .ext_helpers import VARIANTS, look, max_diff, quad, render

W, H = 64, 48
AMBIENT_ONLY = [Light(position=(0, 0, 10), ambient=(1, 1, 1), diffuse=(0, 0, 0))]


def checker_wall():
    """A wall of red and blue squares at z = -2 (ambient-only colours)."""
    tris, mats = [], []
    for i in range(-4, 4):
        for j in range(-3, 3):
            tris.append(quad(((i + 0.5) * 0.5, (j + 0.5) * 0.5, -2), (0.25, 0, 0), (0, 0.25, 0)))
            mats += [1 + (i + j) % 2] * 2
    return np.concatenate(tris), mats, {1: Material((0.9, 0.2, 0.1), (0, 0, 0), (0, 0, 0)),
                                        2: Material((0.1, 0.3, 0.9), (0, 0, 0), (0, 0, 0))}


def slab_scene(variant, eta):
    """The wall seen through a clear slab (transmittance 1, no colour) of index ``eta``."""
    wall, mats, materials = checker_wall()
    cam = look((0, 0, 3), (0, 0, 0), W, H)
    slab = np.concatenate([quad((0, 0, 0.5), (0.8, 0, 0), (0, 0.6, 0)),
                           quad((0, 0, 0.3), (0.8, 0, 0), (0, -0.6, 0))])
    m = dict(materials)
    m[3] = Material((0, 0, 0), (0, 0, 0), (0, 0, 0), transmittance=1.0, refraction_index=eta)
    behind, _ = render(variant, wall, W, H, cam, material=np.array(mats), materials=materials,
                       lights=AMBIENT_ONLY, shadow=False, bounce=4)
    img, d = render(variant, np.concatenate([wall, slab]), W, H, cam, material=np.r_[mats, [3] * 4],
                    materials=m, lights=AMBIENT_ONLY, shadow=False, bounce=4)
    return img, behind, d


@pytest.mark.parametrize("variant", VARIANTS)
def test_index_one_leaves_the_image_behind_unchanged(variant):
    """Bound: through a clear slab of index 1.0 every pixel equals the image without the slab
    within 1/255 (the refracted ray is the incoming one, offset by a few ULPs)."""
    img, behind, d = slab_scene(variant, 1.0)
    assert d.report()["ray_count_3"] > 0                    # refraction rays were traced
    assert max_diff(img, behind) <= 1


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("eta", [1e4, 2.0 ** 64])
def test_very_large_indices(variant, eta):
    """Bound: an index of 1e4 or 2^64 (1/eta near the f24 flush limit) bends every ray onto the
    slab's normal: the frame finishes (no NaN or infinity, no device error) and the pixels
    the slab covers show the wall straight behind them, each one either colour of the wall."""
    img, behind, d = slab_scene(variant, eta)
    assert d.report()["ray_count_3"] > 0
    covered = img[8:40, 8:56].reshape(-1, 3).astype(int)
    colours = np.unique(behind.reshape(-1, 3), axis=0).astype(int)
    near = np.abs(covered[:, None, :] - colours[None, :, :]).max(axis=-1).min(axis=1)
    assert (near <= 1).mean() >= 0.9


@pytest.mark.parametrize("variant", VARIANTS)
def test_total_internal_reflection_at_the_critical_angle(variant):
    """Bound: from inside a glass slab (index 1.5) rays meet the back face from the medium; the
    wall behind shows only below the critical angle asin(1/1.5) = 41.81 degrees: the
    red/black boundary lies between the two pixels whose angles straddle it."""
    w, h = 96, 8
    cam = look((0, 0, 0), (0, 0, -1), w, h, fov_y=20.0)
    cam = dataclasses.replace(cam, view_width=2 * cam.near * math.tan(math.radians(70)))
    g = pixel_geometry(cam, w, h)
    ang = np.degrees(np.arctan(np.abs(g["start_x"] + np.arange(w) * g["pixel_size_x"]) / cam.near))
    # faces oriented away from the camera: it is inside the medium
    tris = np.concatenate([quad((0, 0, -0.5), (0, 50, 0), (50, 0, 0)),
                           quad((0, 0, 0.5), (0, 50, 0), (-50, 0, 0)),
                           quad((0, 0, -3), (100, 0, 0), (0, 100, 0))])
    mats = {1: Material((0, 0, 0), (0, 0, 0), (0, 0, 0), transmittance=1.0, refraction_index=1.5),
            2: Material((1, 0, 0), (0, 0, 0), (0, 0, 0))}
    img, d = render(variant, tris, w, h, cam, material=np.array([1, 1, 1, 1, 2, 2]), materials=mats,
                    lights=AMBIENT_ONLY, shadow=False, bounce=6, background=(0, 0, 1))
    crit = math.degrees(math.asin(1 / 1.5))
    red = img[h // 2, :, 0] > 128
    assert red.any() and not red.all()
    assert ang[red].max() < crit < ang[~red].min(), (ang[red].max(), ang[~red].min())
    assert (img[h // 2, ~red] == 0).all()          # reflected between the faces until the depth limit


def mirrors(variant, bounce):
    """Two facing mirrors (reflectance 1, white specular) at z = -1 and z = +1 around the camera."""
    cam = look((0, 0, 0), (0, 0, -1), 32, 24, fov_y=40.0)
    tris = np.concatenate([quad((0, 0, -1), (1e3, 0, 0), (0, 1e3, 0)),
                           quad((0, 0, 1), (1e3, 0, 0), (0, -1e3, 0))])
    m = {1: Material((0.05, 0.05, 0.05), (0, 0, 0), (1, 1, 1), reflectance=1.0)}
    return render(variant, tris, 32, 24, cam, material=np.ones(4, int), materials=m,
                  lights=AMBIENT_ONLY, shadow=False, bounce=bounce)


@pytest.mark.parametrize("variant", VARIANTS)
def test_depth_bounce_0_and_14(variant):
    """Bound: between two facing mirrors, bounce 0 traces no secondary ray and shows the ambient
    term only; bounce 14 traces exactly 14 reflection rays per pixel (the depth limit, no stack
    overflow or watchdog error) and adds one ambient term per bounce: 15 * 0.05."""
    img0, d0 = mirrors(variant, 0)
    r0 = d0.report()
    assert r0["ray_count_2"] == 0 and r0["secondary_rays"] == 0
    assert (img0[..., 0] == int(256 * 0.05)).all()
    img14, d14 = mirrors(variant, 14)
    r14 = d14.report()
    assert r14["ray_count_2"] == 14 * 32 * 24
    assert np.abs(img14[..., 0].astype(int) - int(256 * 15 * 0.05)).max() <= 2
