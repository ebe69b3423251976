"""Primary-ray packets: the traversal unit's walk for a block of neighbouring pixels at once.

Models: nothing new -- the hits are those of traversal.closest_hit for each ray on its own,
bit for bit, with the same node-step and triangle-test counts (tested): the walk of 5.4 and
the leaves of 5.5 with the Wald test of 5.8, written for PACKET_W x PACKET_H rays that share
each node visit. The hardware traces its rays one by one; this is the model's speed choice
for the rays that are coherent: the primary rays of a tile.
How the packet keeps each ray's own walk: every ray (lane) keeps its interval, closest hit
and an active flag; at an inner node each active lane takes its own case of 5.4 (near only,
far only, both) and the packet goes to the near child with the lanes that go there and
pushes the far child with the lanes that go there (their intervals on the stack). As long
as the lanes agree on which child is near (always for rays from one eye, except when the
eye is on the split plane and the directions' signs differ), each lane meets its nodes in
the order of its own depth-first walk, so its closest hit, its ties and its early exit
("t_hit <= t0": the lane is done with the group) are its own.
Does not model: anything of its own. Choices: a packet falls back to closest_hit for each of
its rays (the packet's counts dropped) whenever it cannot reproduce the single-ray walk
exactly: the lanes disagree on the near child, the packet's step count (at least every
lane's) passes the watchdog, the packet's stack is full (a lane's own stack depth is at most
the packet's, so its overflow error is found by the fallback), or a primitive index is too
large to be held exactly in the lane state's float type (2^24). Pixels outside the screen
are inactive lanes.
Speed: the lane loops compute both sides of every decision and select (no branch per lane),
with each lane's state in one flat array at constant offsets (row * LANES + lane). The rows
that depend on an axis are reached through one call per axis value with the axis a literal
constant (numba compiles a version per value; LLVM cannot vectorise loads at a run-time row
against stores to the fixed rows, so an np.int64 axis, one version, is several times
slower). So LLVM turns most lane loops into SIMD operations, and a node or a triangle
record is read once per packet. The operations and their order are closest_hit's, and IEEE
arithmetic is the same in a SIMD lane, so the hits are identical. 4 x 4 lanes: fewer are
slower, more are no faster; the helpers are called, not inlined at numba IR level
(jit.INLINED): inlining gains little and costs a cold start much (the figures of these
choices: docs/performance.md).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .f24x import add, div, mul, sub
from .jit import helper
from .raygen import inverse, pixel_direction
from ..abi import C_NODES, C_TRIS, CAM_EYE, GB_MAX, GB_MIN, GB_ROOT, LEAF_AXIS, LEAF_PRIM
from .traversal import BARY_CAP, BARY_EPS, ULP5, closest_hit, inside_score

TILE = 16
"""The pipeline's tile side (pipeline.TILE is this one)."""
PACKET_W, PACKET_H = 4, 4
"""A packet: 4 x 4 neighbouring pixels of a tile (TILE is a multiple of both)."""
LANES = PACKET_W * PACKET_H
PACKET_STACK = 64
"""The packet's stack: its entries are far children of nodes on the current path, so a tree
of depth up to 64 never fills it (the vendor's builder stays far below)."""
PRIM_EXACT = 1 << 24
"""Primitive indices below this are exact in the lane state (float32 has 24 bits)."""

# rows of the lane state (flags are 0 or 1; the closest primitive is held as a float)
R_O, R_D, R_INV = 0, 3, 6
R_T0, R_T1, R_BT, R_BB, R_BG, R_BP, R_HIT, R_ACT, R_DONE, R_F0, R_F1, R_FACT, R_VALID = \
    range(9, 22)
PF_ROWS = 22
SK_ROWS = 3
"""A stack entry: the far child's t0, t1 and lane flags (rows R_F0, R_F1, R_FACT)."""


