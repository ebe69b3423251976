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
