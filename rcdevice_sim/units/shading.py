"""Shading unit: the per-light ambient, diffuse and specular terms of a hit.

Models: ALGORITHMS.md 6.1 (interpolated normal, flipped to face the ray), 6.3 light factors
(spot cone with falloff, distance attenuation between start and end), 6.4 the per-light
terms with the extra n.l on specular, 6.5 accumulation of sum(A + D) and sum(S).
Does not model here: shadow rays (the caller passes the transmittance), textures, normal
maps, secondary rays -- those live in their own units.
Choices: the light's shadow-ray direction is d = position - P for point and spot lights and
-direction for directional lights (length = direction . (P - position)), as 6.2 states;
cos_in = cos_out gives a hard cone edge; a zero attenuation denominator gives the f24
maximum (the hardware's x/0), a negative one its negative reciprocal (no clamp, 6.3): the
frame's final clamp takes care of both. Every operation goes through units/f24x (``fx``:
None bare, FX_ON rounded to f24 for the f24x variant).
"""
from __future__ import annotations

from rchal.spec.numformats import F24_MAX
from ..abi import L_AMB, L_ATT_END, L_ATT_ON, L_ATT_START, L_ATT_W, L_COS_IN, L_COS_OUT, L_DIFF, \
    L_DIR, L_FALLOFF, L_POS, L_SPEC, L_TYPE, M_EXP, M_LEVEL, M_SPEC, TYPE_DIRECTIONAL
from .f24x import add, div, dot3, mul, pow_, sqrt, sub
from .jit import helper


@helper
def light_vector(light, p, out, fx=None):
    """Unnormalised direction towards the light and its length (t_max of the shadow ray)."""
    if light[L_TYPE] == TYPE_DIRECTIONAL:
        length = 0.0
        for i in range(3):
            out[i] = -light[L_DIR + i]
            length = add(length, mul(light[L_DIR + i], sub(p[i], light[L_POS + i], fx), fx), fx)
        return length
    for i in range(3):
        out[i] = sub(light[L_POS + i], p[i], fx)
    return sqrt(dot3(out, out, fx), fx)


@helper
def spot_factor(light, lhat, fx=None):
    """(factor, inside the outer cone) of a spot light for the unit vector towards it."""
    c = -add(add(mul(light[L_DIR], lhat[0], fx), mul(light[L_DIR + 1], lhat[1], fx), fx),
             mul(light[L_DIR + 2], lhat[2], fx), fx)
    cin = light[L_COS_IN]
    cout = light[L_COS_OUT]
    if c < cout:
        return 0.0, False
    if c > cin or cin == cout:
        return 1.0, True
    base = div(sub(c, cout, fx), sub(cin, cout, fx), fx)
    if base <= 0:
        return 0.0, True
    return pow_(base, light[L_FALLOFF], fx), True


@helper
def distance_attenuation(light, dist, fx=None):
    if light[L_ATT_ON] == 0:
        return 1.0
    if dist <= light[L_ATT_START]:
        return 1.0
    if dist > light[L_ATT_END]:
        return 0.0
    den = add(add(light[L_ATT_W], mul(light[L_ATT_W + 1], dist, fx), fx),
              mul(mul(light[L_ATT_W + 2], dist, fx), dist, fx), fx)
    if den == 0:
        return F24_MAX
    return div(1.0, den, fx)


@helper
def light_terms(mat, amb, diff, light, n, lhat, d, tau, factor, ad, s, fx=None):
    """Add the ambient + diffuse (into ``ad``) and specular (into ``s``) terms of one light.

    ``amb`` and ``diff`` are the surface colours (material or texel); ``tau`` the shadow
    transmittance (3,), ``factor`` the attenuation times spot factor.
    """
    ft = ad.dtype.type
    for c in range(3):
        a = mul(amb[c], light[L_AMB + c], fx)
        if a > 0:
            ad[c] = add(ad[c], a, fx)
    ndl = dot3(n, lhat, fx)
    if ndl <= 0:
        return
    for c in range(3):
        ad[c] = add(ad[c], mul(mul(mul(mul(diff[c], light[L_DIFF + c], fx), tau[c], fx), ndl, fx),
                               factor, fx), fx)
    level = mat[M_LEVEL]
    if level <= 0:
        return
    rv = 0.0
    for i in range(3):
        r = sub(mul(mul(ft(2.0), ndl, fx), n[i], fx), lhat[i], fx)
        rv = add(rv, mul(r, -d[i], fx), fx)
    if rv <= 0:
        return
    p = pow_(rv, mat[M_EXP], fx)
    for c in range(3):
        k = mul(mul(mul(mul(mul(mul(ndl, level, fx), factor, fx), mat[M_SPEC + c], fx),
                        light[L_SPEC + c], fx), tau[c], fx), p, fx)
        s[c] = add(s[c], k, fx)
