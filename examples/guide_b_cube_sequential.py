"""Programming Guide appendix B, "Cube Object", sequential mode: the cube from 24 vertices.

The cube of ``guide_b_cube_indexed`` drawn with rcDrawArrays(RC_TRIANGLE_FAN, 4 * k, 4)
over the guide's g_cubePos, where every quad repeats its four vertices, so every face has
its own texture coordinates (g_cubeTexs, not printed in the guide: the whole image,
upright seen from outside) and shows its whole texture: the digits 1 on the front, 3 on
the top and 5 on the side turned towards the camera. Same camera, spin
and default light as the index mode. Writes out/guide_b_cube_sequential_<frame>.png.

    python -m examples.guide_b_cube_sequential [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

from rcapi import *  # noqa: F401,F403

from . import guide_b_cube_indexed
from .guide_b_cube_indexed import g_cubePos, g_cubeTexs


class Tutorial(guide_b_cube_indexed.Tutorial):
    title = "Programming Guide - Cube (sequential mode)"

    def DrawCube(self) -> None:  # noqa: N802 -- c. Model, sequential mode
        rcVertexPointer(3, RC_FLOAT, 0, g_cubePos)
        rcTexCoordPointer(2, RC_FLOAT, 0, g_cubeTexs)
        for k in range(6):
            self.use_face(k)
            rcDrawArrays(RC_TRIANGLE_FAN, 4 * k, 4)


if __name__ == "__main__":
    Tutorial.main()
