"""Shared helpers of the extremes suite: scenes, a driver per variant, image error measures.

Every render goes through the driver kit on an inproc device model in one of the four
precision variants; the driver raises DeviceError for any SIMX error code, and error 10
(saturated or non-finite value) is how the device reports a NaN or infinite colour, so a
frame that returns has none in its framebuffer.
"""
from __future__ import annotations

import math

import numpy as np

from rchal.hal import Hal
from rchal.transports.inproc import InprocTransport
from rcdevice_sim.device import Device
from rcddk.driver import Driver
from rcddk.scene import Camera, TriangleSet

VARIANTS = ("f24", "f24x", "f32", "f64")
HARDWARE = ("f24", "f24x")
"""The variants that hold values as the hardware's 24-bit records do."""


def make_driver(variant: str, w: int, h: int, mib: int = 32) -> tuple[Driver, Device]:
    dev = Device(memory_bytes=mib << 20, precision=variant)
    return Driver(Hal(InprocTransport(dev)), w, h), dev


def look(eye, center, w: int, h: int, fov_y: float = 50.0, near: float = 0.1, up=(0, 1, 0)) -> Camera:
    vh = 2 * near * math.tan(math.radians(fov_y / 2))
    return Camera(tuple(map(float, eye)), tuple(map(float, center)), tuple(map(float, up)), near,
                  vh * w / h, vh)


def quad(center, u, v) -> np.ndarray:
    """Two triangles spanning center +- u +- v, counter-clockwise seen from u x v."""
    c, u, v = (np.asarray(a, dtype=np.float64) for a in (center, u, v))
    p00, p10, p11, p01 = c - u - v, c + u - v, c + u + v, c - u + v
    return np.array([[p00, p10, p11], [p00, p11, p01]])


def box(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = np.array([[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]],
                  [lo[0], hi[1], lo[2]], [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]],
                  [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]])
    f = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (3, 6, 2), (3, 7, 6),
         (0, 4, 7), (0, 7, 3), (1, 2, 6), (1, 6, 5)]
    return c[np.array(f)]


def icosphere(level: int, center=(0, 0, 0), radius: float = 1.0) -> np.ndarray:
    """A closed icosphere: every edge shared by exactly two triangles."""
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache, out = {}, []

        def mid(a, b, cache=cache):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = out
    p = np.array(verts) * radius + np.asarray(center, float)
    return p[np.array(faces)]


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    d = a.astype(np.float64) - b.astype(np.float64)
    mse = float(np.mean(d * d))
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


def max_diff(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.abs(a.astype(np.int16) - b.astype(np.int16)).max())


def share_off(a: np.ndarray, b: np.ndarray, steps: int = 1) -> float:
    """Share of pixels with some channel off by more than ``steps``/255."""
    return float((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > steps).mean())


def render(variant: str, tris, w: int, h: int, cam: Camera, *, material=None, materials=None,
           lights=None, shadow: bool = True, bounce: int = 2, background=(0.0, 0.0, 0.0),
           dynamic=None, mib: int = 32, uvs=None, normals=None):
    """(image, driver) of one frame of ``tris`` (static) in ``variant``."""
    d, _dev = make_driver(variant, w, h, mib)
    d.camera = cam
    d.options.shadow = shadow
    d.options.ray_bounce = bounce
    d.options.background = background
    for k, m in (materials or {}).items():
        d.set_material(k, m)
    d.lights = list(lights or [])
    t = np.asarray(tris, dtype=np.float32)
    d.set_static(TriangleSet(t, material=material, uvs=uvs, normals=normals))
    img = d.render(TriangleSet(np.asarray(dynamic, np.float32)) if dynamic is not None else None)
    return img, d


def api_context(variant: str, w: int, h: int, mib: int = 32):
    """An rcapi context on an inproc device model in ``variant`` (the URL's ?precision=)."""
    from rcapi import Context
    return Context(w, h, device=f"inproc://?precision={variant}&memory_mib={mib}")


def api_camera(w: int, h: int, eye=(0, 0, 4), center=(0, 0, 0), fov_y: float = 60.0) -> None:
    from rcapi import rcuLookAt, rcuPerspective
    rcuPerspective(fov_y, w / h, 0.1, 100.0)
    rcuLookAt(*eye, *center, 0, 1, 0)


def api_draw(vertices, texcoords=None) -> None:
    """rcDrawArrays(RC_TRIANGLES) of (N, 3, 3) vertices (and (N, 3, 2) texture coordinates)."""
    from rcapi import (RC_FLOAT, RC_TEXTURE_COORD_ARRAY, RC_TRIANGLES, RC_VERTEX_ARRAY,
                       rcDisableClientState, rcDrawArrays, rcEnableClientState, rcTexCoordPointer,
                       rcVertexPointer)
    v = np.ascontiguousarray(np.asarray(vertices, np.float32).reshape(-1, 3))
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, v)
    if texcoords is not None:
        t = np.ascontiguousarray(np.asarray(texcoords, np.float32).reshape(-1, 2))
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        rcTexCoordPointer(2, RC_FLOAT, 0, t)
    rcDrawArrays(RC_TRIANGLES, 0, len(v))
    if texcoords is not None:
        rcDisableClientState(RC_TEXTURE_COORD_ARRAY)
    rcDisableClientState(RC_VERTEX_ARRAY)


def api_frame(w: int, h: int):
    """rcFinish, no API error, and the frame read back (h, w, 3)."""
    from rcapi import RC_NO_ERROR, RC_RGB, RC_UNSIGNED_BYTE, rcFinish, rcGetError, rcReadPixels
    rcFinish()
    assert rcGetError() == RC_NO_ERROR
    return rcReadPixels(0, 0, w, h, RC_RGB, RC_UNSIGNED_BYTE)
