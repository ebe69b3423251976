"""Programming Guide 3.2 e, "Transform(Translate, Rotate)": rotation after translation.

rcRotatef(90, 0, 0, 1) then rcTranslatef(1, 0, 0): the triangle is first moved by 1 along +x
and then rotated by 90 degrees about z, which lands it 1 above the centre (tip pointing
left), as if it had been rotated and then moved along +y.
The vendor's program line by line (3.2 a with another transform); the test mode draws 3
identical frames. Writes out/guide_3_2_mixed_translate_rotate_<frame>.png.

    python -m examples.guide_3_2_mixed_translate_rotate [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework

g_cubeIndices = np.array([0, 1, 2], dtype=np.uint8)
g_TrianglePos = np.array([[0.0, 1.0, 0.0],     # 0
                          [-1.0, -1.0, 0.0],   # 1
                          [1.0, -1.0, 0.0]],   # 2
                         dtype=np.float32)


class Tutorial(RCFramework):
    title = "Programming Guide - Transform(Translate, Rotate)"
    width, height = 800, 480

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.i = 0

    def StaticSceneDraw(self) -> None:  # noqa: N802 (the guide's names)
        rcStaticSceneBegin()
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcRotatef(90, 0, 0, 1)
        rcTranslatef(1, 0, 0)
        rcEnableClientState(RC_VERTEX_ARRAY)
        color = [1, 1, 0, 0]
        rcDisable(RC_TEXTURE_2D)
        rcVertexPointer(3, RC_FLOAT, 0, g_TrianglePos)
        rcBindMaterial(1)
        rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color)
        rcDrawElements(RC_TRIANGLE_FAN, 3, RC_UNSIGNED_BYTE, g_cubeIndices)
        rcStaticSceneEnd()

    def DynamicSceneDraw(self) -> None:  # noqa: N802
        pass

    def on_initialize(self) -> bool:
        rcSceneAllInit()
        rcClearColor(0.73, 0.2, 0.23, 1.0)
        rcViewport(0, 0, self.Width(), self.Height())
        rcMatrixMode(RC_PROJECTION)
        rcLoadIdentity()
        rcuPerspective(60.0, self.Width() / self.Height(), 0.1, 100.0)
        rcuLookAt(0, 0, 4, 0, 0, 0, 0, 1, 0)
        self.StaticSceneDraw()
        return True

    def on_draw(self) -> bool:
        self.i += 1  # 3 times loop with each color.
        if self.is_test_mode() and self.i > 3:
            return False
        self.DynamicSceneDraw()
        return True


Example = Tutorial


if __name__ == "__main__":
    Tutorial.main()
