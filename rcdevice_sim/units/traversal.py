"""Traversal and intersection unit: group boxes, kd-tree walk, Wald triangle test.

Models: ALGORITHMS.md 5.2 (top-level groups: AST box first, then the group-box primitives;
the closest hit over all groups), 5.3 slab box test (hit iff far >= near, t_max > near,
far > 0; interval clipped to [max(t_min, near), min(t_max, far)]), 5.4 the inner node step
(near child by the origin's side of the plane, ties by the direction's sign; near only when
the plane is beyond t1 + 5 ULP or behind the origin, far only when before t0 - 5 ULP, else
push far unless the plane is at or beyond the closest hit) with a 64-entry LIFO stack and the
early exit "t_hit <= t0", 5.5 leaves (closest hit, t >= t_min, self-hit exclusion of the
triangle the ray starts from, equal distances broken by the inside score, hits beyond the
leaf's interval accepted), 5.8 the Wald test on the stored record (two-sided, no culling).
Does not model: the reserved "empty child" encodings (the builder never emits them; an
axis value above 3 is rejected by the scene decoder), the emulator's per-operation error
tracking (5.7), cache and bus timing.
Error correction (5.7, "beta may be negative as long as |beta| is below its error bound"):
a hit is accepted when beta >= -e_b, gamma >= -e_g and beta + gamma <= 1 + e_b + e_g with
e_b = min(max(2^-14, bary_err * (|bd| + |bnu hu| + |bnv hv|)), BARY_CAP) (gamma likewise
with cd, cnu, cnv): the error of a barycentric computed from rounded coefficients grows with
the magnitude of its terms, so a fixed tolerance alone lets rays through the shared edges
of small triangles far from the origin (cracks); ``bary_err`` is the relative error of the
records' format (BARY_ERR_F24, BARY_ERR_F32), passed by the caller, and BARY_CAP the
emulator's tolerance without error correction (0xB80624 = 0.008): beyond it an edge would
visibly grow past its neighbours' silhouette, and a near-degenerate record (huge
coefficients) would cover its plane. Shadow rays keep the fixed tolerance: a neighbour's
widened edge would shadow the points next to it (acne on every convex mesh).
Choices: "5 ULP" is a relative tolerance of 5 * 2^-16 of the interval end (one f24 ULP is
2^-16 relative); the minimum distance is AST.MinDist when non-zero, else 2^-26 (the caller
passes it). The hardware has no stack overflow check; the model drops the far child and
reports error 6; a per-ray step limit (node steps plus triangle tests, SIMX.watchdog) ends a
runaway ray with error 5. Every float is of the variant's type (the arrays' dtype) and every
operation of the box test, the node step and the Wald test goes through units/f24x: one
source, compiled per float type and per ``fx`` (None: the bare operations of f24, f32 and f64;
FX_ON: each result rounded to f24, the f24x variant). ``top`` (0 or not) says whether the
frame has a top level: without one (a single tree) closest_hit tests group 0 only.
Speed (the arithmetic and the order of every decision are those of the helpers below, so the
hits are bit for bit the same): closest_hit walks the tree with the node step written out
in its loop, reads the triangle records in leaf order (``leaf``: the record of every list
entry copied at decode time, so that a leaf's triangles are contiguous, with the projection
axis and the primitive index as integer bits in the last two columns), and takes the ray as
one (3, 3) array (origin, direction, reciprocal) and a handful of arrays rather than the
scene tuple: every array argument of a numba call is a dozen machine words to pass. The
shadow unit's walk reads the same leaf-order records through leaf_test. wald_test is the
rule of 5.8 on a primitive's own record, as one function: the written-out copy in
closest_hit and leaf_test are its operations, and the tests hold both to it.
"""
from __future__ import annotations

import numpy as np
from rchal.spec.registers import ERR_NONE, ERR_STACK, ERR_WATCHDOG
from ..abi import C_NODES, C_TRIS, GB_MAX, GB_MIN, GB_ROOT, LEAF_AXIS, LEAF_PRIM, TRI_AXIS
from .f24x import add, div, mul, sub
from .jit import helper, kernel

