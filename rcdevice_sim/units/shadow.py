"""Shadow unit: the transmittance of a shadow ray through every occluder.

Models: ALGORITHMS.md 5.6 -- a shadow ray is not an any-hit query: it walks every leaf its
interval [t_min, length] crosses and multiplies tau (RGB, starting at 1) by a factor for each
triangle hit with t_min <= t <= length other than the triangle it starts from, counting a
hit only when t lies in the current leaf interval [t0 - 5 ULP, t1 + 10 ULP) and differs from
the previously counted distance (a triangle referenced by several leaves, or the shared edge
of two triangles, is counted once). The factor follows ALGORITHMS 6.10 [inferred]:
* primitive texture_alpha_shadow = 1 and the occluder's material has a diffuse texture: the
  texel at level 0 (bilinear, as 6.7) decides: alpha = 0 passes unchanged, else
  tau_c *= (1 - alpha/256) ** (5 - 4 c/256) with c the texel channel (0..256); each such hit
  counts one texture-shadow ray (REPORT.ray_count_4, the emulator's continuation ray);
* else primitive transmittance_shadow = 1: tau *= the transmit record of the occluder's
  material (f16 expanded as HARDWARE 5.2) with OPTION.color_shadow = 1, or the material's
  transmittance register for all three channels with color_shadow = 0 (grey shadows);
* else the occluder is opaque: tau = 0.
Does not model: the emulator's "r = g = 0, b != 0 forces tau = 0" record quirk (5.6 [bug?]).
Choices: the walk stops as soon as every channel of tau is 0 (the product cannot change, so
the image is the same; only the counters differ from a full walk). A leaf's triangles are
tested one by one in list order with wald_test's fixed-tolerance operations on the leaf-order
records that closest_hit reads (traversal.leaf_test on abi.G_LEAF_F / G_LEAF_I): the record
is next to the previous entry's instead of one load through the list and one through the
primitive index away (faster, the hits and counts bit for bit the same: docs/performance.md).
Testing a leaf's entries 8 at a time in a vectorised loop (a
bit per entry, then the list-order pass for the chunks with a hit) was measured and is not
used: from these rows LLVM gathers every column (slower than the scalar test), and even on
transposed records it lost on the Cornell box (leaves of about 5 entries, most rejected on
t by a branch the predictor learns) what it won on the sphere. Every operation goes
through units/f24x (``fx``); ``top`` and ``tex`` switch the frame's units: ``top`` (0 or
not): without a top level only group 0 is walked;
``tex`` (None or 1, compile-time like ``fx``): without the texture unit no occluder reads a
texel (the device only drops a unit the frame does not use).
"""
from __future__ import annotations

import numpy as np
from .f24x import add, div, is_on, mul, pow_, sub
from .jit import helper, kernel

from rchal.spec.registers import ERR_NONE, ERR_STACK, ERR_WATCHDOG
from ..abi import C_NODES, C_RAY, C_TRIS, FLAG_TEXTURE_ALPHA_SHADOW, FLAG_TRANSMITTANCE_SHADOW, \
    G_GROUPS, G_INFO_UV, G_LEAF_F, G_LEAF_I, G_NODE_F, G_NODE_I, G_TRI_FLAGS, G_TRI_MAT, GB_ROOT, \
    KIND_TEXTURE_SHADOW, LEAF_PRIM, M_TRANS, SH_MATERIALS, SH_TEX_DATA, SH_TEX_TABLE, \
    SH_TRANSMIT, SLOT_DIFFUSE, TT_ENABLE
from .texture import bilinear
from .traversal import ULP5, box_interval, leaf_test, node_step


