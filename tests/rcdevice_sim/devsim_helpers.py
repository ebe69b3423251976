"""Shared helpers of the device-model tests: a device behind a HAL, scenes, pixel probes."""
from __future__ import annotations

import math

import numpy as np

from rchal.hal import Hal
from rchal.spec.registers import SIMX
from rchal.transports.inproc import InprocTransport
from rcdevice_sim.device import Device


def device_hal(memory_mib: int = 16, precision: str = "f24") -> tuple[Device, Hal]:
    dev = Device(memory_bytes=memory_mib << 20, precision=precision)
    return dev, Hal(InprocTransport(dev))


def set_variant(hal: Hal, code: int) -> None:
    hal.write32(SIMX.addr("variant"), code)


def quad(center, u, v) -> np.ndarray:
    """Two triangles spanning center +- u +- v, counter-clockwise seen from u x v."""
    c, u, v = (np.asarray(a, dtype=np.float64) for a in (center, u, v))
    p00, p10, p11, p01 = c - u - v, c + u - v, c + u + v, c - u + v
    return np.array([[p00, p10, p11], [p00, p11, p01]], dtype=np.float32)


def quad_uv(scale: float = 1.0) -> np.ndarray:
    s = scale
    return np.array([[[0, 0], [s, 0], [s, s]], [[0, 0], [s, s], [0, s]]], dtype=np.float32)


def camera(eye, center, w: int, h: int, fov_y: float = 60.0, near: float = 0.1, up=(0, 1, 0)):
    from rcddk.scene import Camera
    vh = 2 * near * math.tan(math.radians(fov_y / 2))
    return Camera(tuple(eye), tuple(center), tuple(up), near, vh * w / h, vh)


def project(cam, w: int, h: int, p) -> tuple[int, int]:
    """Pixel (column, row) that world point ``p`` falls in (row 0 at the top)."""
    from rcddk.encode import camera_basis
    right, up, back = camera_basis(cam)
    q = np.asarray(p, dtype=np.float64) - np.asarray(cam.eye, dtype=np.float64)
    z = -q @ back
    x = q @ right / z * cam.near
    y = q @ up / z * cam.near
    col = (x + cam.view_width / 2) / cam.view_width * w
    row = (cam.view_height / 2 - y) / cam.view_height * h
    return int(col), int(row)
