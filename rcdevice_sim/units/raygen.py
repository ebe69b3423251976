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
from rchal.spec.numformats import F24_MAX
from ..abi import CAM_BASIS0, CAM_BASIS1, CAM_BASIS2, CAM_DISTANCE, CAM_PIXEL_SIZE, CAM_START
from .f24x import add, div, dot3, mul, sqrt
from .jit import helper


@helper
def pixel_direction(cam, x, y, fx=None):
    """The normalised direction of pixel (x, y) as three values.

    ``cam`` (an array, or a tuple of its values) holds eye(3), basis0(3), basis1(3),
    basis2(3), distance, pixel_size(2), start(2). Written without a branch (the
    normalisation is selected), so that a loop over pixels vectorises.
    """
    ft = type(cam[CAM_DISTANCE])
    one = ft(1.0)
    dx = add(cam[CAM_START], mul(ft(x), cam[CAM_PIXEL_SIZE], fx), fx)
    dy = add(cam[CAM_START + 1], mul(ft(y), cam[CAM_PIXEL_SIZE + 1], fx), fx)
    dz = -cam[CAM_DISTANCE]
    r, u, b = CAM_BASIS0, CAM_BASIS1, CAM_BASIS2
    d0 = add(add(mul(cam[r], dx, fx), mul(cam[u], dy, fx), fx), mul(cam[b], dz, fx), fx)
    d1 = add(add(mul(cam[r + 1], dx, fx), mul(cam[u + 1], dy, fx), fx), mul(cam[b + 1], dz, fx), fx)
    d2 = add(add(mul(cam[r + 2], dx, fx), mul(cam[u + 2], dy, fx), fx), mul(cam[b + 2], dz, fx), fx)
    d = (d0, d1, d2)
    n = sqrt(dot3(d, d, fx), fx)
    pos = n > 0
    nn = n if pos else one
    return (div(d0, nn, fx) if pos else d0, div(d1, nn, fx) if pos else d1,
            div(d2, nn, fx) if pos else d2)


@helper
def primary_direction(cam, x, y, out, fx=None):
    """Write the normalised direction of pixel (x, y) into ``out`` (3,): pixel_direction."""
    out[0], out[1], out[2] = pixel_direction(cam, x, y, fx)


@helper
def inverse(x, fx=None):
    """The reciprocal of one direction component; 0 maps to the signed f24 maximum.
    Without a branch (selected), as pixel_direction."""
    ft = type(x)
    nonzero = x != 0
    r = div(ft(1.0), x if nonzero else ft(1.0), fx)
    return r if nonzero else (ft(-F24_MAX) if np.signbit(x) else ft(F24_MAX))


@helper
def reciprocal(d, out, fx=None):
    """Per-axis reciprocal of a direction (inverse of each component) into ``out``."""
    for i in range(3):
        out[i] = inverse(d[i], fx)
