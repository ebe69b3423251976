"""The few effects that must be seen in pixels: textures through a material slot, user
lights, the per-primitive texture-only flag, and static + dynamic geometry together."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context

QUAD = np.array([-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0], np.float32)
UV = np.array([0, 0, 1, 0, 1, 1, 0, 1], np.float32)


@pytest.fixture
def rctx():
    with Context(64, 64) as c:
        rcuLookAt(0, 0, 2, 0, 0, 0, 0, 1, 0)
        rcuPerspective(60, 1, 0.1, 10)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, QUAD)
        yield c


def frame():
    rcFinish()
    assert rcGetError() == RC_NO_ERROR
    return rcReadPixels(0, 0, 64, 64, RC_RGB, RC_UNSIGNED_BYTE).astype(int)


def test_texture_replaces_the_material_colour(rctx):
    tex = np.zeros((16, 16, 3), np.uint8)
    tex[:, :8] = [255, 0, 0]
    tex[:, 8:] = [0, 0, 255]
    rcBindTexture(RC_TEXTURE_2D, 1)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, tex)
    rcEnable(RC_TEXTURE_2D)
    rcEnable(RC_USE_TEXTURE_ONLY)
    rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
    rcTexCoordPointer(2, RC_FLOAT, 0, UV)
    rcDrawArrays(RC_QUADS, 0, 4)
    img = frame()
    assert rctx.last_frame.materials[0].texture >> 31 == 1
    assert img[32, 20].tolist() == [255, 0, 0] and img[32, 44].tolist() == [0, 0, 255]
    assert img[1, 1].tolist() == [0, 0, 0]


def test_user_light_colours_the_surface(rctx):
    rcDisable(RC_USE_SHADOW)
    rcEnable(RC_LIGHTING)
    rcEnable(RC_LIGHT0)
    rcLightfv(RC_LIGHT0, RC_AMBIENT, [0, 0, 0, 1])
    rcLightfv(RC_LIGHT0, RC_DIFFUSE, [1, 0, 0, 1])
    rcLightfv(RC_LIGHT0, RC_POSITION, [0, 0, 5, 1])
    rcDrawArrays(RC_QUADS, 0, 4)
    img = frame()
    c = img[32, 32]
    assert c[0] > 200 and c[1] < 10 and c[2] < 10
    rcDisable(RC_LIGHTING)                 # the default light: ambient 1 x white material
    rcDrawArrays(RC_QUADS, 0, 4)
    assert frame()[32, 32].tolist() == [255, 255, 255]


def test_static_and_dynamic_together(rctx):
    rcStaticSceneBegin()
    rcColor4f(0, 1, 0, 1)
    rcScalef(0.5, 0.5, 1)
    rcTranslatef(-1, 0, 0)
    rcDrawArrays(RC_QUADS, 0, 4)           # left half, green
    rcStaticSceneEnd()
    for _ in range(2):
        rcBindMaterial(1)
        rcColor4f(0, 0, 1, 1)
        rcScalef(0.5, 0.5, 1)
        rcTranslatef(1, 0, 0)
        rcDrawArrays(RC_QUADS, 0, 4)       # right half, blue, re-drawn every frame
        img = frame()
        assert img[32, 20].tolist() == [0, 255, 0] and img[32, 44].tolist() == [0, 0, 255]
        rcBindMaterial(0)
    img = frame()                          # no dynamic draw: only the static quad
    assert img[32, 20].tolist() == [0, 255, 0] and img[32, 44].tolist() == [0, 0, 0]