STACK = 64
BARY_EPS = 2.0 ** -14
"""Barycentric tolerance of the float model (ALGORITHMS 5.7 suggests 2^-14 .. 2^-12)."""
BARY_ERR_F24 = 2.0 ** -15
"""Relative error bound of a barycentric term from f24 records: two f24 ULPs (the
coefficient's truncation and the product's)."""
BARY_ERR_F32 = 2.0 ** -22
"""The same for the f32 extension records: a few float32 ULPs."""
BARY_CAP = 2.0 ** -7
"""Largest barycentric tolerance of the error correction (the emulator's fixed tolerance)."""
ULP5 = 5.0 * 2.0 ** -16
"""Five f24 ULPs, relative."""


@helper
def box_interval(o, inv_d, groups, g, tmin, tmax, fx=None):
    """(t0, t1, hit) of the slab test of group row ``g`` (min xyz, max xyz, root)."""
    ft = groups.dtype.type
    near = ft(-np.inf)
    far = ft(np.inf)
    for a in range(3):
        t1 = mul(sub(groups[g, GB_MIN + a], o[a], fx), inv_d[a], fx)
        t2 = mul(sub(groups[g, GB_MAX + a], o[a], fx), inv_d[a], fx)
        if t1 > t2:
            t1, t2 = t2, t1
        if t1 > near:
            near = t1
        if t2 < far:
            far = t2
    hit = far >= near and tmax > near and far > 0
    return max(tmin, near), min(tmax, far), hit


@helper
def _wald_fixed(rec, row, k, o, d, tlo, thi, fx=None):
    """The Wald test (5.8) with the fixed tolerance on row ``row`` of ``rec`` (columns bd cd
    bnu bnv cnu cnv nd nu nv), projection axis ``k``: (t, beta, gamma, ok, hu, hv, reached).

    A hit distance outside [tlo, thi] is rejected before the barycentrics are computed;
    ``reached`` says they were (t in the interval, a non-zero denominator), which the error
    correction of wald_test needs, with the hit's projected coordinates hu, hv.
    """
    ft = rec.dtype.type
    zero = ft(0.0)
    one_u = np.uint64(1)
    u = k + one_u if k < np.uint64(2) else np.uint64(0)
    v = k + np.uint64(2) if k < one_u else k - one_u
    nu = rec[row, 7]
    nv = rec[row, 8]
    den = add(add(d[k], mul(nu, d[u], fx), fx), mul(nv, d[v], fx), fx)
    if den == 0:
        return zero, zero, zero, False, zero, zero, False
    t = div(sub(sub(rec[row, 6], o[k], fx), add(mul(nu, o[u], fx), mul(nv, o[v], fx), fx), fx), den, fx)
    if not (t >= tlo and t <= thi):
        return t, zero, zero, False, zero, zero, False
    hu = add(o[u], mul(t, d[u], fx), fx)
    hv = add(o[v], mul(t, d[v], fx), fx)
    beta = add(add(rec[row, 0], mul(rec[row, 2], hu, fx), fx), mul(rec[row, 3], hv, fx), fx)
    gamma = add(add(rec[row, 1], mul(rec[row, 4], hu, fx), fx), mul(rec[row, 5], hv, fx), fx)
    eps = ft(BARY_EPS)
    ok = beta >= -eps and gamma >= -eps and add(beta, gamma, fx) <= ft(1.0) + eps
    return t, beta, gamma, ok, hu, hv, True


@helper
def wald_test(tri, p, o, d, tlo, thi, fx=None, bary_err=BARY_ERR_F24):
    """(t, beta, gamma, ok) of the Wald test on record row ``p`` of ``tri`` (columns bd cd
    bnu bnv cnu cnv nd nu nv, projection axis k), with the error correction of 5.7 when
    ``bary_err`` > 0: the rule as one function, which closest_hit writes out in its loop."""
    ft = tri.dtype.type
    row = np.uint64(p)
    t, beta, gamma, ok, hu, hv, reached = _wald_fixed(tri, row, np.uint64(np.int64(tri[row, TRI_AXIS])),
                                                      o, d, tlo, thi, fx)
    if reached and not ok and bary_err > 0:
        r = tri[row]
        eps = ft(BARY_EPS)
        cap = ft(BARY_CAP)
        eb = min(max(eps, bary_err * (abs(r[0]) + abs(r[2] * hu) + abs(r[3] * hv))), cap)
        eg = min(max(eps, bary_err * (abs(r[1]) + abs(r[4] * hu) + abs(r[5] * hv))), cap)
        ok = beta >= -eb and gamma >= -eg and add(beta, gamma, fx) <= ft(1.0) + eb + eg
    return t, beta, gamma, ok