@njit(cache=True, inline="always")
def _lane_visit(pf, j):
    """Lane ``j``'s early exit at a node visit (5.4: "t_hit <= t0", the lane is then done
    with the group): whether it stays active (written to R_ACT later by the caller)."""
    ft = pf.dtype.type
    act = pf[R_ACT * LANES + j] != 0
    term = act & (pf[R_HIT * LANES + j] != 0) & (pf[R_BT * LANES + j] <= pf[R_T0 * LANES + j])
    pf[R_DONE * LANES + j] = ft(1.0) if term else pf[R_DONE * LANES + j]
    return act & (not term)


@helper
def _visit(pf):
    """The visit of a leaf in every lane; the number of lanes still active."""
    ft = pf.dtype.type
    n = 0
    for j in range(LANES):
        act = _lane_visit(pf, j)
        pf[R_ACT * LANES + j] = ft(1.0) if act else ft(0.0)
        n += act
    return n


@helper
def _step(pf, s, axis, fx):
    """The visit and the node step of 5.4 in every lane, on split ``s`` of axis
    ``axis`` (a constant at each call). Leaves rows R_ACT / R_T1 as the near child's (its
    lanes, their t1) and R_FACT / R_F0 / R_F1 as the far child's (its lanes, their
    interval). Returns (active lanes, those whose near child is the left one, lanes to the
    near child, lanes to the far child)."""
    ft = pf.dtype.type
    tol = ft(ULP5)
    n_act = 0
    n_left = 0
    n_near = 0
    n_far = 0
    for j in range(LANES):
        act = _lane_visit(pf, j)
        oa = pf[(R_O + axis) * LANES + j]
        left = (oa < s) | ((oa == s) & (pf[(R_D + axis) * LANES + j] <= 0))
        tp = mul(sub(s, oa, fx), pf[(R_INV + axis) * LANES + j], fx)
        t0 = pf[R_T0 * LANES + j]
        t1 = pf[R_T1 * LANES + j]
        case_a = (tp > t1 + tol * abs(t1)) | (tp <= 0)
        case_b = (not case_a) & (tp < t0 - tol * abs(t0))
        case_c = not (case_a | case_b)
        go_near = act & (not case_b)
        go_far = act & (case_b | (case_c & (tp < pf[R_BT * LANES + j])))
        pf[R_ACT * LANES + j] = ft(1.0) if go_near else ft(0.0)
        pf[R_T1 * LANES + j] = tp if case_c else t1
        pf[R_F0 * LANES + j] = max(t0, tp) if case_c else t0
        pf[R_F1 * LANES + j] = t1
        pf[R_FACT * LANES + j] = ft(1.0) if go_far else ft(0.0)
        n_act += act
        n_left += act & left
        n_near += go_near
        n_far += go_far
    return n_act, n_left, n_near, n_far


