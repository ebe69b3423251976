"""A scene built by hand at the driver-kit level, without rcapi (docs/ddk.md).

Run: python -m examples.ddk_by_hand  -> out/ddk_by_hand.png
"""
from __future__ import annotations

import math
import pathlib

import numpy as np
from PIL import Image

from rchal import open_hal
from rcddk.driver import Driver
from rcddk.scene import POINT, Camera, Light, Material, TriangleSet


def render(width: int = 320, height: int = 240, device: str | None = None) -> np.ndarray:
    """A red floor and a yellow triangle lit by one point light."""
    driver = Driver(open_hal(device), width, height)
    near, fovy = 0.1, 60.0
    view_h = 2 * near * math.tan(math.radians(fovy / 2))
    driver.camera = Camera(eye=(0, 1, 4), center=(0, 0, 0), up=(0, 1, 0), near=near,
                           view_width=view_h * width / height, view_height=view_h)
    driver.options.background = (0.1, 0.1, 0.3)
    driver.set_material(1, Material(ambient=(0.2, 0, 0), diffuse=(0.9, 0.1, 0.1)))
    driver.set_material(2, Material(ambient=(0.2, 0.2, 0), diffuse=(1, 1, 0)))
    driver.lights = [Light(type=POINT, position=(2, 3, 3), ambient=(1, 1, 1), diffuse=(1, 1, 1))]
    floor = np.array([[[-3, -1, -3], [3, -1, 3], [3, -1, -3]],
                      [[-3, -1, -3], [-3, -1, 3], [3, -1, 3]]], np.float32)
    driver.set_static(TriangleSet(floor, material=np.array([1, 1])))
    tri = np.array([[[0, 1, 0], [-1, -1, 0], [1, -1, 0]]], np.float32)
    return driver.render(TriangleSet(tri, material=np.array([2])))


if __name__ == "__main__":
    out = pathlib.Path("out")
    out.mkdir(exist_ok=True)
    Image.fromarray(render()).save(out / "ddk_by_hand.png")
    print(f"wrote {out / 'ddk_by_hand.png'}")
