"""Hit point unit: position, shading normal and texture coordinates of a hit.

Models: ALGORITHMS.md 5.9 (P = o + t d, path length T += t), 6.1 (beta, gamma clamped to
>= 0; N = n0 + beta (n1 - n0) + gamma (n2 - n0) normalised; flipped to face the incoming ray,
which also inverts the refraction ratio a -> 1/a: the ray is leaving the medium; the texture
coordinate interpolated the same way), 6.8 normal maps (N = nR T + nG B + nB N_t from the
T, B, N_t slots of the primitive info and the nearest texel's bytes, nX = (c - 128)/128 for
c >= 128 else -(127 - c)/128; flipped when N_t faces away from the ray).
Does not model: the emulator's per-operation rounding.
Choices: a zero-length interpolated normal stays zero (the hit then gets ambient only); a
zero refraction ratio is not inverted. Every operation goes through units/f24x (``fx``: None
bare, FX_ON rounded to f24 for the f24x variant).
"""
from __future__ import annotations

from .f24x import add, div, dot3, mul, sqrt, sub
from .jit import helper, kernel


@helper
def hit_position(o, d, t, out, fx=None):
    for i in range(3):
        out[i] = add(o[i], mul(t, d[i], fx), fx)


@helper
def _normalise(v, fx=None):
    n = sqrt(dot3(v, v, fx), fx)
    if n > 0:
        for i in range(3):
            v[i] = div(v[i], n, fx)


@helper
def _lerp3(a0, a1, a2, b, g, fx):
    """a0 + b (a1 - a0) + g (a2 - a0), left to right."""
    return add(add(a0, mul(b, sub(a1, a0, fx), fx), fx), mul(g, sub(a2, a0, fx), fx), fx)


@kernel
def surface(info_n, info_uv, p, beta, gamma, d, n_out, uv_out, fx=None):
    """Interpolated unit normal (facing the ray) and uv of primitive ``p``; True if flipped."""
    ft = n_out.dtype.type
    b = max(beta, ft(0.0))
    g = max(gamma, ft(0.0))
    for i in range(3):
        n_out[i] = _lerp3(info_n[p, i], info_n[p, 3 + i], info_n[p, 6 + i], b, g, fx)
    for i in range(2):
        uv_out[i] = _lerp3(info_uv[p, i], info_uv[p, 2 + i], info_uv[p, 4 + i], b, g, fx)
    _normalise(n_out, fx)
    if dot3(n_out, d, fx) > 0:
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
def mapped_normal(info_n, p, texel, d, n_out, fx=None):
    """Normal from a normal-map texel (raw bytes) and the T, B, N_t slots; True if flipped."""
    ft = n_out.dtype.type
    nr = ft(_map_component(texel[0]))
    ng = ft(_map_component(texel[1]))
    nb = ft(_map_component(texel[2]))
    facing = ft(0.0)
    for i in range(3):
        n_out[i] = add(add(mul(nr, info_n[p, i], fx), mul(ng, info_n[p, 3 + i], fx), fx),
                       mul(nb, info_n[p, 6 + i], fx), fx)
        facing = add(facing, mul(info_n[p, 6 + i], d[i], fx), fx)
    flipped = facing > 0
    if flipped:
        for i in range(3):
            n_out[i] = -n_out[i]
    _normalise(n_out, fx)
    return flipped
