"""Reflection and transmission seen through the whole stack from rc* calls, against pixel
values worked out by hand from DESIGN.md 5 (colour += (1 - t) AD W + S W; reflection child
W * reflectance * specular; refraction child W * t; ambient never shadowed)."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context

W, H = 160, 120
F = (H / 2) / np.tan(np.radians(30))   # focal length in pixels of a 60 degree vertical view


def pixel_of(p, eye_z=5.0):
    """Column and row of a world point seen from (0, 0, eye_z) looking down -z."""
    x, y, z = p
    d = eye_z - z
    return int(W / 2 + x / d * F), int(H / 2 - y / d * F)


def material(name, ambient, diffuse=(0, 0, 0), specular=(0, 0, 0), reflection=0.0,
             transmittance=0.0):
    rcBindMaterial(name)
    rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, [*ambient, 0])
    rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [*diffuse, 0])
    rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, [*specular, 0])
    rcMaterialf(RC_FRONT_AND_BACK, RC_REFLECTION, reflection)
    rcMaterialf(RC_FRONT_AND_BACK, RC_TRANSMITTANCE, transmittance)


def draw(name, vertices, mode=RC_TRIANGLES):
    v = np.asarray(vertices, np.float32)
    rcBindMaterial(name)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, v)
    rcDrawArrays(mode, 0, len(v))


def camera():
    rcViewport(0, 0, W, H)
    rcuPerspective(60.0, W / H, 0.1, 100.0)
    rcuLookAt(0, 0, 5, 0, 0, 0, 0, 1, 0)


def render():
    rcFinish()
    assert rcGetError() == RC_NO_ERROR
    return rcReadPixels(0, 0, W, H, RC_RGB, RC_UNSIGNED_BYTE).astype(int)


@pytest.mark.parametrize("with_triangle", [True, False])
def test_a_mirror_floor_shows_the_triangle_at_its_mirrored_position(with_triangle):
    with Context(W, H):
        camera()
        rcClearColor(0, 0, 0, 1)
        material(1, ambient=(0.1, 0.1, 0.1), specular=(1, 1, 1), reflection=1.0)  # mirror
        material(2, ambient=(1, 0, 0))                                            # red
        draw(1, [(-10, -1, -10), (10, -1, -10), (10, -1, 5), (-10, -1, 5)], RC_QUADS)
        if with_triangle:
            draw(2, [(-0.5, 0, 0), (0.5, 0, 0), (0, 1, 0)])
        img = render()
    cx, cy = pixel_of((0, -1 - 1 / 3 - 1, 0))     # the centroid mirrored in y = -1
    far = pixel_of((1.5, -1, 1))                    # floor that reflects only empty space
    if with_triangle:
        # mirror local 0.1 + the red triangle with weight 1 * reflectance * specular
        assert tuple(img[cy, cx]) == (255, 25, 25)
        tx, ty = pixel_of((0, 1 / 3, 0))
        assert tuple(img[ty, tx]) == (255, 0, 0)    # the triangle itself
    else:
        assert tuple(img[cy, cx]) == (25, 25, 25)
    assert tuple(img[far[1], far[0]]) == (25, 25, 25)   # 0.1 + black background


def test_a_transmissive_quad_tints_what_is_behind_it():
    with Context(W, H):
        camera()
        rcClearColor(0, 0, 0, 1)
        material(1, ambient=(1, 1, 1))                                  # white wall
        material(2, ambient=(0, 0, 1), transmittance=0.5)               # blue glass, eta 1
        draw(1, [(-6, -6, -2), (6, -6, -2), (6, 6, -2), (-6, 6, -2)], RC_QUADS)
        draw(2, [(-4, -4, 0), (0, -4, 0), (0, 4, 0), (-4, 4, 0)], RC_QUADS)
        img = render()
    lx, ly = pixel_of((-1, 0.5, 0))
    rx, ry = pixel_of((1, 0.5, -2))
    # (1 - 0.5) * blue local + 0.5 * the white wall seen through the glass
    assert tuple(img[ly, lx]) == (128, 128, 255)
    assert tuple(img[ry, rx]) == (255, 255, 255)


def test_phong_sphere_is_lit_where_its_normal_faces_the_light():
    from examples.assets import sphere_mesh
    v, n = sphere_mesh()
    light = np.array([-5.0, 5.0, 8.0])
    with Context(W, H):
        camera()
        rcClearColor(0, 0, 0, 1)
        rcEnable(RC_LIGHTING)
        rcEnable(RC_LIGHT0)
        rcLightfv(RC_LIGHT0, RC_POSITION, [*light, 1])
        rcLightfv(RC_LIGHT0, RC_AMBIENT, [0, 0, 0, 0])
        rcLightfv(RC_LIGHT0, RC_DIFFUSE, [1, 1, 1, 0])
        rcLightfv(RC_LIGHT0, RC_SPECULAR, [1, 1, 1, 0])
        material(1, ambient=(0, 0, 0), diffuse=(0.5, 0.5, 0.5), specular=(0.4, 0.4, 0.4))
        rcMaterialf(RC_FRONT_AND_BACK, RC_SPECULAR_LEVEL, 1.0)
        rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, 40.0)
        rcBindMaterial(1)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_NORMAL_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, np.asarray(v, np.float32))
        rcNormalPointer(RC_FLOAT, 0, np.asarray(n, np.float32))
        rcDrawArrays(RC_TRIANGLES, 0, len(v))
        img = render()
    # the unit sphere at the origin: brightness follows n.l of the point each pixel sees
    lum = img.sum(axis=2)
    toward = light / np.linalg.norm(light)
    lit = pixel_of(0.8 * toward + [0, 0, 0])            # on the side facing the light
    dark = pixel_of(-0.8 * toward * [1, 1, -1])          # front side, facing away from it
    assert lum[lit[1], lit[0]] > lum[dark[1], dark[0]] + 200
    # the highlight: the brightest pixel is where 0.5 n.l + 0.4 n.l (r.v)^40 peaks on the
    # sphere (DESIGN 5: specular carries an extra n.l), found here by brute force
    g = np.random.default_rng(0).normal(size=(200000, 3))
    p = g / np.linalg.norm(g, axis=1, keepdims=True)
    p = p[p[:, 2] > 0]
    lv = light - p
    lv /= np.linalg.norm(lv, axis=1, keepdims=True)
    ev = np.array([0, 0, 5.0]) - p
    ev /= np.linalg.norm(ev, axis=1, keepdims=True)
    ndl = np.clip((p * lv).sum(axis=1), 0, None)
    r = 2 * ndl[:, None] * p - lv
    rv = np.clip((r * ev).sum(axis=1), 0, None)
    peak = p[np.argmax(0.5 * ndl + 0.4 * ndl * rv ** 40)]
    hx, hy = pixel_of(peak)
    by, bx = np.unravel_index(np.argmax(lum), lum.shape)
    assert abs(bx - hx) <= 2 and abs(by - hy) <= 2, ((bx, by), (hx, hy))