@helper
def _triangle(pf, rec, p, k, u, v, tmin, bary_err, fx):
    """The Wald test (5.8) of record ``rec`` (leaf_f row: bd cd bnu bnv cnu cnv nd nu nv) of
    primitive ``p`` in every active lane, keeping each lane's closest hit as closest_hit
    does; ``k``, ``u``, ``v``: the projection axis and the other two (constants at each
    call)."""
    ft = pf.dtype.type
    eps = ft(BARY_EPS)
    cap = ft(BARY_CAP)
    lim = ft(1.0) + eps
    one = ft(1.0)
    r0, r1, r2, r3, r4, r5, nd, nu, nv = rec[0], rec[1], rec[2], rec[3], rec[4], rec[5], rec[6], \
        rec[7], rec[8]
    fp = ft(p)
    is_hit = ft(1.0) if p >= 0 else ft(0.0)
    for j in range(LANES):
        du = pf[(R_D + u) * LANES + j]
        dv = pf[(R_D + v) * LANES + j]
        ou = pf[(R_O + u) * LANES + j]
        ov = pf[(R_O + v) * LANES + j]
        den = add(add(pf[(R_D + k) * LANES + j], mul(nu, du, fx), fx), mul(nv, dv, fx), fx)
        nonzero = den != 0
        t = div(sub(sub(nd, pf[(R_O + k) * LANES + j], fx), add(mul(nu, ou, fx), mul(nv, ov, fx), fx),
                    fx), den if nonzero else one, fx)
        bt = pf[R_BT * LANES + j]
        hu = add(ou, mul(t, du, fx), fx)
        hv = add(ov, mul(t, dv, fx), fx)
        b = add(add(r0, mul(r2, hu, fx), fx), mul(r3, hv, fx), fx)
        gm = add(add(r1, mul(r4, hu, fx), fx), mul(r5, hv, fx), fx)
        bg = add(b, gm, fx)
        inside = (b >= -eps) & (gm >= -eps) & (bg <= lim)
        # the error correction of closest_hit, computed in every lane
        eb = min(max(eps, bary_err * (abs(r0) + abs(r2 * hu) + abs(r3 * hv))), cap)
        eg = min(max(eps, bary_err * (abs(r1) + abs(r4 * hu) + abs(r5 * hv))), cap)
        inside = inside | ((b >= -eb) & (gm >= -eg) & (bg <= one + eb + eg))
        ok = (pf[R_ACT * LANES + j] != 0) & nonzero & (t >= tmin) & (t <= bt) & inside
        bb = pf[R_BB * LANES + j]
        bgm = pf[R_BG * LANES + j]
        better = ok & ((t < bt) | ((t == bt) & (pf[R_HIT * LANES + j] != 0) &
                                   (inside_score(b, gm) > inside_score(bb, bgm))))
        pf[R_BT * LANES + j] = t if better else bt
        pf[R_BB * LANES + j] = b if better else bb
        pf[R_BG * LANES + j] = gm if better else bgm
        pf[R_BP * LANES + j] = fp if better else pf[R_BP * LANES + j]
        pf[R_HIT * LANES + j] = is_hit if better else pf[R_HIT * LANES + j]


