"""Programming Guide 4.2, "Light Source" sample codes: lights from scene data, rotated.

Section 4.2 gives two fragments "used for the example in Appendix C": (a) the light
initialisation, a loop over the scene's lights that makes each a point light (w = 1),
moves it by -15 along x and sets its position, ambient, diffuse and specular; (b) the
rotation of the light, ``rcPushMatrix(); rcRotatef(g_turn, 0, 1, 0); rcLightfv(RC_LIGHT0,
RC_POSITION, ...); rcPopMatrix()`` each frame. This program is appendix C's Earth
(``guide_c_earth``) with its light set by those two fragments from a scene-data light list
of one light, the Earth scene's light before the fragment moves it: (-2.802584, 0.353599,
8.770458), so that after ``pos.x -= 15`` it is appendix C's Light_Position. Its frames are
therefore appendix C's, pixel for pixel: the Earth lit from a side that moves by 5 degrees
about y each frame.

The guide's fragment (b) reads ``sceneData.m_light[i]`` with ``i`` left at m_lightCount by
the loop of (a), one past the last light; the port uses light 0, the one RC_LIGHT0 was set
from. Writes out/guide_4_2_light_rotation_<frame>.png.

    python -m examples.guide_4_2_light_rotation [--size 800x480] [--frames N] [--out DIR] [--window]
"""
from __future__ import annotations

from dataclasses import dataclass, field

from rcapi import *  # noqa: F401,F403

from . import guide_c_earth


@dataclass
class Vec4:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 0.0

    def values(self) -> list[float]:
        return [self.x, self.y, self.z, self.w]


@dataclass
class Color:
    r: float = 0.0
    g: float = 0.0
    b: float = 0.0

    def values(self) -> list[float]:
        return [self.r, self.g, self.b]


@dataclass
class SceneLight:
    pos: Vec4
    ambient: Color
    diffuse: Color
    specular: Color


@dataclass
class SceneData:
    """The vendor samples' scene description: here only its lights."""

    m_light: list[SceneLight] = field(default_factory=list)

    @property
    def m_lightCount(self) -> int:  # noqa: N802
        return len(self.m_light)


def earth_scene() -> SceneData:
    return SceneData([SceneLight(Vec4(-2.802584, 0.353599, 8.770458, 0.0), Color(0, 0, 0),
                                 Color(1, 1, 1), Color(1, 1, 1))])


class Tutorial(guide_c_earth.Tutorial):
    title = "Programming Guide - Light Rotation"

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.sceneData = earth_scene()

    def SetLight(self) -> None:  # noqa: N802 -- 4.2 a, Initialization of Light Source
        sceneData = self.sceneData
        rcEnable(RC_LIGHTING)
        i = 0
        while i < sceneData.m_lightCount:
            lightNumber = RC_LIGHT0 + i
            if i < sceneData.m_lightCount:
                rcEnable(lightNumber)
            sceneData.m_light[i].pos.w = 1
            sceneData.m_light[i].pos.x -= 15
            rcLightfv(lightNumber, RC_POSITION, sceneData.m_light[i].pos.values())
            rcLightfv(lightNumber, RC_AMBIENT, sceneData.m_light[i].ambient.values())
            rcLightfv(lightNumber, RC_DIFFUSE, sceneData.m_light[i].diffuse.values())
            rcLightfv(lightNumber, RC_SPECULAR, sceneData.m_light[i].specular.values())
            i += 1

    def RotateLight(self) -> None:  # noqa: N802 -- 4.2 b, Rotation of Light Source
        i = 0  # the guide's fragment has i == m_lightCount here (see the module's text)
        rcMatrixMode(RC_MODELVIEW)
        rcLoadIdentity()
        rcPushMatrix()
        rcRotatef(self.g_turn, 0, 1, 0)
        rcLightfv(RC_LIGHT0, RC_POSITION, self.sceneData.m_light[i].pos.values())
        rcPopMatrix()


if __name__ == "__main__":
    Tutorial.main()
