"""Programming Guide 6.5 c, "Refraction": a transmitting quad in front of a triangle.

A large textured triangle (red-pink material, the guide's ``texture0.bmp``, here
``assets.checker_f`` with rcTextureAlpha(128)) at z = -10 and a blue quad with
transmittance 0.5 at z = -5 (both in the static scene), seen from (-3, 0, 0) towards
(0, 0, -8) with a 70 degree perspective on a brown background. Through the quad the
triangle and the background show at half weight, tinted by the quad's blue; each frame
the quad's refractive index grows by 0.1 (1.0, 1.1, 1.2: material changes reach the
static scene, as materials are global), which bends what is seen through it. No light
is set: the default light. The vendor's program line by line; g_refractionIndex2 and
material 2 are set and not drawn, as in the guide. Writes out/guide_6_5_refraction_<frame>.png.

    python -m examples.guide_6_5_refraction [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

from .assets import bmp_rows, checker_f

MATERIAL_TRIANGLE, MATERIAL_REFRACTION1, MATERIAL_REFRACTION2 = 0, 1, 2


def DIBImageLoad(image: np.ndarray):  # noqa: N802 (the guide's name)
    """The guide's BMP loader: (sizeX, sizeY, data) with the rows bottom first."""
    return image.shape[1], image.shape[0], bmp_rows(image)


class Tutorial(RCFramework):
    title = "Programming Guide - Refraction"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0
        self.g_refractionIndex1 = 1.0
        self.g_refractionIndex2 = 1.0
        self.g_textureName = None
        self.g_MaterialArray = [0, 0, 0]

    def GenTexture(self) -> None:  # noqa: N802
        sizeX, sizeY, data = DIBImageLoad(checker_f(128))  # "texture0.bmp"
        self.g_textureName = rcGenTextures(1)
        rcBindTexture(RC_TEXTURE_2D, self.g_textureName[0])
        rcTextureAlpha(128)
        rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, sizeX, sizeY, 0, RC_RGB, RC_UNSIGNED_BYTE, data)

    def GenMaterial(self) -> None:  # noqa: N802
        transmittance = [0.5, 0.5, 0.5]
        color = [[0.8, 0.3, 0.4, 0.0],
                 [0.2, 0.4, 0.8, 0.0],
                 [0.4, 0.8, 0.2, 0.0]]
        self.g_MaterialArray = rcGenMaterials(3)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_TRIANGLE])
        rcDisable(RC_TEXTURE_2D)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color[MATERIAL_TRIANGLE])
        rcBindMaterial(self.g_MaterialArray[MATERIAL_REFRACTION1])
        rcDisable(RC_TEXTURE_2D)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color[MATERIAL_REFRACTION1])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_TRANSMITTANCE, transmittance)
        rcMaterialf(RC_FRONT_AND_BACK, RC_REFRACTION_INDEX, self.g_refractionIndex1)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_REFRACTION2])
        rcDisable(RC_TEXTURE_2D)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color[MATERIAL_REFRACTION2])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_TRANSMITTANCE, transmittance)
        rcMaterialf(RC_FRONT_AND_BACK, RC_REFRACTION_INDEX, self.g_refractionIndex2)

    def RenderTriangle(self) -> None:  # noqa: N802
        TriangleVertices = np.array([[0.0, 0.707, 0.0],
                                     [-1.0, -0.707, 0.0],
                                     [1.0, -0.707, 0.0]], dtype=np.float32)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, TriangleVertices)
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        TexIndex = np.array([[0.5, 0.0],
                             [0.0, 1.0],
                             [1.0, 1.0]], dtype=np.float32)
        rcTexCoordPointer(2, RC_FLOAT, 0, TexIndex)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcBindMaterial(self.g_MaterialArray[MATERIAL_TRIANGLE])
        rcEnable(RC_TEXTURE_2D)
        rcBindTexture(RC_TEXTURE_2D, self.g_textureName[0])
        rcPushMatrix()
        rcTranslatef(0, 0, -10)
        rcScalef(3, 3, 3)
        rcDrawArrays(RC_TRIANGLES, 0, 3)
        rcPopMatrix()
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
        rcBindMaterial(0)
        rcBindTexture(RC_TEXTURE_2D, 0)
        rcDisable(RC_TEXTURE_2D)
        rcDisableClientState(RC_VERTEX_ARRAY)

    def RenderRefraction(self) -> None:  # noqa: N802
        QuadVertices = np.array([[2.0, -2.0, 0.0],
                                 [2.0, 2.0, 0.0],
                                 [-2.0, 2.0, 0.0],
                                 [-2.0, -2.0, 0.0]], dtype=np.float32)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, QuadVertices)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcPushMatrix()
        rcTranslatef(0, 0, -5)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_REFRACTION1])
        rcMaterialf(RC_FRONT_AND_BACK, RC_REFRACTION_INDEX, self.g_refractionIndex1)
        rcDrawArrays(RC_QUADS, 0, 4)
        rcPopMatrix()
        rcDisableClientState(RC_VERTEX_ARRAY)

    def RefreshRefraction(self) -> None:  # noqa: N802
        rcBindMaterial(self.g_MaterialArray[MATERIAL_REFRACTION1])
        rcMaterialf(RC_FRONT_AND_BACK, RC_REFRACTION_INDEX, self.g_refractionIndex1)

    def StaticSceneDraw(self) -> None:  # noqa: N802
        rcStaticSceneBegin()
        self.RenderTriangle()
        self.RenderRefraction()
        rcStaticSceneEnd()

    def DynamicSceneDraw(self) -> None:  # noqa: N802
        self.RefreshRefraction()

    def on_initialize(self) -> bool:
        self.GenTexture()
        self.GenMaterial()
        rcSceneAllInit()
        rcClearColor(0.4, 0.3, 0.2, 0.0)
        rcViewport(0, 0, self.Width(), self.Height())
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcuPerspective(70.0, self.Width() / self.Height(), 1.0, 500.0)
        rcuLookAt(-3, 0, 0, 0, 0, -8, 0, 1, 0)
        self.StaticSceneDraw()
        return True

    def on_draw(self) -> bool:
        self.i += 1  # 3 times loop with each color.
        if self.is_test_mode() and self.i > 3:
            return False
        self.DynamicSceneDraw()
        self.g_refractionIndex1 += 0.1
        self.g_refractionIndex2 -= 0.1
        return True


if __name__ == "__main__":
    Tutorial.main()