@helper
def _walk(pf, sk_n, sk_f, tmin, tmax, groups, node_f, node_i, leaf_f, leaf_i, watchdog, fx, top,
          bary_err):
    """The closest hits of the packet's valid lanes: (node steps, triangle tests, exact).

    ``exact`` is False when the packet gave up (module docstring) and its lanes must be
    traced alone. The watchdog is checked on the packet's step count, which is at least
    every lane's (a lane steps only where the packet does).
    """
    ft = pf.dtype.type
    zero = ft(0.0)
    one = ft(1.0)
    one_u = np.uint64(1)
    n_nodes = 0
    n_tris = 0
    steps = 0
    for j in range(LANES):
        pf[R_BT * LANES + j] = ft(tmax)
        pf[R_BB * LANES + j] = zero
        pf[R_BG * LANES + j] = zero
        pf[R_BP * LANES + j] = ft(-1.0)
        pf[R_HIT * LANES + j] = zero
    n_groups = groups.shape[0] if top else min(groups.shape[0], 1)
    for g in range(n_groups):
        n_act = 0
        for j in range(LANES):
            # traversal.box_interval in every lane
            near = ft(-np.inf)
            far = ft(np.inf)
            for a in range(3):
                o = pf[(R_O + a) * LANES + j]
                inv = pf[(R_INV + a) * LANES + j]
                t1 = mul(sub(groups[g, GB_MIN + a], o, fx), inv, fx)
                t2 = mul(sub(groups[g, GB_MAX + a], o, fx), inv, fx)
                lo = t2 if t1 > t2 else t1
                hi = t1 if t1 > t2 else t2
                near = lo if lo > near else near
                far = hi if hi < far else far
            bt = pf[R_BT * LANES + j]
            hit = (pf[R_VALID * LANES + j] != 0) & (far >= near) & (bt > near) & (far > 0)
            pf[R_T0 * LANES + j] = max(tmin, near)
            pf[R_T1 * LANES + j] = min(bt, far)
            pf[R_ACT * LANES + j] = one if hit else zero
            pf[R_DONE * LANES + j] = zero
            n_act += hit
        if n_act == 0:
            continue
        node = np.uint64(np.int64(groups[g, GB_ROOT]))
        sp = 0
        while True:
            n2 = node + node
            meta = np.uint64(node_i[n2 + one_u])
            axis = meta & np.uint64(7)
            if axis < np.uint64(3):
                s = node_f[n2]
                if axis == np.uint64(0):
                    n_act, n_left, n_near, n_far = _step(pf, s, 0, fx)
                elif axis == np.uint64(1):
                    n_act, n_left, n_near, n_far = _step(pf, s, 1, fx)
                else:
                    n_act, n_left, n_near, n_far = _step(pf, s, 2, fx)
            else:
                n_act = _visit(pf)
            if n_act:
                steps += 1
                if steps > watchdog:
                    return n_nodes, n_tris, False
                n_nodes += n_act
                if axis < np.uint64(3):
                    if n_left != 0 and n_left != n_act:
                        return n_nodes, n_tris, False
                    lo_node = node + one_u
                    hi_node = meta >> np.uint64(3)
                    if n_near:
                        if n_far:
                            if sp >= PACKET_STACK:
                                return n_nodes, n_tris, False
                            sk_n[sp] = np.int64(lo_node if n_left == 0 else hi_node)
                            for r in range(SK_ROWS * LANES):
                                sk_f[sp, r] = pf[R_F0 * LANES + r]
                            sp += 1
                        node = hi_node if n_left == 0 else lo_node
                    else:
                        for j in range(LANES):
                            pf[R_ACT * LANES + j] = pf[R_FACT * LANES + j]
                            pf[R_T0 * LANES + j] = pf[R_F0 * LANES + j]
                            pf[R_T1 * LANES + j] = pf[R_F1 * LANES + j]
                        node = lo_node if n_left == 0 else hi_node
                    continue
                # a leaf (5.5): every list entry against every active lane
                first = meta >> np.uint64(3)
                count = np.int64(node_f[n2])
                steps += count
                for e in range(first, first + np.uint64(count)):
                    p = np.int64(leaf_i[e, LEAF_PRIM])
                    if p == -1:  # closest_hit's exclusion of the primitive -1
                        continue
                    if p >= PRIM_EXACT:
                        return n_nodes, n_tris, False
                    n_tris += n_act
                    k = leaf_i[e, LEAF_AXIS]
                    if k == 0:
                        _triangle(pf, leaf_f[e], p, 0, 1, 2, tmin, bary_err, fx)
                    elif k == 1:
                        _triangle(pf, leaf_f[e], p, 1, 2, 0, tmin, bary_err, fx)
                    else:
                        _triangle(pf, leaf_f[e], p, 2, 0, 1, tmin, bary_err, fx)
            # the next entry of the stack (its lanes that are not done with the group)
            if sp == 0:
                break
            sp -= 1
            node = np.uint64(sk_n[sp])
            for r in range(SK_ROWS * LANES):
                pf[R_F0 * LANES + r] = sk_f[sp, r]
            for j in range(LANES):
                pf[R_ACT * LANES + j] = pf[R_FACT * LANES + j] if pf[R_DONE * LANES + j] == 0 else zero
                pf[R_T0 * LANES + j] = pf[R_F0 * LANES + j]
                pf[R_T1 * LANES + j] = pf[R_F1 * LANES + j]
    return n_nodes, n_tris, True


