"""The examples' generated assets: the guide's sphere / Earth meshes and the textures.

The meshes must be the guide's: a unit sphere of 2880 vertices laid out as ``uv_sphere``
says (checked from the layout alone), and, where the team's scene data sits beside the
checkout (``../shared/scenedata/guide_sphere.npz`` and ``guide_earth.npz`` hold the guide's
sphere.h and earth.h; a user's clone has none, docs/factsheets.md), the same vertex order,
normals and texture coordinates as those. The textures must be valid rcTexImage2D images
whose orientation shows in a render.
"""
import pathlib

import numpy as np
import pytest

from examples import assets

SCENEDATA = pathlib.Path(__file__).resolve().parents[2] / "shared" / "scenedata"
NO_SCENEDATA = (f"the guide's meshes are not here: {SCENEDATA} is the team's scene data beside "
                f"the checkout, which a user's clone does not have (docs/factsheets.md)")


def test_generated_sphere_has_the_guides_layout():
    v, n, uv = assets.uv_sphere()
    assert v.shape == n.shape == (2880, 3) and uv.shape == (2880, 2)      # 960 triangles
    assert np.linalg.norm(v, axis=1) == pytest.approx(1.0, abs=2e-5)      # a unit sphere
    assert np.linalg.norm(n, axis=1) == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_array_equal(uv[:, 1] * 16, np.round(uv[:, 1] * 16))  # v = 1 - stack / 16
    np.testing.assert_array_equal(uv[:, 0] * 64, np.round(uv[:, 0] * 64))  # u on (half) slices
    assert uv.min() == 0 and uv.max() == 1
    north, south = v[:, 0] < -1 + 1e-6, v[:, 0] > 1 - 1e-6                 # poles on the x axis
    assert north.sum() == south.sum() == 32                                # one triangle per slice
    assert (uv[north, 1] == 1).all() and (uv[south, 1] == 0).all()


@pytest.mark.skipif(not SCENEDATA.is_dir(), reason=NO_SCENEDATA)
@pytest.mark.parametrize("name", ["guide_sphere", "guide_earth"])
def test_generated_sphere_is_the_guides(name):
    ref = np.load(SCENEDATA / f"{name}.npz")
    v, n, uv = assets.uv_sphere()
    assert len(v) == len(ref["vertices"]) == 2880
    r = np.linalg.norm(v, axis=1)
    r_ref = np.linalg.norm(ref["vertices"], axis=1)
    assert r.min() == pytest.approx(r_ref.min(), abs=1e-5) and r.max() == pytest.approx(r_ref.max(), abs=1e-5)
    np.testing.assert_allclose(v, ref["vertices"], atol=2e-5)       # same order, same positions
    np.testing.assert_allclose(n, ref["normals"], atol=2e-5)        # angle-weighted smooth normals
    if "texcoords" in ref.files:
        np.testing.assert_allclose(uv, ref["texcoords"], atol=1e-6)


def test_sphere_triangles_face_outwards_and_close():
    v, n, _ = assets.uv_sphere()
    tri = v.reshape(-1, 3, 3).astype(np.float64)
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centre = tri.mean(axis=1)
    ok = np.einsum("ij,ij->i", fn, centre) > 0
    assert ok.all(), f"{(~ok).sum()} of {len(tri)} triangles wind inwards"
    assert np.all(np.einsum("ij,ij->i", n, v) > 0.97)  # normals close to the radial direction
    # every edge is shared by exactly two triangles (a closed surface); poles and the seam
    # are one point each
    key = np.round(tri, 5)
    edges = {}
    for t in key:
        for a in range(3):
            e = tuple(sorted((tuple(t[a]), tuple(t[(a + 1) % 3]))))
            edges[e] = edges.get(e, 0) + 1
    assert set(edges.values()) == {2}


def test_mesh_helpers_and_copies():
    sv, sn = assets.sphere_mesh()
    ev, en, et = assets.earth_mesh()
    assert sv.shape == (2880, 3) and sn.shape == (2880, 3) and et.shape == (2880, 2)
    assert sv.dtype == np.float32 and sv.flags.c_contiguous
    sv[0] = 99  # callers get their own arrays
    assert assets.sphere_mesh()[0][0, 0] != 99
    assert len(assets.uv_sphere(4, 8)[0]) == 3 * (2 * 8 + 2 * 2 * 8)


def _is_pow2(n):
    return 16 <= n <= 1024 and n & (n - 1) == 0


@pytest.mark.parametrize("make", [assets.checker_f, assets.earth_map, assets.galaxy_map,
                                  lambda: assets.cube_face(0)], ids=["checker_f", "earth", "galaxy", "cube"])
def test_textures_are_rcteximage2d_images(make):
    img = make()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert _is_pow2(img.shape[0]) and _is_pow2(img.shape[1])
    np.testing.assert_array_equal(img, make())  # deterministic


def test_textures_show_their_orientation():
    # the checker's "F": its bar at the top, its stem on the left; not symmetric either way
    c = assets.checker_f(128)
    red = (c[..., 0] > 200) & (c[..., 1] < 80)
    rows, cols = np.nonzero(red)
    top, left = rows.min(), cols.min()
    assert red[top, left:left + 50].all()                       # the top bar
    assert red[top:top + 80, left].all()                        # the stem on the left
    assert not np.array_equal(red, red[::-1]) and not np.array_equal(red, red[:, ::-1])
    # the Earth: ice at both poles, the red "N" in the northern half, oceans and land
    e = assets.earth_map()
    assert (e[:5] > 225).all() and (e[-5:] > 225).all()
    red = (e[..., 0] > 200) & (e[..., 1] < 60)
    assert red.any() and np.nonzero(red)[0].max() < e.shape[0] // 2
    blue = (e[..., 2] > e[..., 0] + 40) & (e[..., 2] > e[..., 1])
    green = (e[..., 1] > e[..., 2]) & ~red
    assert 0.4 < blue.mean() < 0.8 and 0.15 < green.mean() < 0.5
    # the cube faces are all different, each with its digit
    faces = assets.cube_faces()
    assert len({f.tobytes() for f in faces}) == 6
    # the BMP row order: bottom row first
    np.testing.assert_array_equal(assets.bmp_rows(c)[0], c[-1])
