"""Programming Guide 6.5 b, "Reflection": a mirror shows the rotating triangle.

A blue frame quad with a smaller mirror quad just in front of it (the static scene, at
z = -10) and a textured green triangle at z = -5 between them and the eye, drawn every
frame as a dynamic object rotating about y by 10 degrees per frame. The eye at (-3, 0, 0)
looks at (0, 0, -8), so the mirror shows the triangle's back from another angle. The
texture is the guide's ``triangle.bmp`` (here ``assets.checker_f``, uploaded with
rcTextureAlpha(128) as in the guide). No light is set: the default light.

The guide treats RC_REFLECTION as an RGB reflectance; the real SDK reads one scalar and the
hardware tints a reflection by the material's specular colour (ALGORITHMS.md 6.6). The
guide's materials are copies of material 0, whose specular is (0, 0, 0), so with the
guide's calls alone the mirror would reflect nothing. The port therefore gives the mirror
the guide's reflectance colour as its specular colour (one added call, marked below); see
REFLECTION_NOTE and docs/api.md. Writes out/guide_6_5_reflection_<frame>.png.

    python -m examples.guide_6_5_reflection [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

from .assets import bmp_rows, checker_f

MATERIAL_FRAME, MATERIAL_MIRROR, MATERIAL_TRIANGLE = 0, 1, 2

REFLECTION_NOTE = """\
Deviation from the guide's code: the mirror material is a copy of material 0, whose
specular colour is (0, 0, 0) (rcColor4f(1, 1, 1, 1) at context creation zeroes it);
RC_REFLECTION takes one scalar and the device's reflection weight is reflectance x
specular_rgb, so the port sets RC_SPECULAR to the guide's RGB reflectance."""


def DIBImageLoad(image: np.ndarray):  # noqa: N802 (the guide's name)
    """The guide's BMP loader: (sizeX, sizeY, data) with the rows bottom first."""
    return image.shape[1], image.shape[0], bmp_rows(image)


class Tutorial(RCFramework):
    title = "Programming Guide - Reflection"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0
        self.m_Angle = 0.0
        self.g_textureName = None
        self.g_MaterialArray = [0, 0, 0]

    def GenTexture(self) -> None:  # noqa: N802
        sizeX, sizeY, data = DIBImageLoad(checker_f(128))  # "triangle.bmp"
        self.g_textureName = rcGenTextures(1)
        rcBindTexture(RC_TEXTURE_2D, self.g_textureName[0])
        rcTextureAlpha(128)
        rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, sizeX, sizeY, 0, RC_RGB, RC_UNSIGNED_BYTE, data)

    def GenMaterial(self) -> None:  # noqa: N802
        Reflectance = [1.0, 1.0, 1.0]
        NotReflectance = [0, 0, 0]
        color = [[0.2, 0.4, 0.8, 0.0],
                 [0.0, 0.8, 0.4, 0.0],
                 [0.0, 1.0, 0.0, 0.0]]
        self.g_MaterialArray = rcGenMaterials(3)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_FRAME])
        rcDisable(RC_TEXTURE_2D)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color[MATERIAL_FRAME])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_REFLECTION, NotReflectance)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_MIRROR])
        rcDisable(RC_TEXTURE_2D)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color[MATERIAL_MIRROR])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_REFLECTION, Reflectance)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, Reflectance)  # added: REFLECTION_NOTE
        rcBindMaterial(self.g_MaterialArray[MATERIAL_TRIANGLE])
        rcDisable(RC_TEXTURE_2D)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color[MATERIAL_TRIANGLE])
        ambient = [0.8, 0.8, 0.8, 0]
        diffuse = [0.2, 0.2, 0, 0]
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, ambient)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, diffuse)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_REFLECTION, NotReflectance)

    def RenderMirror(self) -> None:  # noqa: N802
        QuadVertices = np.array([[2.0, -2.0, 0.0],
                                 [2.0, 2.0, 0.0],
                                 [-2.0, 2.0, 0.0],
                                 [-2.0, -2.0, 0.0]], dtype=np.float32)
        rcDisable(RC_TEXTURE_2D)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcVertexPointer(3, RC_FLOAT, 0, QuadVertices)
        rcPushMatrix()
        rcTranslatef(0, 0, -10)
        rcScalef(2, 2, 2)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_FRAME])
        rcDrawArrays(RC_QUADS, 0, 4)
        rcPopMatrix()
        # mirror
        rcPushMatrix()
        rcTranslatef(0, 0, -9.999)
        rcScalef(1.7, 1.7, 1.7)
        rcBindMaterial(self.g_MaterialArray[MATERIAL_MIRROR])
        rcDrawArrays(RC_QUADS, 0, 4)
        rcPopMatrix()
        rcDisableClientState(RC_VERTEX_ARRAY)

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
        rcBindMaterial(self.g_MaterialArray[MATERIAL_TRIANGLE])
        rcEnable(RC_TEXTURE_2D)
        rcBindTexture(RC_TEXTURE_2D, self.g_textureName[0])
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcPushMatrix()
        rcTranslatef(0, 0, -5)
        rcRotatef(self.m_Angle, 0, 1, 0)
        rcDrawArrays(RC_TRIANGLES, 0, 3)
        rcPopMatrix()
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
        rcBindMaterial(0)
        rcBindTexture(RC_TEXTURE_2D, 0)
        rcDisable(RC_TEXTURE_2D)
        rcDisableClientState(RC_VERTEX_ARRAY)

    def StaticSceneDraw(self) -> None:  # noqa: N802
        rcStaticSceneBegin()
        self.RenderMirror()
        rcStaticSceneEnd()

    def DynamicSceneDraw(self) -> None:  # noqa: N802
        self.RenderTriangle()

    def on_initialize(self) -> bool:
        self.GenTexture()
        self.GenMaterial()
        rcSceneAllInit()
        rcClearColor(0.2, 0.2, 0.2, 1.0)
        rcViewport(0, 0, self.Width(), self.Height())
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcuPerspective(60.0, self.Width() / self.Height(), 1.0, 500.0)
        rcuLookAt(-3, 0, 0, 0, 0, -8, 0, 1, 0)
        self.StaticSceneDraw()
        return True

    def on_draw(self) -> bool:
        self.i += 1  # 3 times loop with each color.
        if self.is_test_mode() and self.i > 3:
            return False
        self.DynamicSceneDraw()
        self.m_Angle += 10.0
        return True


if __name__ == "__main__":
    Tutorial.main()
