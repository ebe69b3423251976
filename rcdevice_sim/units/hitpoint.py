"""Hit point unit: position, shading normal and texture coordinates of a hit.

Models: ALGORITHMS.md 5.9 (P = o + t d, path length T += t), 6.1 (beta, gamma clamped to
>= 0; N = n0 + beta (n1 - n0) + gamma (n2 - n0) normalised; flipped to face the incoming ray,
which also inverts the refraction ratio a -> 1/a: the ray is leaving the medium; the texture
coordinate interpolated the same way), 6.8 normal maps (N = nR T + nG B + nB N_t from the
T, B, N_t slots of the primitive info and the nearest texel's bytes, nX = (c - 128)/128 for
c >= 128 else -(127 - c)/128; flipped when N_t faces away from the ray).
Does not model: the emulator's per-operation rounding.
Choices: a zero-length interpolated normal stays zero (the hit then gets ambient only); a
zero refraction ratio is not inverted.
"""
from __future__ import annotations

import numpy as np
from .jit import helper, kernel


@helper
def hit_position(o, d, t, out):
    for i in range(3):
        out[i] = o[i] + t * d[i]


@helper
def _normalise(v):
    n = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if n > 0:
        for i in range(3):
            v[i] = v[i] / n


@kernel
def surface(info_n, info_uv, p, beta, gamma, d, n_out, uv_out):
    """Interpolated unit normal (facing the ray) and uv of primitive ``p``; True if flipped."""
    ft = n_out.dtype.type
    b = max(beta, ft(0.0))
    g = max(gamma, ft(0.0))
    for i in range(3):
        n_out[i] = info_n[p, i] + b * (info_n[p, 3 + i] - info_n[p, i]) + g * (info_n[p, 6 + i] - info_n[p, i])
    for i in range(2):
        uv_out[i] = info_uv[p, i] + b * (info_uv[p, 2 + i] - info_uv[p, i]) + g * (info_uv[p, 4 + i] - info_uv[p, i])
    _normalise(n_out)
    if n_out[0] * d[0] + n_out[1] * d[1] + n_out[2] * d[2] > 0:
        for i in range(3):
            n_out[i] = -n_out[i]
        return True
    return False


@helper
def _map_component(c):
    if c >= 128:
        return (c - 128) / 128.0
    return -(127 - c) / 128.0


@kernel
def mapped_normal(info_n, p, texel, d, n_out):
    """Normal from a normal-map texel (raw bytes) and the T, B, N_t slots; True if flipped."""
    ft = n_out.dtype.type
    nr = ft(_map_component(texel[0]))
    ng = ft(_map_component(texel[1]))
    nb = ft(_map_component(texel[2]))
    facing = ft(0.0)
    for i in range(3):
        n_out[i] = nr * info_n[p, i] + ng * info_n[p, 3 + i] + nb * info_n[p, 6 + i]
        facing += info_n[p, 6 + i] * d[i]
    flipped = facing > 0
    if flipped:
        for i in range(3):
            n_out[i] = -n_out[i]
    _normalise(n_out)
    return flipped
