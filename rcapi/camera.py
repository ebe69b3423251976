"""Viewing (API.md 8): the viewport, the look-at camera and the frustum extents.

There is no projection matrix in the ray tracer: ``rcuLookAt`` gives the eye and basis and
``rcuPerspective`` / ``rcFrustum*`` give the image-plane distance (near) and the pixel size,
computed from the viewport at the time of the call, as the vendor does. At render time
the image plane spans ``pixel_size * viewport size``; rays pass through pixel centres (the
corners under the ``pixel_corners`` switch, rcapi.compat).

The viewport's width and height are the rendered resolution (1..2048 each; the driver pads
to the hardware's multiple of 8 and crops). x and y are stored and returned, not used.
"""
from __future__ import annotations

import math

import numpy as np

from rcddk.scene import Camera

from . import args
from .compat import GL, Profile
from .entry import api
from .errors import invalid_value

MAX_VIEWPORT = 2048
# the vendor's initial image plane at distance 1 (API.md 0.5: pixel size x 800 / x 480)
INITIAL_VIEW = (1.1045696, 0.8284272)


class CameraState:
    def __init__(self, width: int, height: int) -> None:
        self.viewport = [0, 0, int(width), int(height)]
        self.eye = (0.0, 0.0, 0.0)
        self.center = (0.0, 0.0, -1.0)
        self.up = (0.0, 1.0, 0.0)
        self.near = 1.0
        self.pixel_size = (INITIAL_VIEW[0] / width, INITIAL_VIEW[1] / height)

    def set_extent(self, xmax: float, ymax: float, near: float) -> None:
        w, h = self.viewport[2], self.viewport[3]
        # a zero-sized viewport has no pixels: keep the extent per pixel of size 1
        self.pixel_size = (xmax / max(w, 1), ymax / max(h, 1))
        self.near = near

    def driver_camera(self, compat: Profile = GL) -> Camera:
        """The driver's camera; the switches ``pixel_corners`` and ``lookat`` are applied by
        the driver kit's encoder (``Camera.through_corners``, ``Camera.up_as_given``)."""
        w, h = self.viewport[2], self.viewport[3]
        return Camera(self.eye, self.center, self.up, self.near,
                      self.pixel_size[0] * w, self.pixel_size[1] * h,
                      through_corners=compat.has("pixel_corners"), up_as_given=compat.has("lookat"))


@api
def rcViewport(ctx, x, y, width, height) -> None:
    x, y = args.integer(x, "x"), args.integer(y, "y")
    width, height = args.integer(width, "width"), args.integer(height, "height")
    if width < 0 or height < 0:
        raise invalid_value(f"viewport size {width}x{height}: negative")
    if width > MAX_VIEWPORT or height > MAX_VIEWPORT:
        raise invalid_value(f"viewport size {width}x{height}: at most {MAX_VIEWPORT} each")
    ctx.camera.viewport = [x, y, width, height]


def _frustum(ctx, left, r, b, t, n, f) -> None:
    if not (n > 0 and f > 0) or left == r or b == t or n == f:
        raise invalid_value(f"frustum ({left}, {r}, {b}, {t}, {n}, {f}): needs near > 0, far > 0, "
                            "left != right, bottom != top, near != far")
    ctx.camera.set_extent(abs(r - left), abs(t - b), n)


@api
def rcFrustumf(ctx, left, right, bottom, top, zNear, zFar) -> None:
    _frustum(ctx, *(args.number(v) for v in (left, right, bottom, top, zNear, zFar)))


@api
def rcFrustum(ctx, left, right, bottom, top, zNear, zFar) -> None:
    """Double arguments, cast to float as the vendor does (API.md 0.2)."""
    _frustum(ctx, *(float(np.float32(args.number(v))) for v in (left, right, bottom, top, zNear, zFar)))


@api
def rcFrustumx(ctx, left, right, bottom, top, zNear, zFar) -> None:
    unsigned = ctx.compat.has("fixed_unsigned")
    _frustum(ctx, *(args.fixed(v, unsigned=unsigned) for v in (left, right, bottom, top, zNear, zFar)))


@api
def rcuPerspective(ctx, fovy, aspect, zNear, zFar) -> None:
    fovy, aspect, zNear, zFar = (args.number(v) for v in (fovy, aspect, zNear, zFar))
    if not (zNear > 0 and zFar > 0) or zNear == zFar:
        raise invalid_value(f"rcuPerspective near {zNear}, far {zFar}: needs near > 0, far > 0, "
                            "near != far")
    ymax = 2.0 * zNear * math.tan(fovy * math.pi / 360.0)
    xmax = ymax * aspect
    if not (math.isfinite(xmax) and math.isfinite(ymax) and xmax != 0 and ymax != 0):
        raise invalid_value(f"rcuPerspective fovy {fovy}, aspect {aspect}: no image plane")
    ctx.camera.set_extent(abs(xmax), abs(ymax), zNear)


@api
def rcuLookAt(ctx, eyex, eyey, eyez, centerx, centery, centerz, upx, upy, upz) -> None:
    v = [args.number(a) for a in (eyex, eyey, eyez, centerx, centery, centerz, upx, upy, upz)]
    eye, center, up = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9])
    back = eye - center
    if not np.linalg.norm(back) > 0:
        raise invalid_value(f"rcuLookAt eye {tuple(v[0:3])} equals center: no view direction")
    if not np.linalg.norm(np.cross(up, back)) > 1e-12 * np.linalg.norm(up) * np.linalg.norm(back):
        raise invalid_value(f"rcuLookAt up {tuple(v[6:9])} is null or parallel to the view direction")
    ctx.camera.eye, ctx.camera.center, ctx.camera.up = tuple(v[0:3]), tuple(v[3:6]), tuple(v[6:9])