@helper
def leaf_test(leaf_f, leaf_i, e, o, d, tlo, thi, fx=None):
    """wald_test with the fixed tolerance only (bary_err = 0) on leaf-order entry ``e``.

    The record is row ``e`` of ``leaf_f`` (abi.G_LEAF_F: the entry's copy of its triangle's
    record, the projection axis as integer bits in ``leaf_i``), read where the walk already is
    rather than through the list entry and the primitive's row; the operations are
    wald_test's (one function, _wald_fixed), so (t, beta, gamma, ok) are the same bit for bit.
    """
    t, beta, gamma, ok, _, _, _ = _wald_fixed(leaf_f, e, np.uint64(leaf_i[e, LEAF_AXIS]), o, d, tlo, thi, fx)
    return t, beta, gamma, ok


@helper
def inside_score(beta, gamma):
    s = 0
    if beta > 0:
        s += 1
    if gamma > 0:
        s += 1
    if beta + gamma < 1:
        s += 1
    return s


@helper
def node_step(node, meta, o, d, inv_d, t0, t1, t_hit, node_f, stack_node, stack_t0, stack_t1, sp,
              fx=None):
    """One inner-node step (5.4): (next node, its t1, stack pointer, overflowed)."""
    ft = node_f.dtype.type
    axis = np.uint64(meta & 7)
    s = node_f[np.uint64(node), 0]
    tp = mul(sub(s, o[axis], fx), inv_d[axis], fx)
    left = node + 1
    right = meta >> 3
    if o[axis] < s or (o[axis] == s and d[axis] <= 0):
        near, far = left, right
    else:
        near, far = right, left
    tol = ft(ULP5)
    if tp > t1 + tol * abs(t1) or tp <= 0:
        return near, t1, sp, False
    if tp < t0 - tol * abs(t0):
        return far, t1, sp, False
    overflow = False
    if tp < t_hit:
        if sp < stack_node.shape[0]:
            i = np.uint64(sp)
            stack_node[i] = far
            stack_t0[i] = max(t0, tp)
            stack_t1[i] = t1
            sp += 1
        else:
            overflow = True
    return near, tp, sp, overflow


