"""Programming Guide 2.5 c, "Viewpoint Position": the eye moved by 0.3 along x.

rcuLookAt(0.3, 0, 1, 0, 0, 0, 0, 1, 0): the viewpoint is shifted by 0.3 along x and still
looks at the origin, so the triangle is seen slightly from the right: still centred (the
eye looks at it), its right corner nearer, so lower and larger than its left one.

The guide gives the viewing calls only ("programming method to draw the triangle will be
explained in a later chapter"); the triangle is the standard one of chapter 3 (yellow,
material 1, drawn with rcDrawElements in the static scene) at half size, (0, 0.5),
(-0.5, -0.5), (0.5, -0.5), so that it is seen whole from a distance of 1. The guide writes
rcViewport(0, 0, 800, 480) and the aspect 800.0f / 480.0f: here the framework's size, which is 800x480 unless
--size says otherwise. Writes out/guide_2_5_viewpoint_<frame>.png.

    python -m examples.guide_2_5_viewpoint [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

g_cubeIndices = np.array([0, 1, 2], dtype=np.uint8)
g_TrianglePos = np.array([[0.0, 0.5, 0.0],     # 0
                          [-0.5, -0.5, 0.0],   # 1
                          [0.5, -0.5, 0.0]],   # 2
                         dtype=np.float32)


class Tutorial(RCFramework):
    title = "Programming Guide - Viewpoint Position"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0

    def StaticSceneDraw(self) -> None:  # noqa: N802 (the guide's names)
        rcStaticSceneBegin()
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcEnableClientState(RC_VERTEX_ARRAY)
        color = [1, 1, 0, 0]
        rcDisable(RC_TEXTURE_2D)
        rcVertexPointer(3, RC_FLOAT, 0, g_TrianglePos)
        rcBindMaterial(1)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color)
        rcDrawElements(RC_TRIANGLE_FAN, 3, RC_UNSIGNED_BYTE, g_cubeIndices)
        rcStaticSceneEnd()

    def on_initialize(self) -> bool:
        rcSceneAllInit()
        # the guide's sample code
        rcClearColor(0.73, 0.2, 0.23, 1.0)
        rcViewport(0, 0, self.Width(), self.Height())
        rcuPerspective(60.0, self.Width() / self.Height(), 0.1, 100.0)
        rcuLookAt(0.3, 0, 1, 0, 0, 0, 0, 1, 0)
        self.StaticSceneDraw()
        return True

    def on_draw(self) -> bool:
        self.i += 1
        if self.is_test_mode() and self.i > 3:
            return False
        return True


if __name__ == "__main__":
    Tutorial.main()
