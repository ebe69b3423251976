"""The frame kernel: the per-pixel ray state machine over every unit, in parallel tiles.

Models: ALGORITHMS.md 1 and 7 -- per pixel: primary ray (units/raygen), closest hit
(units/traversal), hit point (units/hitpoint), texture (units/texture), per light a shadow
ray (units/shadow) and the A/D/S terms (units/shading), the mix of 6.5
(pixel += W (1 - refr) sum(A + D) + W sum(S), clamped to 1, then refr *= 1 - max(sum S)),
secondary rays (units/secondary) with the 4-entry per-pixel stack, then the pixel write
(units/framebuffer). Misses: a primary miss is the background; a secondary miss adds
W * background (DESIGN 5, not the emulator's drop). Texture-only primitives (6.9
[inferred]): pixel += W * (texel or diffuse), no light, shadow or secondary ray. Camera
attenuation (6.11) on primary hits when OPTION.camera_atten is set.
Does not model: adaptive rendering, stereo, per-core scheduling; super sampling is the
device's (supersample.py: this kernel renders the sample grid).
Choices: the screen is cut into 16x16 tiles processed in parallel (prange, handed out
TILE_CHUNK at a time, the GIL released); each tile keeps its own counters and scratch
arrays, so the parallel loop shares nothing but the framebuffer; one kernel call per tile
(trace_tile) first traces the tile's primary rays in packets of 4 x 4 (units/packets: the
hits, counts and errors of closest_hit ray by ray, found with one node visit per packet:
the coherent rays share their loads), then runs the per-pixel state machine, where a
secondary ray that misses every group box (the test closest_hit starts with) is a miss
without the traversal call. (1 - max S) is clamped at 0 so that a strong highlight cannot
make the transmitted weight negative. A pixel traces at most MAX_RAYS rays (the stack and
the depth limit already bound it; this is a belt). The first error of a tile and the pixel
it came from are kept in the tile's counters. Every float is the variant's type: the kernels
are compiled once per dtype of the arrays passed in (float32 for f24 and f32, float64 for f64
and f24x) and per type of ``fx`` (units/f24x: None for the bare operations, FX_ON for the
f24x variant, where every operation of the datapath is rounded to f24).
Units (SIMX.units_used, DESIGN 6): ip[IP_UNITS] holds the SIMX_UNITS bits of the units the
frame uses, chosen by the device from its registers and memory; a unit whose bit is clear
is skipped (no shadow ray, no secondary-ray colours or children, only group 0 of the top
level), and the texture unit is moreover compiled out: ``tex`` is a compile-time switch
like ``fx`` (None: no texture unit in the kernel, 1: texture unit). Only the texture unit
is compiled out because only its code, left in, slows a frame that never fetches a texel
more than the noise, and every compiled kernel adds to a cold start (the figures:
docs/performance.md). The image is the same with every unit on (SIMX.force_full,
abi.ALL_UNITS, tex=1). The layouts of the arrays and tuples the kernels take are abi.py's.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange, set_parallel_chunksize

from rchal.spec.registers import UNIT_SECONDARY, UNIT_SHADOW, UNIT_TOP_LEVEL
from .abi import (CAM_DISTANCE, CAM_EYE, C_ERR, C_ERR_ADDR, C_NAN, C_PIXELS, C_RAY,
                  FLAG_TEXTURE_ONLY, FP_BARY_ERR, FP_BG, FP_CA_END, FP_CA_START, FP_CA_W, FP_OFFSET,
                  FP_THRESHOLD, FP_TMIN, G_GROUPS, G_INFO_LOD, G_INFO_N, G_INFO_UV, G_LEAF_F,
                  G_LEAF_I, G_NODES_F, G_NODES_I, G_TRI_FLAGS, G_TRI_MAT, IP_BOUNCE, IP_CAM_ATTEN,
                  IP_COLOR_SHADOW, IP_H, IP_LOD, IP_NORMAL_MAP, IP_ROW0, IP_SHADOW, IP_SHIFTS, IP_STRIDE,
                  IP_UNITS, IP_W, IP_WATCHDOG, KIND_OTHER, KIND_PRIMARY, KIND_REFLECTION,
                  KIND_REFRACTION, KIND_SHADOW, L_TYPE, M_AMB, M_DIFF, M_REFL, M_RIDX, M_SPEC,
                  M_TRANS, N_V, SF_COLS, SH_LIGHTS, SH_MATERIALS, SH_TEX_DATA, SH_TEX_TABLE,
                  SI_COLS, SI_DEPTH, SI_EXCLUDE, SI_KIND, SLOT_DIFFUSE, SLOT_NORMAL, S_D, S_O, S_T,
                  S_W, TT_ENABLE, TYPE_DIRECTIONAL, TYPE_SPOT, V_AD, V_AMB, V_COL, V_D, V_DIFF,
                  V_INV, V_L, V_LINV, V_N, V_O, V_P, V_RD, V_REFL, V_REFR, V_RO, V_RW, V_S, V_SO,
                  V_TAU, V_TD, V_TO, V_TW, V_UV, V_W)
from .units.f24x import add, div, dot3, is_on, mul, sqrt, sub
from .units.jit import helper, kernel

from .units.framebuffer import to_byte
from .units.hitpoint import hit_position, mapped_normal, surface
from .units.raygen import reciprocal
from .units.secondary import RAY_STACK, max3, offset_origin, push, reflect, refract
from .units.shading import distance_attenuation, light_terms, light_vector, spot_factor
from .units.shadow import transmittance
from .units.texture import bilinear, nearest, select_level
from .units.traversal import STACK, box_interval, closest_hit
from .units.packets import LANES, PACKET_STACK, PF_ROWS, SK_ROWS, TILE, primary_hits

TILE_CHUNK = 4
"""Tiles a thread takes at a time (dynamic scheduling: a core shared with another process
must not hold up the frame with a fixed half of the tiles)."""
T_MAX = 3.689e19
"""The distance of "no hit yet": just below the largest f24 magnitude."""
MAX_RAYS = 256


@helper
def _normalise(v, fx=None):
    n = sqrt(dot3(v, v, fx), fx)
    if n > 0:
        for i in range(3):
            v[i] = div(v[i], n, fx)
    return n


@helper
def shade_hit(prim, t, beta, gamma, w, depth, path, kind, cam, fp, ip, geo, shade, v, texel,
              stk_n, stk_t0, stk_t1, counters, fx, tex):
    """Shade one hit into v[V_COL]; prepare its children.

    Inlined into trace_tile (its only caller): as a call, its two scene tuples and a dozen
    arrays are some 200 machine words to pass per hit, a measurable share of a frame
    (docs/performance.md), and the cold compile is the same either way.

    Returns (has reflection child, has refraction child, refraction child's kind, error).
    The children are in rows V_RO/V_RD/V_RW and V_TO/V_TD/V_TW.
    """
    ft = cam.dtype.type
    top = ip[IP_UNITS] & UNIT_TOP_LEVEL
    shd = ip[IP_UNITS] & UNIT_SHADOW
    sec = ip[IP_UNITS] & UNIT_SECONDARY
    tri_mat, tri_flags, info_n, info_uv, info_lod = geo[G_TRI_MAT], geo[G_TRI_FLAGS], geo[G_INFO_N], \
        geo[G_INFO_UV], geo[G_INFO_LOD]
    materials, lights, tex_table, tex_data = shade[SH_MATERIALS], shade[SH_LIGHTS], \
        shade[SH_TEX_TABLE], shade[SH_TEX_DATA]
    o, d, p, n, uv = v[V_O], v[V_D], v[V_P], v[V_N], v[V_UV]
    col, refl, refr, amb, diff = v[V_COL], v[V_REFL], v[V_REFR], v[V_AMB], v[V_DIFF]
    one = ft(1.0)
    zero = ft(0.0)
    err = 0
    hit_position(o, d, t, p, fx)
    mi = tri_mat[prim]
    mat = materials[mi]
    flipped = surface(info_n, info_uv, prim, beta, gamma, d, n, uv, fx)
    # texture: the texel replaces ambient and diffuse
    trow = tex_table[mi, SLOT_DIFFUSE]
    textured = is_on(tex) and trow[TT_ENABLE] != 0
    alpha = 0
    if textured:
        level = select_level(path, info_lod[prim], cam[CAM_DISTANCE], trow, ip[IP_LOD])
        bilinear(tex_data, trow, level, uv[0], uv[1], texel, counters)
        for c in range(3):
            amb[c] = div(ft(texel[c]), ft(256.0), fx)
            diff[c] = amb[c]
        alpha = texel[3]
    else:
        for c in range(3):
            amb[c] = mat[M_AMB + c]
            diff[c] = mat[M_DIFF + c]
    if tri_flags[prim] & FLAG_TEXTURE_ONLY:
        for c in range(3):
            col[c] = min(add(col[c], mul(w[c], diff[c], fx), fx), one)
        return False, False, KIND_REFRACTION, err
    nrow = tex_table[mi, SLOT_NORMAL]
    if is_on(tex) and ip[IP_NORMAL_MAP] and nrow[TT_ENABLE] != 0:
        level = select_level(path, info_lod[prim], cam[CAM_DISTANCE], nrow, ip[IP_LOD])
        nearest(tex_data, nrow, level, uv[0], uv[1], texel, counters)
        flipped = mapped_normal(info_n, prim, texel, d, n, fx)
    a = mat[M_RIDX]
    if flipped and a != 0:
        a = div(one, a, fx)
    # camera attenuation (fog to the background) on primary hits
    if kind == KIND_PRIMARY and ip[IP_CAM_ATTEN]:
        k = one
        if path > fp[FP_CA_END]:
            k = zero
        elif path > fp[FP_CA_START]:
            den = add(add(fp[FP_CA_W], mul(fp[FP_CA_W + 1], t, fx), fx),
                      mul(mul(fp[FP_CA_W + 2], t, fx), t, fx), fx)
            k = div(one, den, fx) if den != 0 else one
        for c in range(3):
            col[c] = min(add(col[c], mul(mul(w[c], sub(one, k, fx), fx), fp[FP_BG + c], fx), fx), one)
            w[c] = mul(w[c], k, fx)
    # colours of the secondary rays (6.6)
    passthrough = False
    for c in range(3):
        refl[c] = zero
        refr[c] = zero
    if sec and depth < ip[IP_BOUNCE]:
        if mat[M_REFL] != 0:
            for c in range(3):
                refl[c] = mul(mat[M_REFL], mat[M_SPEC + c], fx)
        if mat[M_TRANS] != 0:
            for c in range(3):
                refr[c] = mat[M_TRANS]
        if textured:
            if alpha != 0:
                f = sub(one, div(ft(alpha), ft(256.0), fx), fx)
                for c in range(3):
                    refl[c] = mul(refl[c], f, fx)
                    refr[c] = mul(refr[c], f, fx)
            else:
                for c in range(3):
                    refl[c] = zero
                    refr[c] = one
                a = one
                passthrough = True
    # lights
    ad, s, tau, lv, linv, so = v[V_AD], v[V_S], v[V_TAU], v[V_L], v[V_LINV], v[V_SO]
    for c in range(3):
        ad[c] = zero
        s[c] = zero
    tmin = fp[FP_TMIN]
    for li in range(lights.shape[0]):
        light = lights[li]
        dist = ft(light_vector(light, p, lv, fx))
        ln = _normalise(lv, fx)
        typ = light[L_TYPE]
        if typ == TYPE_DIRECTIONAL:
            valid = dist >= 0
        else:
            valid = dot3(n, lv, fx) > 0 and ln > 0
        factor = distance_attenuation(light, dist, fx)
        if typ == TYPE_SPOT:
            sf, inside = spot_factor(light, lv, fx)
            factor = mul(factor, sf, fx)
            valid = valid and inside
        if shd and ip[IP_SHADOW]:
            for c in range(3):
                tau[c] = one if valid else zero
            if valid:
                counters[C_RAY + KIND_SHADOW] += 1
                offset_origin(p, d, -one, so, fx, fp[FP_OFFSET])
                reciprocal(lv, linv, fx)
                e = transmittance(so, lv, linv, tmin, dist, prim, geo, shade, ip[IP_COLOR_SHADOW],
                                  ip[IP_WATCHDOG], stk_n, stk_t0, stk_t1, tau, texel, counters,
                                  fx, top, tex)
                if e and not err:
                    err = e
        else:
            for c in range(3):
                tau[c] = one
        light_terms(mat, amb, diff, light, n, lv, d, tau, ft(factor), ad, s, fx)
    # the mix (6.5)
    for c in range(3):
        col[c] = min(add(add(col[c], mul(mul(ad[c], sub(one, refr[c], fx), fx), w[c], fx), fx),
                         mul(s[c], w[c], fx), fx), one)
    if not sec:
        return False, False, KIND_REFRACTION, err
    m = max(sub(one, max3(s), fx), zero)
    for c in range(3):
        refr[c] = mul(refr[c], m, fx)
    # children (6.6)
    has_refl = refl[0] != 0 or refl[1] != 0 or refl[2] != 0
    has_refr = refr[0] != 0 or refr[1] != 0 or refr[2] != 0
    if not (has_refl or has_refr) or depth >= ip[IP_BOUNCE]:
        return False, False, KIND_REFRACTION, err
    rw, tw = v[V_RW], v[V_TW]
    for c in range(3):
        rw[c] = mul(w[c], refl[c], fx)
    if has_refr:
        if refract(d, n, a, v[V_TD], fx):
            _normalise(v[V_TD], fx)
            offset_origin(p, d, one, v[V_TO], fx, fp[FP_OFFSET])
            for c in range(3):
                tw[c] = mul(w[c], refr[c], fx)
        else:  # total internal reflection: one reflection ray carries both weights
            has_refr = False
            has_refl = True
            for c in range(3):
                rw[c] = mul(w[c], add(refr[c], refl[c], fx), fx)
    if has_refl:
        reflect(d, n, v[V_RD], fx)
        _normalise(v[V_RD], fx)
        offset_origin(p, d, -one, v[V_RO], fx, fp[FP_OFFSET])
    thr = fp[FP_THRESHOLD]
    if thr > 0:
        if has_refl and max3(rw) < thr:
            has_refl = False
        if has_refr and max3(tw) < thr:
            has_refr = False
    return has_refl, has_refr, KIND_OTHER if passthrough else KIND_REFRACTION, err


@helper
def _load(v, row_o, row_d, row_w):
    for i in range(3):
        v[V_O, i] = v[row_o, i]
        v[V_D, i] = v[row_d, i]
        v[V_W, i] = v[row_w, i]


@kernel
def trace_tile(tx, ty, cam, fp, ip, geo, shade, fb, v, texel, stk_n, stk_t0, stk_t1, sf, si,
               pk, counters, fx, tex):
    """Trace the pixels of tile (tx, ty) into ``fb``; one call per tile, a loop per pixel.

    The primary rays are traced first, in packets (units/packets; ``pk``: their scratch and
    the per-pixel results), the other rays of each pixel one by one.
    """
    ft = cam.dtype.type
    top = ip[IP_UNITS] & UNIT_TOP_LEVEL
    groups, node_f, node_i, leaf_f, leaf_i = geo[G_GROUPS], geo[G_NODES_F], geo[G_NODES_I], \
        geo[G_LEAF_F], geo[G_LEAF_I]
    width = ip[IP_W]
    height = ip[IP_H]
    stride = ip[IP_STRIDE]
    watchdog = ip[IP_WATCHDOG]
    s0 = np.uint32(ip[IP_SHIFTS])
    s1 = np.uint32(ip[IP_SHIFTS + 1])
    s2 = np.uint32(ip[IP_SHIFTS + 2])
    tmin = fp[FP_TMIN]
    tmax = ft(T_MAX)
    o, d, w, col = v[V_O], v[V_D], v[V_W], v[V_COL]
    pf, sk_n, sk_f, res_f, res_i = pk
    primary_hits(tx, ty, width, height, cam, tmin, tmax, groups, node_f, node_i, leaf_f, leaf_i,
                 watchdog, pf, sk_n, sk_f, v, stk_n, stk_t0, stk_t1, res_f, res_i, counters, fx,
                 top, fp[FP_BARY_ERR], ip[IP_ROW0])
    # a primary miss is the background (the state machine below would find the same word)
    bg = fp[FP_BG:FP_BG + 3]
    bg_word = (np.uint32(to_byte(bg[0])) << s0) | (np.uint32(to_byte(bg[1])) << s1) | \
        (np.uint32(to_byte(bg[2])) << s2)
    bg_nan = bg[0] != bg[0] or bg[1] != bg[1] or bg[2] != bg[2]
    for yy in range(TILE):
        y = ty * TILE + yy
        if y >= height:
            break
        for xx in range(TILE):
            x = tx * TILE + xx
            if x >= width:
                break
            counters[C_PIXELS] += 1
            # the ray state machine of one pixel; the primary ray's direction and hit are the
            # packet's (units/packets computed them with raygen and closest_hit)
            k = yy * TILE + xx
            if res_i[k, 0] < 0 and res_i[k, 1] == 0:
                counters[C_RAY + KIND_PRIMARY] += 1
                if bg_nan:
                    counters[C_NAN] += 1
                fb[y * stride + x] = bg_word
                continue
            for c in range(3):
                col[c] = ft(0.0)
                w[c] = ft(1.0)
                o[c] = cam[CAM_EYE + c]
                d[c] = res_f[k, 3 + c]
            # typed int64 from the start: a literal first value (Literal[int](0)) would make
            # numba compile closest_hit and shade_hit once more for it (a cold start's bulk)
            depth = np.int64(0)
            path = ft(0.0)
            exclude = np.int64(-1)
            kind = np.int64(KIND_PRIMARY)
            sp = 0
            err = 0
            for _ray in range(MAX_RAYS):
                counters[C_RAY + kind] += 1
                prim = -1
                t = b = g = ft(0.0)
                boxed = False
                if _ray == 0:  # the primary ray: its hit is the packet's
                    prim = res_i[k, 0]
                    t, b, g = res_f[k, 0], res_f[k, 1], res_f[k, 2]
                    if res_i[k, 1] and not err:
                        err = res_i[k, 1]
                else:
                    reciprocal(d, v[V_INV], fx)
                    # the group boxes first, here: a ray that misses them all is a miss
                    # without the call (closest_hit would find the same)
                    for gi in range(groups.shape[0] if top else min(groups.shape[0], 1)):
                        if box_interval(o, v[V_INV], groups, gi, tmin, tmax, fx)[2]:
                            boxed = True
                            break
                if boxed:
                    prim, t, b, g, e = closest_hit(v, tmin, tmax, exclude, groups, node_f, node_i,
                                                   leaf_f, leaf_i, watchdog, stk_n, stk_t0,
                                                   stk_t1, counters, fx, top, fp[FP_BARY_ERR])
                    if e and not err:
                        err = e
                spawned = False
                if prim < 0:
                    for c in range(3):
                        if kind == KIND_PRIMARY:
                            col[c] = fp[FP_BG + c]
                        else:
                            col[c] = min(add(col[c], mul(w[c], fp[FP_BG + c], fx), fx), ft(1.0))
                else:
                    path = add(path, t, fx)
                    has_refl, has_refr, rkind, e = shade_hit(prim, t, b, g, w, depth, path, kind,
                                                             cam, fp, ip, geo, shade, v, texel,
                                                             stk_n, stk_t0, stk_t1, counters, fx,
                                                             tex)
                    if e and not err:
                        err = e
                    if has_refl or has_refr:
                        spawned = True
                        depth += 1
                        exclude = prim
                        if has_refl and has_refr:
                            if max3(v[V_TW]) > max3(v[V_RW]):
                                sp = push(sf, si, sp, v[V_TO], v[V_TD], v[V_TW], path, depth, prim,
                                          rkind)
                                _load(v, V_RO, V_RD, V_RW)
                                kind = KIND_REFLECTION
                            else:
                                sp = push(sf, si, sp, v[V_RO], v[V_RD], v[V_RW], path, depth, prim,
                                          KIND_REFLECTION)
                                _load(v, V_TO, V_TD, V_TW)
                                kind = rkind
                        elif has_refl:
                            _load(v, V_RO, V_RD, V_RW)
                            kind = KIND_REFLECTION
                        else:
                            _load(v, V_TO, V_TD, V_TW)
                            kind = rkind
                if not spawned:
                    if sp == 0:
                        break
                    sp -= 1
                    for i in range(3):
                        o[i] = sf[sp, S_O + i]
                        d[i] = sf[sp, S_D + i]
                        w[i] = sf[sp, S_W + i]
                    path = sf[sp, S_T]
                    depth = si[sp, SI_DEPTH]
                    exclude = si[sp, SI_EXCLUDE]
                    kind = si[sp, SI_KIND]
            if err and counters[C_ERR] == 0:
                counters[C_ERR] = err
                counters[C_ERR_ADDR] = y * width + x
            if col[0] != col[0] or col[1] != col[1] or col[2] != col[2]:
                counters[C_NAN] += 1
            fb[y * stride + x] = (np.uint32(to_byte(col[0])) << s0) | \
                (np.uint32(to_byte(col[1])) << s1) | (np.uint32(to_byte(col[2])) << s2)


@njit(cache=True, parallel=True, nogil=True)
def render_tiles(cam, fp, ip, geo, shade, fb, tile_counters, fx, tex):
    """The parallel loop over the tiles; the GIL is released for the whole frame (a link
    server keeps answering its keepalives meanwhile)."""
    width = ip[IP_W]
    height = ip[IP_H]
    tiles_x = (width + TILE - 1) // TILE
    tiles_y = (height + TILE - 1) // TILE
    for tile in prange(tiles_x * tiles_y):
        v = np.zeros((N_V, 3), dtype=cam.dtype)
        texel = np.zeros(4, dtype=np.int64)
        stk_n = np.empty(STACK, dtype=np.int64)
        stk_t0 = np.empty(STACK, dtype=cam.dtype)
        stk_t1 = np.empty(STACK, dtype=cam.dtype)
        sf = np.empty((RAY_STACK, SF_COLS), dtype=cam.dtype)
        si = np.empty((RAY_STACK, SI_COLS), dtype=np.int64)
        pk = (np.empty(PF_ROWS * LANES, dtype=cam.dtype), np.empty(PACKET_STACK, dtype=np.int64),
              np.empty((PACKET_STACK, SK_ROWS * LANES), dtype=cam.dtype),
              np.empty((TILE * TILE, 6), dtype=cam.dtype), np.empty((TILE * TILE, 2), dtype=np.int64))
        trace_tile(tile % tiles_x, tile // tiles_x, cam, fp, ip, geo, shade, fb, v, texel, stk_n,
                   stk_t0, stk_t1, sf, si, pk, tile_counters[tile], fx, tex)


def render_frame(cam, fp, ip, geo, shade, fb, tile_counters, fx=None, tex=1) -> None:
    """Render into ``fb`` (uint32 words of the framebuffer, row stride ip[IP_STRIDE]).

    ``fx``: None, or units.f24x.FX_ON for the f24x arithmetic; ``tex``: None compiles the
    texture unit out (the frame enables no texture), 1 keeps it; ip[IP_UNITS]: the units.

    Runs render_tiles with dynamic scheduling, TILE_CHUNK tiles at a time (set from here:
    inside a jitted function the setting would make it uncacheable).
    """
    chunk = set_parallel_chunksize(TILE_CHUNK)
    try:
        render_tiles(cam, fp, ip, geo, shade, fb, tile_counters, fx, tex)
    finally:
        set_parallel_chunksize(chunk)
