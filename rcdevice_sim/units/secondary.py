"""Secondary-ray unit: reflection and refraction rays, their weights and the per-pixel stack.

Models: ALGORITHMS.md 6.6 -- colours derived at a hit only while depth < OPTION.ray_bounce:
refl = reflectance * specular (RGB) when reflectance != 0, refr = (t, t, t) when the
transmittance t != 0, both scaled by (1 - alpha/256) for a textured hit with alpha != 0, and
refl = 0, refr = 1, a = 1 for alpha = 0 (a straight-through ray); after the light loop
refr *= (1 - max(sum S)) (the caller does that, 6.5). Reflection R = D - 2 (D.N) N with weight
W * refl from P offset against D; refraction with c = -D.N, r = 1 - a^2 (1 - c^2):
T = a D + (a c - sqrt r) N, weight W * refr, from P offset along D; total internal
reflection (r <= 0) gives one reflection ray of weight W * (refr + refl) instead. With two
rays the one of larger max-channel weight is deferred on the 4-entry LIFO per-pixel stack
(a tie defers the reflection), the other is traced now; a full stack drops the deferred ray.
Each ray carries origin, direction, weight, depth, path length and the primitive to exclude.
OPTION.threshold_weight [inferred]: a ray whose max weight is below it is not spawned.
Does not model: the emulator's truncation of the two colours to 12 fraction bits.
Choices: the origin offset is 4 * 2^-16 * |P_i| per axis (about two f24 error bounds of a
coordinate, 6.2; OFFSET_REL_F32 = 4 * 2^-24 for the f32 records, whose coordinates are
256 times finer), signed by the direction's component; the primitive of the hit is also
excluded from the child's traversal (5.5). Every operation goes through units/f24x (``fx``:
None bare, FX_ON rounded to f24 for the f24x variant).
"""
from __future__ import annotations

from ..abi import S_D, S_O, S_T, S_W, SI_DEPTH, SI_EXCLUDE, SI_KIND
from .f24x import add, dot3, mul, sqrt, sub
from .jit import helper

RAY_STACK = 4
OFFSET_REL = 4.0 * 2.0 ** -16
OFFSET_REL_F32 = 4.0 * 2.0 ** -24


@helper
def offset_origin(p, d, sign, out, fx=None, rel=OFFSET_REL):
    """P moved by a few ULPs per axis along (sign = 1) or against (sign = -1) direction d."""
    ft = out.dtype.type
    rel = ft(rel)
    for i in range(3):
        e = mul(rel, abs(p[i]), fx)
        if d[i] > 0:
            out[i] = add(p[i], mul(sign, e, fx), fx)
        elif d[i] < 0:
            out[i] = sub(p[i], mul(sign, e, fx), fx)
        else:
            out[i] = p[i]


@helper
def reflect(d, n, out, fx=None):
    """R = D - 2 (D.N) N."""
    dn = dot3(d, n, fx)
    for i in range(3):
        out[i] = sub(d[i], mul(add(dn, dn, fx), n[i], fx), fx)


@helper
def refract(d, n, a, out, fx=None):
    """Refracted direction for ratio a = n1/n2 into ``out``; False on total internal reflection."""
    c = -dot3(d, n, fx)
    r = sub(1, mul(mul(a, a, fx), sub(1, mul(c, c, fx), fx), fx), fx)
    if not r > 0:
        return False
    k = sub(mul(a, c, fx), sqrt(r, fx), fx)
    for i in range(3):
        out[i] = add(mul(a, d[i], fx), mul(k, n[i], fx), fx)
    return True


@helper
def max3(v):
    return max(v[0], max(v[1], v[2]))


@helper
def push(sf, si, sp, o, d, w, path, depth, exclude, kind):
    """Defer a ray on the per-pixel stack; returns the new stack pointer (unchanged if full)."""
    if sp >= sf.shape[0]:
        return sp
    for i in range(3):
        sf[sp, S_O + i] = o[i]
        sf[sp, S_D + i] = d[i]
        sf[sp, S_W + i] = w[i]
    sf[sp, S_T] = path
    si[sp, SI_DEPTH] = depth
    si[sp, SI_EXCLUDE] = exclude
    si[sp, SI_KIND] = kind
    return sp + 1