@njit(cache=True, _nrt=False, error_model="numpy")
def primary_hits(tx, ty, width, height, cam, tmin, tmax, groups, node_f, node_i, leaf_f, leaf_i,
                 watchdog, pf, sk_n, sk_f, ray, stk_n, stk_t0, stk_t1, res_f, res_i, counters,
                 fx=None, top=1, bary_err=0.0, row0=0):
    """Closest hits of the primary rays of the TILE x TILE tile (tx, ty) of the screen.

    Writes res_i[k] = (prim, error) and res_f[k] = (t, beta, gamma, direction) of the tile's pixel
    k = yy * TILE + xx (pixels off the screen are left alone): closest_hit's results for the
    ray from the eye (CAM_EYE) through the pixel (of row ``row0`` + y of the full frame: a
    band of several boards computes the full frame's rays). ``cam`` is the pipeline's camera vector;
    ``pf``, ``sk_n``, ``sk_f`` the packet's scratch (PF_ROWS * LANES, PACKET_STACK,
    (PACKET_STACK, SK_ROWS * LANES)); ``ray`` ((3, 3) or more rows) and ``stk_*``
    closest_hit's scratch for the fallback. Node steps and triangle tests are added to
    ``counters`` as closest_hit adds them. Compiled with numpy's error model: a lane's
    division by a zero denominator gives inf instead of a check (the lane is masked).
    Returns the number of packets whose rays were traced alone (module docstring).
    """
    ft = pf.dtype.type
    alone = 0
    # the camera's values as a tuple: no load in the lane loop below, which then vectorises
    cv = (cam[0], cam[1], cam[2], cam[3], cam[4], cam[5], cam[6], cam[7], cam[8], cam[9],
          cam[10], cam[11], cam[12], cam[13], cam[14], cam[15], cam[16])
    for py in range(0, TILE, PACKET_H):
        for px in range(0, TILE, PACKET_W):
            n_valid = 0
            for j in range(LANES):
                # the primary ray of the lane's pixel (units/raygen)
                x = tx * TILE + px + j % PACKET_W
                y = ty * TILE + py + j // PACKET_W
                valid = (x < width) & (y < height)
                d0, d1, d2 = pixel_direction(cv, x, y + row0, fx)
                pf[R_VALID * LANES + j] = ft(1.0) if valid else ft(0.0)
                pf[R_O * LANES + j] = cv[CAM_EYE]
                pf[(R_O + 1) * LANES + j] = cv[CAM_EYE + 1]
                pf[(R_O + 2) * LANES + j] = cv[CAM_EYE + 2]
                pf[R_D * LANES + j] = d0
                pf[(R_D + 1) * LANES + j] = d1
                pf[(R_D + 2) * LANES + j] = d2
                pf[R_INV * LANES + j] = inverse(d0, fx)
                pf[(R_INV + 1) * LANES + j] = inverse(d1, fx)
                pf[(R_INV + 2) * LANES + j] = inverse(d2, fx)
                n_valid += valid
            if n_valid == 0:
                continue
            nodes, tris, exact = _walk(pf, sk_n, sk_f, tmin, tmax, groups, node_f, node_i, leaf_f,
                                       leaf_i, watchdog, fx, top, bary_err)
            if exact:
                counters[C_NODES] += nodes
                counters[C_TRIS] += tris
            else:
                alone += 1
            for j in range(LANES):
                if pf[R_VALID * LANES + j] == 0:
                    continue
                k = (py + j // PACKET_W) * TILE + px + j % PACKET_W
                for c in range(3):
                    res_f[k, 3 + c] = pf[(R_D + c) * LANES + j]
                if exact:
                    res_i[k, 0] = np.int64(pf[R_BP * LANES + j])
                    res_i[k, 1] = 0
                    res_f[k, 0] = pf[R_BT * LANES + j]
                    res_f[k, 1] = pf[R_BB * LANES + j]
                    res_f[k, 2] = pf[R_BG * LANES + j]
                    continue
                for c in range(3):
                    ray[0, c] = pf[(R_O + c) * LANES + j]
                    ray[1, c] = pf[(R_D + c) * LANES + j]
                    ray[2, c] = pf[(R_INV + c) * LANES + j]
                hp, t, b, g, e = closest_hit(ray, tmin, tmax, np.int64(-1), groups, node_f, node_i,
                                             leaf_f, leaf_i, watchdog, stk_n, stk_t0, stk_t1,
                                             counters, fx, top, bary_err)
                res_i[k, 0] = hp
                res_i[k, 1] = e
                res_f[k, 0] = t
                res_f[k, 1] = b
                res_f[k, 2] = g
    return alone
