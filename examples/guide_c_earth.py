"""Programming Guide appendix C, "Earth Example": a textured Earth lit by a moving light.

The Earth (the guide's ``earth.h``, 2880 vertices, with normals and texture coordinates;
here ``assets.earth_mesh`` and the map ``assets.earth_map``) drawn every frame at z = -7,
tilted (35 degrees about y, 15 about x, -90 about z, so that its north pole points up),
in front of a galaxy quad drawn with RC_USE_TEXTURE_ONLY in the static scene (a self-lit
background). One point light (diffuse and specular white, no ambient) at
(-17.8, 0.35, 8.77) is turned about y by g_turn degrees (35, 40, 45, ...: 5 more each
frame) before rcLightfv, so the lit half of the Earth moves from frame to frame; the
side away from the light is black (no ambient). Depth bounce 14, camera at the origin
looking down -z with a 30 degree perspective. The vendor's program line by line.
Writes out/guide_c_earth_<frame>.png.

    python -m examples.guide_c_earth [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

from .assets import bmp_rows, earth_map, earth_mesh, galaxy_map

g_EarthVertices, g_EarthNormals, g_EarthTexCoords = earth_mesh()
SIZEOF_POS = 12  # sizeof(struct Pos)

Galaxy, Earth = 0, 1
Light_Position = [-17.802584, 0.353599, 8.770458, 1]
Light_Ambient = [0, 0, 0]
Light_Diffuse = [1, 1, 1]
Light_Specular = [1, 1, 1]


def DIBImageLoad(image: np.ndarray):  # noqa: N802 (the guide's name)
    """The guide's BMP loader: (sizeX, sizeY, data) with the rows bottom first."""
    return image.shape[1], image.shape[0], bmp_rows(image)


class Tutorial(RCFramework):
    title = "Programming Guide - Earth Example"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0
        self.g_turn = 35
        self.TextureArray = [0, 0]
        self.MaterialIDs = [0, 0]

    def Load(self):  # noqa: N802
        return [DIBImageLoad(galaxy_map()),   # "./scenedata/Guide_Earth/Galaxy.bmp"
                DIBImageLoad(earth_map())]    # "./scenedata/Guide_Earth/Earth.bmp"

    def CreateTexture(self) -> None:  # noqa: N802
        pBitmap = self.Load()
        self.TextureArray = rcGenTextures(2)
        rcBindTexture(RC_TEXTURE_2D, self.TextureArray[Galaxy])
        sx, sy, data = pBitmap[Galaxy]
        rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, sx, sy, 0, RC_RGB, RC_UNSIGNED_BYTE, data)
        rcBindTexture(RC_TEXTURE_2D, self.TextureArray[Earth])
        sx, sy, data = pBitmap[Earth]
        rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, sx, sy, 0, RC_RGB, RC_UNSIGNED_BYTE, data)

    def SetMaterial(self) -> None:  # noqa: N802
        AmbientDiffuse = [[0.588235, 0.588235, 0.588235],
                          [0.529412, 0.529412, 0.529412]]
        Specular = [[0, 0, 0],
                    [1, 0, 0]]
        Shininess = [2.000000, 3.031433]
        rcEnable(RC_TEXTURE_2D)
        self.MaterialIDs[Galaxy] = rcGenMaterials(1)[0]
        rcBindMaterial(self.MaterialIDs[Galaxy])
        rcBindTexture(RC_TEXTURE_2D, self.TextureArray[Galaxy])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, AmbientDiffuse[Galaxy])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, Specular[Galaxy])
        rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, Shininess[Galaxy])
        self.MaterialIDs[Earth] = rcGenMaterials(1)[0]
        rcBindMaterial(self.MaterialIDs[Earth])
        rcBindTexture(RC_TEXTURE_2D, self.TextureArray[Earth])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, AmbientDiffuse[Earth])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_SPECULAR, Specular[Earth])
        rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, Shininess[Earth])

    def SetLight(self) -> None:  # noqa: N802
        rcEnable(RC_LIGHTING)
        rcEnable(RC_LIGHT0)
        rcLightfv(RC_LIGHT0, RC_POSITION, Light_Position)
        rcLightfv(RC_LIGHT0, RC_AMBIENT, Light_Ambient)
        rcLightfv(RC_LIGHT0, RC_DIFFUSE, Light_Diffuse)
        rcLightfv(RC_LIGHT0, RC_SPECULAR, Light_Specular)

    def StaticSceneDraw(self) -> None:  # noqa: N802
        galaxyV = np.array([-1, -1, 0,
                            1, -1, 0,
                            1, 1, 0,
                            -1, 1, 0], dtype=np.float32)
        galaxyT = np.array([0, 0,
                            1, 0,
                            1, 1,
                            0, 1], dtype=np.float32)
        rcBindMaterial(self.MaterialIDs[Galaxy])
        rcEnable(RC_TEXTURE_2D)
        rcBindTexture(RC_TEXTURE_2D, self.TextureArray[Galaxy])
        rcStaticSceneBegin()
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, galaxyV)
        rcTexCoordPointer(2, RC_FLOAT, 0, galaxyT)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcTranslatef(0, 0, -18.0)
        rcScalef(8, 4.8, 1)
        rcEnable(RC_USE_TEXTURE_ONLY)
        rcDrawArrays(RC_QUADS, 0, 4)
        rcDisable(RC_USE_TEXTURE_ONLY)
        rcDisableClientState(RC_VERTEX_ARRAY)
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
        rcStaticSceneEnd()

    def on_initialize(self) -> bool:
        rcDepthBounce(14)
        rcSceneAllInit()
        rcClearColor(0.1, 0.1, 0.1, 1.0)
        rcViewport(0, 0, self.Width(), self.Height())
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcuPerspective(30, self.Width() / self.Height(), 10, 10000)
        rcuLookAt(0, 0, 0, 0, 0, -1, 0, 1, 0)
        self.CreateTexture()
        self.SetMaterial()
        self.SetLight()
        self.StaticSceneDraw()
        return True

    def RotateLight(self) -> None:  # noqa: N802
        rcPushMatrix()
        rcRotatef(self.g_turn, 0, 1, 0)
        rcLightfv(RC_LIGHT0, RC_POSITION, Light_Position)
        rcPopMatrix()

    def on_draw(self) -> bool:
        self.i += 1  # 3 times loop with each color.
        if self.is_test_mode() and self.i > 3:
            return False
        n = len(g_EarthVertices)  # sizeof(g_EarthVertices) / sizeof(Pos)
        rcClear(RC_COLOR_BUFFER_BIT | RC_DEPTH_BUFFER_BIT)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        self.RotateLight()
        rcTranslatef(0, 0, -7.0)
        rcRotatef(35, 0, 1, 0)
        rcRotatef(15, 1, 0, 0)
        rcRotatef(-90, 0, 0, 1)
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcEnableClientState(RC_NORMAL_ARRAY)
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        rcVertexPointer(3, RC_FLOAT, SIZEOF_POS, g_EarthVertices)
        rcNormalPointer(RC_FLOAT, 0, g_EarthNormals)
        rcTexCoordPointer(2, RC_FLOAT, 0, g_EarthTexCoords)
        rcBindMaterial(self.MaterialIDs[Earth])
        rcDrawArrays(RC_TRIANGLES, 0, n)
        rcDisableClientState(RC_VERTEX_ARRAY)
        rcDisableClientState(RC_NORMAL_ARRAY)
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
        self.g_turn += 5
        if self.g_turn == 360:
            self.g_turn = 0
        return True


if __name__ == "__main__":
    Tutorial.main()