@kernel
def closest_hit(ray, tmin, tmax, exclude, groups, node_f, node_i, leaf_f, leaf_i, watchdog,
                stack_node, stack_t0, stack_t1, counters, fx=None, top=1, bary_err=BARY_ERR_F24):
    """Closest hit of a ray over every group: (prim, t, beta, gamma, error).

    ``ray`` rows 0, 1, 2: origin, unit direction, reciprocal direction; ``node_f`` and
    ``node_i`` the node arrays of the scene tuple flattened (node n at 2n, 2n + 1: one
    index computation and no row-length load per step), the others those of the scene tuple
    (abi.G_*); ``exclude`` the primitive the ray starts from
    (-1 for primary rays). Node steps and triangle tests are added to ``counters``.
    The node step is node_step's and the triangle test wald_test's, written out here.
    ``fx``, ``top`` and ``bary_err``: see the module docstring.
    """
    ft = leaf_f.dtype.type
    tol = ft(ULP5)
    eps = ft(BARY_EPS)
    cap = ft(BARY_CAP)
    lim = ft(1.0) + eps
    zero = ft(0.0)
    best_prim = -1
    best_t = ft(tmax)
    best_b = zero
    best_g = zero
    err = ERR_NONE
    steps = 0
    n_nodes = 0
    n_tris = 0
    depth = np.uint64(stack_node.shape[0])
    one_u = np.uint64(1)
    n_groups = groups.shape[0] if top else min(groups.shape[0], 1)
    for g in range(n_groups):
        t0, t1, hit = box_interval(ray[0], ray[2], groups, g, tmin, best_t, fx)
        if not hit:
            continue
        node = np.uint64(np.int64(groups[g, GB_ROOT]))
        sp = np.uint64(0)
        while True:
            if best_prim >= 0 and best_t <= t0:
                break
            steps += 1
            if steps > watchdog:
                err = ERR_WATCHDOG
                break
            n_nodes += 1
            n2 = node + node
            meta = np.uint64(node_i[n2 + one_u])
            axis = meta & np.uint64(7)
            if axis < np.uint64(3):
                # node_step (5.4)
                s = node_f[n2]
                oa = ray[0, axis]
                tp = mul(sub(s, oa, fx), ray[2, axis], fx)
                left = node + one_u
                right = meta >> np.uint64(3)
                to_left = oa < s or (oa == s and ray[1, axis] <= 0)
                near = left if to_left else right
                far = right if to_left else left
                if tp > t1 + tol * abs(t1) or tp <= 0:
                    node = near
                elif tp < t0 - tol * abs(t0):
                    node = far
                else:
                    if tp < best_t:
                        if sp < depth:
                            stack_node[sp] = np.int64(far)
                            stack_t0[sp] = max(t0, tp)
                            stack_t1[sp] = t1
                            sp += one_u
                        else:
                            err = ERR_STACK
                    node = near
                    t1 = tp
                continue
            first = meta >> np.uint64(3)
            count = np.int64(node_f[n2])
            steps += count
            for e in range(first, first + np.uint64(count)):
                p = np.int64(leaf_i[e, LEAF_PRIM])
                if p == exclude:
                    continue
                n_tris += 1
                # wald_test (5.8) on the leaf-order copy of the record
                k = np.uint64(leaf_i[e, LEAF_AXIS])
                u = k + one_u if k < np.uint64(2) else np.uint64(0)
                v = k + np.uint64(2) if k < one_u else k - one_u
                du = ray[1, u]
                dv = ray[1, v]
                nu = leaf_f[e, 7]
                nv = leaf_f[e, 8]
                den = add(add(ray[1, k], mul(nu, du, fx), fx), mul(nv, dv, fx), fx)
                if den == 0:
                    continue
                ou = ray[0, u]
                ov = ray[0, v]
                t = div(sub(sub(leaf_f[e, 6], ray[0, k], fx), add(mul(nu, ou, fx), mul(nv, ov, fx), fx),
                            fx), den, fx)
                if not (t >= tmin and t <= best_t):
                    continue
                hu = add(ou, mul(t, du, fx), fx)
                hv = add(ov, mul(t, dv, fx), fx)
                b = add(add(leaf_f[e, 0], mul(leaf_f[e, 2], hu, fx), fx), mul(leaf_f[e, 3], hv, fx), fx)
                gm = add(add(leaf_f[e, 1], mul(leaf_f[e, 4], hu, fx), fx), mul(leaf_f[e, 5], hv, fx), fx)
                if not (b >= -eps and gm >= -eps and add(b, gm, fx) <= lim):
                    # error correction (module docstring): only for the tests that fail
                    eb = min(max(eps, bary_err * (abs(leaf_f[e, 0]) + abs(leaf_f[e, 2] * hu)
                                                  + abs(leaf_f[e, 3] * hv))), cap)
                    eg = min(max(eps, bary_err * (abs(leaf_f[e, 1]) + abs(leaf_f[e, 4] * hu)
                                                  + abs(leaf_f[e, 5] * hv))), cap)
                    if not (b >= -eb and gm >= -eg and add(b, gm, fx) <= ft(1.0) + eb + eg):
                        continue
                if t < best_t or (t == best_t and best_prim >= 0 and
                                  inside_score(b, gm) > inside_score(best_b, best_g)):
                    best_t = t
                    best_prim = p
                    best_b = b
                    best_g = gm
            if sp == 0:
                break
            sp -= one_u
            node = np.uint64(stack_node[sp])
            t0 = stack_t0[sp]
            t1 = stack_t1[sp]
        if err == ERR_WATCHDOG:
            break
    counters[C_NODES] += n_nodes
    counters[C_TRIS] += n_tris
    return best_prim, best_t, best_b, best_g, err
