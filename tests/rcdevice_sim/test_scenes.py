"""Scenes through rcddk.Driver: the effects appear where the geometry says they must."""
from __future__ import annotations

import numpy as np

from rcddk.driver import Driver
from rcddk.scene import FLAG_TEXTURE_ONLY, FLAG_TRANSMITTANCE_SHADOW, Light, Material, TriangleSet

from .devsim_helpers import camera, device_hal, project, quad, quad_uv
from .test_texture import formula, texword, tiled_words


def driver(w, h, **opts):
    dev, hal = device_hal()
    d = Driver(hal, w, h)
    for k, v in opts.items():
        setattr(d.options, k, v)
    return d


def _phong(level, light_diffuse, light_specular):
    w, h = 120, 80
    d = driver(w, h, shadow=False)
    d.camera = camera((0, 0, 0), (0, 0, -1), w, h, fov_y=70.0)
    d.set_material(1, Material((0, 0, 0), (0.5, 0.5, 0.5), (1, 1, 1), specular_level=level, shininess=200.0))
    d.lights = [Light(position=(1.0, 0.0, 0.0), ambient=(0, 0, 0), diffuse=light_diffuse,
                      specular=light_specular)]
    d.set_static(TriangleSet(quad((0, 0, -3), (4, 0, 0), (0, 4, 0)), material=np.ones(2, int)))
    return d.render().astype(int)[h // 2, :, 0], d


def test_phong_highlight_sits_at_the_mirror_point_of_the_light():
    row, d = _phong(1.0, (0, 0, 0), (1, 1, 1))
    x_hi, _ = project(d.camera, 120, 80, (0.5, 0, -3))   # halfway between eye and light, on the plane
    assert abs(int(np.argmax(row)) - x_hi) <= 1 and row.max() > 200
    x_far, _ = project(d.camera, 120, 80, (-1.5, 0, -3))
    assert row[x_far] == 0
    off, _ = _phong(0.0, (0, 0, 0), (1, 1, 1))           # specular needs a level > 0
    assert off.max() == 0


def test_diffuse_follows_n_dot_l():
    row, d = _phong(0.0, (1, 1, 1), (0, 0, 0))
    for px in (-1.5, 0.0, 1.0, 2.0):
        x, _ = project(d.camera, 120, 80, (px, 0, -3))
        p = np.array([px, 0.0, -3.0])
        ldir = np.array([1.0, 0, 0]) - p
        want = 0.5 * ldir[2] / np.linalg.norm(ldir)       # diffuse_m * light * N.L, N = +z
        assert abs(row[x] - int(want * 256)) <= 3, (px, row[x], want * 256)


def test_reflected_object_appears_in_the_mirror_at_the_mirrored_position():
    w, h = 128, 96
    d = driver(w, h, shadow=False, background=(0, 0, 0.3))
    d.camera = camera((0, 0, 0), (0, 0, -1), w, h, fov_y=60.0)
    d.lights = [Light(position=(0, 0, 5), ambient=(1, 1, 1), diffuse=(0, 0, 0))]
    d.set_material(1, Material((0, 0, 0), (0, 0, 0), (1, 1, 1), reflectance=1.0))   # mirror
    d.set_material(2, Material((1, 0, 0), (0, 0, 0), (0, 0, 0)))                     # red, self-lit
    red_c = np.array([0.6, 0.4, -1.0])
    tris = np.concatenate([quad((0, 0, -4), (3, 0, 0), (0, 3, 0)), quad(red_c, (0.1, 0, 0), (0, 0.1, 0))])
    d.set_static(TriangleSet(tris, material=np.array([1, 1, 2, 2])))
    img = d.render().astype(int)
    direct = project(d.camera, w, h, red_c)
    mirrored = project(d.camera, w, h, red_c * [1, 1, 1] + [0, 0, 2 * (-4 - red_c[2])])  # z -> -7
    for x, y in (direct, mirrored):
        assert img[y, x, 0] > 200 and img[y, x, 1] < 20, (x, y, img[y, x])
    # elsewhere the mirror shows the background
    x, y = project(d.camera, w, h, (-0.8, -0.8, -4))
    assert tuple(img[y, x]) == (0, 0, 76)
    assert d.report()["ray_count_2"] > 0


def _shadow_scene(flag, color_shadow=True):
    w, h = 96, 64
    d = driver(w, h, shadow=True, color_shadow=color_shadow)
    d.camera = camera((0, 0.6, 4), (0, 0, 0), w, h, fov_y=50.0)
    d.lights = [Light(position=(0, 4, 0), ambient=(0.05, 0.05, 0.05), diffuse=(1, 1, 1))]
    d.set_material(1, Material((1, 1, 1), (1, 1, 1), (0, 0, 0)))                           # floor
    d.set_material(2, Material((0, 0, 0), (0.2, 0.2, 1.0), (0, 0, 0), transmittance=0.5,
                               refraction_index=1.0))                                       # bluish glass
    floor = quad((0, 0, 0), (3, 0, 0), (0, 0, -3))
    glass = quad((0, 1, 0), (0.5, 0, 0), (0, 0, -0.5))
    tris = np.concatenate([floor, glass])
    flags = np.array([0, 0, flag, flag])
    d.set_static(TriangleSet(tris, material=np.array([1, 1, 2, 2]), flags=flags))
    img = d.render().astype(int)
    x, y = project(d.camera, w, h, (0.1, 0, 0.1))      # in the glass' shadow
    xl, yl = project(d.camera, w, h, (1.5, 0, 0.5))   # lit floor
    return img[y, x], img[yl, xl], d


def test_light_through_a_transmissive_quad_is_tinted():
    shadow, lit, d = _shadow_scene(FLAG_TRANSMITTANCE_SHADOW)
    assert lit.min() > 150
    # transmit record t^(5 - 4 diffuse): r, g = 0.5^4.2 ~ 0.05, b = 0.5
    assert shadow[2] > 100 and shadow[0] < 40 and shadow[1] < 40, shadow
    assert d.report()["ray_count_1"] > 0


def test_opaque_and_grey_shadows():
    shadow, lit, _ = _shadow_scene(0)                  # flag off: the occluder is opaque
    assert shadow.max() <= 16 and lit.min() > 150
    shadow, _, _ = _shadow_scene(FLAG_TRANSMITTANCE_SHADOW, color_shadow=False)
    assert abs(shadow[0] - shadow[2]) <= 2 and 90 < shadow[0] < 160   # grey: t = 0.5 everywhere


def test_texture_only_quad_shows_its_texels():
    w = h = 32
    dev, hal = device_hal()
    d = Driver(hal, w, h)
    d.options.shadow = True
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, size=(16, 16, 4), dtype=np.uint8)
    img[..., 3] = 16
    tex_addr = 12 << 20
    hal.write_mem(tex_addr, tiled_words([img]))
    d.camera = camera((0, 0, 1), (0, 0, 0), w, h, fov_y=90.0, near=0.5)
    d.set_material(1, Material((0, 0, 0), (0, 0, 0), (0, 0, 0), texture=texword(tex_addr >> 12, 4, 4)))
    d.set_static(TriangleSet(quad((0, 0, 0), (1, 0, 0), (0, 1, 0)), material=np.ones(2, int),
                             uvs=quad_uv(), flags=np.full(2, FLAG_TEXTURE_ONLY)))
    out = d.render().astype(int)
    rep = d.report()
    assert rep["texel_fetches"] > 0 and rep["ray_count_1"] == 0   # no light, no shadow ray
    for x, y in ((5, 7), (16, 16), (27, 3), (2, 30)):
        u = (x + 0.5) / w
        v = 1.0 - (y + 0.5) / h        # uv (0, 0) at the bottom-left corner of the quad
        want = formula(img, u, v)[:3]
        assert np.all(np.abs(out[y, x] - np.minimum(want, 255)) <= 2), (x, y, out[y, x], want)