@helper
def _occluder_factor(p, b, gm, geo, shade, color_shadow, tau, texel, counters, fx=None, tex=1):
    """Multiply ``tau`` by the factor of occluder ``p`` hit at barycentrics (b, gm)."""
    tri_mat, tri_flags, info_uv = geo[G_TRI_MAT], geo[G_TRI_FLAGS], geo[G_INFO_UV]
    materials, transmit, tex_table, tex_data = shade[SH_MATERIALS], shade[SH_TRANSMIT], \
        shade[SH_TEX_TABLE], shade[SH_TEX_DATA]
    ft = tau.dtype.type
    flags = tri_flags[p]
    mat = tri_mat[p]
    if is_on(tex) and flags & FLAG_TEXTURE_ALPHA_SHADOW and tex_table[mat, SLOT_DIFFUSE, TT_ENABLE]:
        b = max(b, ft(0.0))
        gm = max(gm, ft(0.0))
        u = add(add(info_uv[p, 0], mul(b, sub(info_uv[p, 2], info_uv[p, 0], fx), fx), fx),
                mul(gm, sub(info_uv[p, 4], info_uv[p, 0], fx), fx), fx)
        v = add(add(info_uv[p, 1], mul(b, sub(info_uv[p, 3], info_uv[p, 1], fx), fx), fx),
                mul(gm, sub(info_uv[p, 5], info_uv[p, 1], fx), fx), fx)
        bilinear(tex_data, tex_table[mat, SLOT_DIFFUSE], 0, u, v, texel, counters)
        counters[C_RAY + KIND_TEXTURE_SHADOW] += 1
        alpha = texel[3]
        if alpha != 0:
            base = sub(ft(1.0), div(ft(alpha), ft(256.0), fx), fx)
            for c in range(3):
                if base <= 0:
                    tau[c] = 0
                else:
                    e = sub(ft(5.0), div(mul(ft(4.0), ft(texel[c]), fx), ft(256.0), fx), fx)
                    tau[c] = mul(tau[c], pow_(base, e, fx), fx)
    elif flags & FLAG_TRANSMITTANCE_SHADOW:
        if color_shadow:
            for c in range(3):
                tau[c] = mul(tau[c], transmit[mat, c], fx)
        else:
            g = materials[mat, M_TRANS]
            for c in range(3):
                tau[c] = mul(tau[c], g, fx)
    else:
        for c in range(3):
            tau[c] = 0


@kernel
def transmittance(o, d, inv_d, tmin, length, exclude, geo, shade, color_shadow, watchdog,
                  stack_node, stack_t0, stack_t1, tau, texel, counters, fx=None, top=1, tex=1):
    """Multiply ``tau`` (3,) by the transmittance of the ray (o, d) up to ``length``.

    Returns a SIMX error code (0 none, 5 watchdog, 6 stack overflow).
    """
    groups, node_f, node_i, leaf_f, leaf_i = geo[G_GROUPS], geo[G_NODE_F], geo[G_NODE_I], \
        geo[G_LEAF_F], geo[G_LEAF_I]
    ft = tau.dtype.type
    tol = ft(ULP5)
    err = ERR_NONE
    steps = 0
    last_t = ft(-1.0)
    n_nodes = 0
    n_tris = 0
    n_groups = groups.shape[0] if top else min(groups.shape[0], 1)
    for g in range(n_groups):
        t0, t1, hit = box_interval(o, inv_d, groups, g, tmin, length, fx)
        if not hit:
            continue
        node = np.int64(groups[g, GB_ROOT])
        sp = 0
        while True:
            if length <= t0:
                break
            steps += 1
            if steps > watchdog:
                err = ERR_WATCHDOG
                break
            n_nodes += 1
            meta = np.int64(node_i[node, 1])
            if meta & 7 < 3:
                node, t1, sp, ovf = node_step(node, meta, o, d, inv_d, t0, t1, length, node_f,
                                              stack_node, stack_t0, stack_t1, sp, fx)
                if ovf:
                    err = ERR_STACK
                continue
            first = np.uint64(meta >> 3)
            count = np.int64(node_f[node, 0])
            steps += count
            lo = t0 - tol * abs(t0)
            hi = t1 + ft(2.0) * tol * abs(t1)
            for e in range(first, first + np.uint64(count)):
                p = np.int64(leaf_i[e, LEAF_PRIM])
                if p == exclude:
                    continue
                n_tris += 1
                # the fixed tolerance only (traversal: error correction widens a neighbour's
                # edge onto the point the shadow ray starts from)
                t, b, gm, ok = leaf_test(leaf_f, leaf_i, e, o, d, max(tmin, lo), min(length, hi), fx)
                if not ok or not t < hi or t == last_t:
                    continue
                last_t = t
                _occluder_factor(p, b, gm, geo, shade, color_shadow, tau, texel, counters, fx, tex)
                if tau[0] == 0 and tau[1] == 0 and tau[2] == 0:
                    sp = -1
                    break
            if sp <= 0:
                break
            sp -= 1
            node = stack_node[sp]
            t0 = stack_t0[sp]
            t1 = stack_t1[sp]
        if err == ERR_WATCHDOG or sp < 0:
            break
    counters[C_NODES] += n_nodes
    counters[C_TRIS] += n_tris
    return err
