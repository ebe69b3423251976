"""Programming Guide 6.5 a, "Phong Shading": three spheres with different materials.

Three unit spheres (the guide's ``sphere.h``, 2880 vertices, drawn every frame as dynamic
objects) on a yellow floor quad (the static scene), one point light at (-5, 5, 8) with
diffuse (0.2, 0.3, 0.4) and specular (1, 1, 1): cyan on the right (material 0), magenta on
the left (material 1) and yellow in the middle (material 2), each lit from the upper left
and casting its shadow onto the floor. Grey background, depth bounce 14. The vendor's
program line by line; material 3 is made and not used, as in the guide.

The guide's materials set RC_SPECULAR and RC_SHININESS but no RC_SPECULAR_LEVEL, which the
hardware needs for a highlight (it is 0 by default): the spheres show no highlights, as
on the vendor's stack. Writes out/guide_6_5_phong_<frame>.png.

    python -m examples.guide_6_5_phong [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

from .assets import sphere_mesh

g_SphereVertices, g_SphereNormals = sphere_mesh()
SIZEOF_POS = 12  # sizeof(struct Pos): three floats


class Tutorial(RCFramework):
    title = "Programming Guide - Phong Shading"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0
        self.m_staticMaterial = 0
        self.m_bindName = [0, 0, 0, 0]

    def _material(self, index, diffuse, specular, exponent) -> None:
        self.m_bindName[index] = rcGenMaterials(1)[0]
        rcBindMaterial(self.m_bindName[index])
        ambient = [0, 0, 0, 0]
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, ambient)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, diffuse)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, specular)
        rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, exponent)
        rcDisable(RC_TEXTURE_2D)

    def on_initialize(self) -> bool:
        rcSceneAllInit()
        rcDepthBounce(14)
        rcClearColor(0.5, 0.5, 0.5, 1.0)
        rcViewport(0, 0, self.Width(), self.Height())
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcuPerspective(30, self.Width() / self.Height(), 10, 10000)
        rcuLookAt(0, 0, 8, 0, 0, 0, 0, 1, 0)
        # Light Setting
        rcEnable(RC_LIGHTING)
        rcEnable(RC_LIGHT0)
        rcLightfv(RC_LIGHT0, RC_POSITION, [-5, 5, 8, 1])
        rcLightfv(RC_LIGHT0, RC_AMBIENT, [0, 0, 0, 0])
        rcLightfv(RC_LIGHT0, RC_DIFFUSE, [0.2, 0.3, 0.4, 0])
        rcLightfv(RC_LIGHT0, RC_SPECULAR, [1, 1, 1, 0])
        # Material Setting
        self._material(0, [0, 1, 1, 0], [1, 0, 0, 0], 10)
        self._material(1, [1, 0, 1, 0], [0, 1, 0, 0], 20)
        self._material(2, [1, 1, 0, 0], [0, 0, 1, 0], 30)
        self._material(3, [0, 1, 1, 0], [0, 0, 0, 0], 20)
        # Static Scene
        galaxyV = np.array([-1, 0, -1,
                            1, 0, -1,
                            1, 0, 1,
                            -1, 0, 1], dtype=np.float32)
        galaxyT = np.array([0, 0,
                            1, 0,
                            1, 1,
                            0, 1], dtype=np.float32)
        self.m_staticMaterial = rcGenMaterials(1)[0]
        rcBindMaterial(self.m_staticMaterial)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, [0, 0, 0, 0])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [1, 1, 0, 0])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, [0, 0, 0, 0])
        rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, 10)
        rcDisable(RC_TEXTURE_2D)
        rcStaticSceneBegin()
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, galaxyV)
        rcTexCoordPointer(2, RC_FLOAT, 0, galaxyT)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcTranslatef(0.0, -1, -10)
        rcScalef(8, 1, 10)
        rcDrawArrays(RC_QUADS, 0, 4)
        rcDisableClientState(RC_VERTEX_ARRAY)
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
        rcStaticSceneEnd()
        return True

    def on_draw(self) -> bool:
        self.i += 1  # 3 times loop with each color.
        if self.is_test_mode() and self.i > 3:
            return False
        n = len(g_SphereVertices)  # sizeof(g_SphereVertices) / sizeof(Pos)
        rcClear(RC_COLOR_BUFFER_BIT | RC_DEPTH_BUFFER_BIT)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcTranslatef(0.0, 0, -7.0)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_NORMAL_ARRAY)
        rcVertexPointer(3, RC_FLOAT, SIZEOF_POS, g_SphereVertices)
        rcNormalPointer(RC_FLOAT, 0, g_SphereNormals)
        rcPushMatrix()
        rcBindMaterial(self.m_bindName[0])
        rcTranslatef(2, 0, 0)
        rcDrawArrays(RC_TRIANGLES, 0, n)
        rcPopMatrix()
        rcPushMatrix()
        rcBindMaterial(self.m_bindName[1])
        rcTranslatef(-2, 0, 0)
        rcDrawArrays(RC_TRIANGLES, 0, n)
        rcPopMatrix()
        rcBindMaterial(self.m_bindName[2])
        rcDrawArrays(RC_TRIANGLES, 0, n)
        rcDisableClientState(RC_VERTEX_ARRAY)
        rcDisableClientState(RC_NORMAL_ARRAY)
        return True


if __name__ == "__main__":
    Tutorial.main()
