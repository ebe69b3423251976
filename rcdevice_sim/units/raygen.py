"""Ray generation unit: primary rays from the camera registers.

Models: ALGORITHMS.md 4.1 -- the ray of pixel (x, y) starts at the eye and points along
basis0*(start.x + x*pixel_size.x) + basis1*(start.y + y*pixel_size.y) - basis2*distance, with
integer pixel coordinates (the driver places start at a pixel centre); 4.2 normalisation.
Does not model: the disabled stereo option, super sampling, adaptive rendering.
Choices: directions are normalised in the variant's float type (the arrays' dtype); the
reciprocal of a zero component is the f24 maximum magnitude with the component's sign, as
the hardware does. The pixel centre convention is the driver's business (start registers).
``fx`` (units/f24x): None computes in the arrays' float type, FX_ON rounds every operation
to f24 (the f24x variant).
"""
from __future__ import annotations

import numpy as np
from .f24x import add, div, dot3, mul, sqrt
from .jit import helper

INV_ZERO = 3.6893206672442393e19


@helper
def primary_direction(cam, x, y, out, fx=None):
    """Write the normalised direction of pixel (x, y) into ``out`` (3,).

    ``cam`` holds eye(3), basis0(3), basis1(3), basis2(3), distance, pixel_size(2), start(2).
    """
    ft = cam.dtype.type
    dx = add(cam[15], mul(ft(x), cam[13], fx), fx)
    dy = add(cam[16], mul(ft(y), cam[14], fx), fx)
    dz = -cam[12]
    for i in range(3):
        out[i] = add(add(mul(cam[3 + i], dx, fx), mul(cam[6 + i], dy, fx), fx), mul(cam[9 + i], dz, fx), fx)
    n = sqrt(dot3(out, out, fx), fx)
    if n > 0:
        for i in range(3):
            out[i] = div(out[i], n, fx)


@helper
def reciprocal(d, out, fx=None):
    """Per-axis reciprocal of a direction; 0 maps to the signed f24 maximum."""
    ft = out.dtype.type
    for i in range(3):
        if d[i] != 0:
            out[i] = div(ft(1.0), d[i], fx)
        else:
            out[i] = INV_ZERO if not np.signbit(d[i]) else -INV_ZERO
