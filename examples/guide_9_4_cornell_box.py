"""Programming Guide 9.4, "Cornell Box": a static room, a jumping block, four ceiling lights.

The room (red left wall, green right wall, white floor, ceiling and back wall; 10
triangles) is the static scene, built once between rcStaticSceneBegin/End; the two blocks
(10 triangles each) are drawn every frame as dynamic objects, the short block jumping up
and down by 0.1 per frame between 0 and 10 (the guide's aniy / dir), the tall one
standing. Four point lights under the ceiling light the box, so each block casts its
shadows on the floor and on the walls. Camera at (27.8, 27.3, -80) looking down +z,
rcFrustum(-1, 1, -0.6, 0.6, 1.7, 1000); the viewport is the framework's size.

The guide prints the initialisation, the per-frame lights and draws and the vertex data
(kept as printed, including the short block's one vertex at y = 16.0 instead of 16.5) but
not the values of its colours, lights, spin angles and block materials; the port chooses
them (CORNELL_* and Light_*, below): the Cornell box's measured wall colours, four point
lights at (14 | 41.6, 50, 4 | 32) with diffuse 0.3 and ambient 0.02 each, no spin, and
the lights on. With the lights above and in front of the blocks, the tall block's front
is lit and the short block's front, turned towards the camera, gets almost no light.
Writes out/guide_9_4_cornell_box_<frame>.png.

    python -m examples.guide_9_4_cornell_box [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework


def Pos(*rows) -> np.ndarray:  # noqa: N802 (the guide's struct Pos arrays)
    return np.array(rows, dtype=np.float32)


Left_Wall = Pos(
    (55.28, 0.0, 0.0), (54.96, 0.0, 55.92), (55.60, 54.88, 55.92),
    (55.28, 0.0, 0.0), (55.60, 54.88, 55.92), (55.60, 54.88, 0.0))
Right_Wall = Pos(
    (0.0, 54.88, 0.0), (0.0, 54.88, 55.92), (0.0, 0.0, 55.92),
    (0.0, 54.88, 0.0), (0.0, 0.0, 55.92), (0.0, 0.0, 0.0))
Floor = Pos(
    (55.28, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 55.92),
    (55.28, 0.0, 0.0), (0.0, 0.0, 55.92), (54.96, 0.0, 55.92))
Ceiling = Pos(
    (55.60, 54.88, 0.0), (55.60, 54.88, 55.92), (0.0, 54.88, 55.92),
    (55.60, 54.88, 0.0), (0.0, 54.88, 55.92), (0.0, 54.88, 0.0))
Back_Wall = Pos(
    (0.0, 54.88, 55.92), (55.60, 54.88, 55.92), (54.96, 0.0, 55.92),
    (0.0, 54.88, 55.92), (54.96, 0.0, 55.92), (0.0, 0.0, 55.92))
Short_Block = Pos(
    (13.0, 16.5, 6.5), (8.2, 16.50, 22.5), (24.0, 16.5, 27.2),
    (13.0, 16.5, 6.5), (24.0, 16.50, 27.2), (29.0, 16.5, 11.4),
    (29.0, 0.0, 11.4), (29.0, 16.50, 11.4), (24.0, 16.5, 27.2),
    (29.0, 0.0, 11.4), (24.0, 16.50, 27.2), (24.0, 0.0, 27.2),
    (13.0, 0.0, 6.5), (13.0, 16.50, 6.5), (29.0, 16.5, 11.4),
    (13.0, 0.0, 6.5), (29.0, 16.50, 11.4), (29.0, 0.0, 11.4),
    (8.2, 0.0, 22.5), (8.2, 16.50, 22.5), (13.0, 16.0, 6.5),
    (8.2, 0.0, 22.5), (13.0, 16.50, 6.5), (13.0, 0.0, 6.5),
    (24.0, 0.0, 27.2), (24.0, 16.50, 27.2), (8.20, 16.5, 22.5),
    (24.0, 0.0, 27.2), (8.2, 16.50, 22.5), (8.20, 0.0, 22.5))
Tall_Block = Pos(
    (42.3, 33.0, 24.7), (26.50, 33.0, 29.6), (31.40, 33.0, 45.6),
    (42.3, 33.0, 24.7), (31.40, 33.0, 45.6), (47.20, 33.0, 40.6),
    (42.3, 0.0, 24.7), (42.30, 33.0, 24.7), (47.20, 33.0, 40.6),
    (42.3, 0.0, 24.7), (47.20, 33.0, 40.6), (47.20, 0.0, 40.6),
    (47.2, 0.0, 40.6), (47.20, 33.0, 40.6), (31.40, 33.0, 45.6),
    (47.2, 0.0, 40.6), (31.40, 33.0, 45.6), (31.40, 0.0, 45.6),
    (31.4, 0.0, 45.6), (31.40, 33.0, 45.6), (26.50, 33.0, 29.6),
    (31.4, 0.0, 45.6), (26.50, 33.0, 29.6), (26.50, 0.0, 29.6),
    (26.5, 0.0, 29.6), (26.50, 33.0, 29.6), (42.30, 33.0, 24.7),
    (26.5, 0.0, 29.6), (42.30, 33.0, 24.7), (42.30, 0.0, 24.7))

# the values the guide does not print (the port's choice)
CORNELL_RED = [0.63, 0.065, 0.05, 1.0]        # Cornell box measured reflectances
CORNELL_GREEN = [0.14, 0.45, 0.091, 1.0]
CORNELL_WHITE = [0.725, 0.71, 0.68, 1.0]
CORNELL_WHITE1 = (0.80, 0.80, 0.78)           # short block
CORNELL_WHITE2 = (0.70, 0.70, 0.72)           # tall block
Light_Ambient = [0.02, 0.02, 0.02, 1.0]
Light_Diffuse = [0.3, 0.3, 0.3, 1.0]
Light_Position1 = [14.0, 50.0, 4.0, 1.0]
Light_Position2 = [41.6, 50.0, 4.0, 1.0]
Light_Position3 = [14.0, 50.0, 32.0, 1.0]
Light_Position4 = [41.6, 50.0, 32.0, 1.0]


class Tutorial(RCFramework):
    title = "Programming Guide - Cornell Box"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0
        self.Light = True
        self.g_fSpinY = 0.0
        self.g_fSpinZ = 0.0
        self.aniy = 0.0
        self.dir = True
        self.materialID = [0] * 5
        self.MaterialID_ShortBlock = 0
        self.MaterialID_TallBlock = 0

    def _wall(self, k: int, vertices: np.ndarray, color) -> None:
        rcVertexPointer(3, RC_FLOAT, 0, vertices)
        self.materialID[k] = rcGenMaterials(1)[0]
        rcBindMaterial(self.materialID[k])
        rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, color)
        rcDrawArrays(RC_TRIANGLES, 0, 6)

    def on_initialize(self) -> bool:
        # a. Initialization
        rcSceneAllInit()
        rcClearColor(0.0, 0.2, 0.4, 1.0)
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcFrustum(-1, 1, -0.6, 0.6, 1.7, 1000)
        rcuLookAt(27.8, 27.3, -80.0, 27.8, 27.3, 0, 0, 1, 0)
        rcStaticSceneBegin()
        rcEnableClientState(RC_VERTEX_ARRAY)
        self._wall(0, Left_Wall, CORNELL_RED)
        self._wall(1, Right_Wall, CORNELL_GREEN)
        self._wall(2, Floor, CORNELL_WHITE)
        self._wall(3, Ceiling, CORNELL_WHITE)
        self._wall(4, Back_Wall, CORNELL_WHITE)
        rcDisableClientState(RC_VERTEX_ARRAY)
        rcStaticSceneEnd()
        # the blocks' materials (not printed in the guide)
        self.MaterialID_ShortBlock, self.MaterialID_TallBlock = rcGenMaterials(2)
        return True

    def SetLights(self) -> None:  # noqa: N802 -- b. Scene Rendering
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcRotatef(-self.g_fSpinY, 1.0, 0.0, 0.0)
        rcRotatef(-self.g_fSpinZ, 0.0, 1.0, 0.0)
        if self.Light:
            rcEnable(RC_LIGHTING)
            for light, position in ((RC_LIGHT0, Light_Position1), (RC_LIGHT1, Light_Position2),
                                    (RC_LIGHT2, Light_Position3), (RC_LIGHT3, Light_Position4)):
                rcLightfv(light, RC_AMBIENT, Light_Ambient)
                rcLightfv(light, RC_DIFFUSE, Light_Diffuse)
                rcLightfv(light, RC_POSITION, position)
                rcEnable(light)
        else:
            rcDisable(RC_LIGHTING)

    def DrawObjects(self) -> None:  # noqa: N802 -- c. Drawing Objects
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcPushMatrix()
        if self.dir:
            self.aniy += 0.1
        else:
            self.aniy -= 0.1
        if self.aniy < 0:
            self.aniy = 0
            self.dir = True
        elif self.aniy > 10:
            self.aniy = 10
            self.dir = False
        rcTranslatef(0, self.aniy, 0)
        rcVertexPointer(3, RC_FLOAT, 0, Short_Block)
        rcBindMaterial(self.MaterialID_ShortBlock)
        rcColor4f(*CORNELL_WHITE1, 0)
        rcDrawArrays(RC_TRIANGLES, 0, 30)
        rcPopMatrix()
        rcVertexPointer(3, RC_FLOAT, 0, Tall_Block)
        rcBindMaterial(self.MaterialID_TallBlock)
        rcColor4f(*CORNELL_WHITE2, 0)
        rcDrawArrays(RC_TRIANGLES, 0, 30)
        rcDisableClientState(RC_VERTEX_ARRAY)

    def on_draw(self) -> bool:
        self.i += 1
        if self.is_test_mode() and self.i > 3:
            return False
        self.SetLights()
        self.DrawObjects()
        return True


if __name__ == "__main__":
    Tutorial.main()
