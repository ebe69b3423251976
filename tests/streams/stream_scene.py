"""A small scene driven through the driver kit with capture on: the tests' stream source.

    python tests/streams/stream_scene.py PATH [FRAMES] [--forever]

renders 32x32 frames of a static floor and a dynamic triangle that moves every frame (and a
material that changes colour), printing ``frame N`` after each; ``--forever`` keeps going
until killed (the crash-safety test kills it).
"""
from __future__ import annotations

import math
import sys

import numpy as np

from rchal import open_hal
from rcddk.driver import Driver
from rcddk.scene import POINT, Camera, Light, Material, TriangleSet

SIZE = (32, 32)
FLOOR = np.array([[[-3, -1, -3], [3, -1, 3], [3, -1, -3]],
                  [[-3, -1, -3], [-3, -1, 3], [3, -1, 3]]], np.float32)


def make_driver(capture: str | None, device: str | None = None) -> Driver:
    driver = Driver(open_hal(device, capture=capture), *SIZE)
    driver.camera = Camera(eye=(0, 1, 4), center=(0, 0, 0), up=(0, 1, 0), near=0.1,
                           view_width=0.1154, view_height=0.1154)
    driver.options.background = (0.1, 0.1, 0.3)
    driver.lights = [Light(type=POINT, position=(2, 3, 3), ambient=(1, 1, 1), diffuse=(1, 1, 1))]
    driver.set_material(1, Material(ambient=(0.2, 0, 0), diffuse=(0.9, 0.1, 0.1)))
    driver.set_static(TriangleSet(FLOOR, material=1))
    return driver


def frame(driver: Driver, k: int, red: float = 1.0) -> np.ndarray:
    """Frame ``k``: the triangle turned by k * 20 degrees, material 2's green by frame."""
    driver.set_material(2, Material(ambient=(0.2, 0.2, 0), diffuse=(red, 0.2 + 0.1 * (k % 8), 0)))
    a = math.radians(20 * k)
    c, s = math.cos(a), math.sin(a)
    tri = np.array([[[-c, 0, -s], [c, 0, s], [0, 1.2, 0]]], np.float32)
    return driver.render(TriangleSet(tri, material=2))


def capture(path: str, frames: int, device: str | None = None,
            red: dict[int, float] | None = None) -> list[np.ndarray]:
    """Capture ``frames`` frames; ``red`` changes material 2's red in the frames it names."""
    driver = make_driver(path, device)
    images = [frame(driver, k, (red or {}).get(k, 1.0)) for k in range(frames)]
    driver.hal.close()
    return images


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    drv = make_driver(args[0])
    k = 0
    while "--forever" in sys.argv or k < int(args[1] if len(args) > 1 else 3):
        frame(drv, k)
        print(f"frame {k}", flush=True)
        k += 1
    drv.hal.close()
