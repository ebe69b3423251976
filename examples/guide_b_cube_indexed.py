"""Programming Guide appendix B, "Cube Object", index mode: a textured cube from 8 vertices.

Six quads drawn every frame with rcDrawElements(RC_TRIANGLE_FAN, 4, RC_UNSIGNED_BYTE,
&g_cubeIndices[4 * k]) over the guide's 8 shared vertices and their 8 texture
coordinates, each face with its own material and texture (``assets.cube_faces``: the
guide's Blender and Coffeematic and four more, colours with the digits 1..6), at z = -6
behind a frustum of 60 degrees (rcFrustumf(-0.962, 0.962, -0.577, 0.577, 1, 100)) on
black. No light is set: the default light at the viewpoint. The front face (quad 0)
shows texture 1 upright; with only 8 texture coordinates for 24 face corners, the top,
bottom and side quads (2..5) have all their coordinates on one edge of the image and
show its border colour, as the guide's data gives (the sequential mode,
``guide_b_cube_sequential``, repeats vertices to give every face the whole image).

The guide prints the initialisation, the texture load and the draws of quads 0 and 1; it
says "six textures are used in all sides of the cube", so the port draws all six quads
the same way, makes the six materials (MaterialIDs, not printed) with rcGenMaterials, and
turns the cube by g_fSpinY = -20 about x and g_fSpinZ = 30 (+10 each frame) about y,
the angles the vendor's sample takes from the mouse. Writes
out/guide_b_cube_indexed_<frame>.png.

    python -m examples.guide_b_cube_indexed [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

from .assets import bmp_rows, cube_faces

Blender, Coffeematic, Toaster, Kettle, Mixer, Grinder = range(6)

g_cubePos_indexed = np.array([
    [-1.0, -1.0, 1.0],   # 0
    [1.0, -1.0, 1.0],    # 1
    [1.0, 1.0, 1.0],     # 2
    [-1.0, 1.0, 1.0],    # 3
    [-1.0, -1.0, -1.0],  # 4
    [-1.0, 1.0, -1.0],   # 5
    [1.0, 1.0, -1.0],    # 6
    [1.0, -1.0, -1.0],   # 7
], dtype=np.float32)

g_cubeTexcoord_indexed = np.array([
    [0.0, 0.0],  # 0
    [1.0, 0.0],  # 1
    [1.0, 1.0],  # 2
    [0.0, 1.0],  # 3
    [0.0, 0.0],  # 4
    [0.0, 1.0],  # 5
    [1.0, 1.0],  # 6
    [1.0, 0.0],  # 7
], dtype=np.float32)

g_cubeIndices = np.array([
    0, 1, 2, 3,  # Quad 0
    4, 5, 6, 7,  # Quad 1
    5, 3, 2, 6,  # Quad 2
    4, 7, 1, 0,  # Quad 3
    7, 6, 2, 1,  # Quad 4
    4, 0, 3, 5,  # Quad 5
], dtype=np.uint8)

# sequential mode: every quad's four vertices repeated (the guide's g_cubePos)
g_cubePos = g_cubePos_indexed[g_cubeIndices]
# its texture coordinates (g_cubeTexs, not printed in the guide): on every quad the whole
# image, upright seen from outside (up = +y on the four sides, towards -z on the top and
# +z on the bottom)


def _upright_texcoords(quads: np.ndarray) -> np.ndarray:
    out = []
    for q in quads.reshape(-1, 4, 3):
        n = np.cross(q[1] - q[0], q[2] - q[0])
        n /= np.linalg.norm(n)
        up = np.array([0.0, 1.0, 0.0]) if abs(n[1]) < 0.5 else np.array([0.0, 0.0, -n[1]])
        right = np.cross(up, n)
        out += [((p @ right + 1) / 2, (p @ up + 1) / 2) for p in q]
    return np.array(out, dtype=np.float32)


g_cubeTexs = _upright_texcoords(g_cubePos)

def DIBImageLoad(image: np.ndarray):  # noqa: N802 (the guide's loader)
    """(sizeX, sizeY, data) with the rows bottom first, as a BMP file holds them."""
    return image.shape[1], image.shape[0], bmp_rows(image)


class Tutorial(RCFramework):
    title = "Programming Guide - Cube (index mode)"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0
        self.g_fSpinY = -20.0
        self.g_fSpinZ = 30.0
        self.TextureArray = [0] * 6
        self.MaterialIDs = [0] * 6

    def on_initialize(self) -> bool:
        # a. Scene Initialization
        rcSceneAllInit()
        rcClearColor(0.0, 0.0, 0.0, 1.0)
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcFrustumf(-0.9622504483, 0.9622504483, -0.577350269, 0.577350269, 1, 100)
        rcuLookAt(0, 0, 1, 0, 0, 0, 0, 1, 0)
        # b. Texture Load
        pBitmap = [DIBImageLoad(face) for face in cube_faces(64)]
        self.TextureArray = rcGenTextures(6)
        for k in range(6):
            sizeX, sizeY, data = pBitmap[k]
            rcBindTexture(RC_TEXTURE_2D, self.TextureArray[k])
            rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, sizeX, sizeY, 0, RC_RGB, RC_UNSIGNED_BYTE, data)
        self.MaterialIDs = rcGenMaterials(6)
        return True

    def use_face(self, k: int) -> None:
        rcBindMaterial(self.MaterialIDs[k])
        rcEnable(RC_TEXTURE_2D)
        rcBindTexture(RC_TEXTURE_2D, self.TextureArray[k])

    def DrawCube(self) -> None:  # noqa: N802 -- c. Model, index mode
        rcVertexPointer(3, RC_FLOAT, 0, g_cubePos_indexed)
        rcTexCoordPointer(2, RC_FLOAT, 0, g_cubeTexcoord_indexed)
        for k in range(6):
            self.use_face(k)
            rcDrawElements(RC_TRIANGLE_FAN, 4, RC_UNSIGNED_BYTE, g_cubeIndices[4 * k:])

    def on_draw(self) -> bool:
        self.i += 1
        if self.is_test_mode() and self.i > 3:
            return False
        # d. Scene Rendering
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcTranslatef(0.0, 0.0, -6.0)
        rcRotatef(-self.g_fSpinY, 1.0, 0.0, 0.0)
        rcRotatef(-self.g_fSpinZ, 0.0, 1.0, 0.0)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        self.DrawCube()
        rcDisableClientState(RC_VERTEX_ARRAY)
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
        self.g_fSpinZ += 10.0  # the vendor's sample turns the cube with the mouse
        return True


if __name__ == "__main__":
    Tutorial.main()
