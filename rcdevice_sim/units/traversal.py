"""Traversal and intersection unit: group boxes, kd-tree walk, Wald triangle test.

Models: ALGORITHMS.md 5.2 (top-level groups, closest hit over all groups), 5.3 slab box
test, 5.4 the inner node step with near/far order and a 64-entry LIFO stack, 5.5 leaves
(closest hit, self-hit exclusion, ties broken by the inside score), 5.8 the Wald test on
the stored record (two-sided, no culling).
Does not model: the reserved "empty child" encodings (the builder never emits them), the
emulator's per-operation error bounds (a fixed barycentric tolerance is used instead).
Choices: a node step limit (watchdog) ends a ray that has taken too many steps and reports
it; a full stack drops the far child and reports it; both are counted, never a hang.
"""
from __future__ import annotations

import numpy as np
from numba import njit

STACK = 64
BARY_EPS = 2.0 ** -14
"""Barycentric tolerance of the float model (ALGORITHMS 5.7 suggests 2^-14 .. 2^-12)."""

ERR_NONE, ERR_WATCHDOG, ERR_STACK = 0, 5, 6


@njit(cache=True, inline="always")
def box_interval(o, inv_d, bmin, bmax, tmin, tmax):
    """(near, far, hit) of the slab test clipped to [tmin, tmax]."""
    near = -np.inf
    far = np.inf
    for a in range(3):
        t1 = (bmin[a] - o[a]) * inv_d[a]
        t2 = (bmax[a] - o[a]) * inv_d[a]
        if t1 > t2:
            t1, t2 = t2, t1
        if t1 > near:
            near = t1
        if t2 < far:
            far = t2
    hit = far >= near and tmax > near and far > 0
    return max(tmin, near), min(tmax, far), hit


@njit(cache=True, inline="always")
def wald_test(tri, axis, o, d):
    """(t, beta, gamma, ok) of the Wald test on record ``tri`` (bd cd bnu bnv cnu cnv nd nu nv)."""
    k = axis
    u = (k + 1) % 3
    v = (k + 2) % 3
    den = d[k] + tri[7] * d[u] + tri[8] * d[v]
    if den == 0:
        return 0.0, 0.0, 0.0, False
    t = (tri[6] - o[k] - (tri[7] * o[u] + tri[8] * o[v])) / den
    hu = o[u] + t * d[u]
    hv = o[v] + t * d[v]
    beta = tri[0] + tri[2] * hu + tri[3] * hv
    gamma = tri[1] + tri[4] * hu + tri[5] * hv
    ok = beta >= -BARY_EPS and gamma >= -BARY_EPS and beta + gamma <= 1.0 + BARY_EPS
    return t, beta, gamma, ok


@njit(cache=True, inline="always")
def inside_score(beta, gamma):
    s = 0
    if beta > 0:
        s += 1
    if gamma > 0:
        s += 1
    if beta + gamma < 1:
        s += 1
    return s


@njit(cache=True)
def closest_hit(o, d, inv_d, tmin, tmax, exclude,
                groups, node_split, node_index, node_axis, lists, tri, tri_axis,
                watchdog, stack_node, stack_t0, stack_t1, counters):
    """Closest hit of a ray over every group: (prim, t, beta, gamma, error).

    ``groups`` rows: min(3), max(3), root. ``counters``: [node visits, triangle tests].
    """
    best_prim = -1
    best_t = tmax
    best_b = 0.0
    best_g = 0.0
    err = ERR_NONE
    steps = 0
    for g in range(groups.shape[0]):
        t0, t1, hit = box_interval(o, inv_d, groups[g, 0:3], groups[g, 3:6], tmin, best_t)
        if not hit:
            continue
        node = np.int64(groups[g, 6])
        sp = 0
        while True:
            if best_prim >= 0 and best_t <= t0:
                break
            steps += 1
            if steps > watchdog:
                err = ERR_WATCHDOG
                break
            counters[0] += 1
            axis = node_axis[node]
            if axis < 3:
                s = node_split[node]
                tp = (s - o[axis]) * inv_d[axis]
                left = node + 1
                right = np.int64(node_index[node])
                if o[axis] < s or (o[axis] == s and d[axis] <= 0):
                    near, far = left, right
                else:
                    near, far = right, left
                if tp > t1 or tp <= 0:
                    node = near
                elif tp < t0:
                    node = far
                else:
                    if tp < best_t:
                        if sp < stack_node.shape[0]:
                            stack_node[sp] = far
                            stack_t0[sp] = max(t0, tp)
                            stack_t1[sp] = t1
                            sp += 1
                        else:
                            err = ERR_STACK
                    node = near
                    t1 = tp
                continue
            # leaf
            first = np.int64(node_index[node])
            count = np.int64(node_split[node])
            for e in range(first, first + count):
                p = lists[e]
                if p == exclude:
                    continue
                counters[1] += 1
                t, b, gm, ok = wald_test(tri[p], tri_axis[p], o, d)
                if not ok or t < tmin:
                    continue
                if t < best_t or (t == best_t and best_prim >= 0 and
                                  inside_score(b, gm) > inside_score(best_b, best_g)):
                    best_t = t
                    best_prim = p
                    best_b = b
                    best_g = gm
            if sp == 0:
                break
            sp -= 1
            node = stack_node[sp]
            t0 = stack_t0[sp]
            t1 = stack_t1[sp]
        if err != ERR_NONE:
            break
    return best_prim, best_t, best_b, best_g, err
