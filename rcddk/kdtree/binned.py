"""The binned chooser and classification (docs/kdtree.md, step 2.6).

15 planes per axis, each evaluated at the value the node stores (f24 of the plane); the
counts come from a 16-bucket histogram per axis (plane estimate plus an exact fix-up
against the 15 stored plane values), the classification is branch-free.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .bounds import f24q_inplace
from .cost import split_cost, start_choice, surface_terms

N_PLANES = 15         # binned candidates per axis
_F32_SIXTEEN = np.float32(16.0)


@njit(cache=True)
def _binned_planes(bmin, bmax, q):
    """2.6 planes p_i = min + i (max - min) / 16, i = 1..15, stored as f24(p_i) in q."""
    step = (bmax - bmin) / _F32_SIXTEEN
    for i in range(N_PLANES):
        q[i] = bmin + np.float32(i + 1) * step
    f24q_inplace(q)


@njit(cache=True, inline="always")
def _guess(x, base, inv):
    """Estimate of the plane count below x (exact answer found by _fix_le / _fix_lt)."""
    r = (np.float64(x) - base) * inv
    if r <= 0.0:
        return 0
    if r >= 15.0:
        return 15
    return int(r)


@njit(cache=True, inline="always")
def _fix_le(q, x, g):
    """Number of the 15 sorted plane values <= x, starting from the estimate g."""
    while g < 15 and q[g] <= x:
        g += 1
    while g > 0 and q[g - 1] > x:
        g -= 1
    return g


@njit(cache=True, inline="always")
def _fix_lt(q, x, g):
    """Number of the 15 sorted plane values < x, starting from the estimate g."""
    while g < 15 and q[g] < x:
        g += 1
    while g > 0 and q[g - 1] >= x:
        g -= 1
    return g


@njit(cache=True)
def _histogram(lo_a, hi_a, ids, n, q, hist_lo, hist_hi, diff):
    """Per triangle: bucket of lo (planes <= lo), of hi (planes < hi), planar runs in diff."""
    # planes are about q[0] + i * step: count below x ~ (x - (q[0] - step)) / step
    span = np.float64(q[14]) - np.float64(q[0])
    inv = 14.0 / span if span > 0 else 0.0
    base = np.float64(q[0]) - (span / 14.0)
    for k in range(n):
        t = ids[k]
        lo = lo_a[t]
        hi = hi_a[t]
        j = _fix_le(q, lo, _guess(lo, base, inv))
        kk = _fix_lt(q, hi, _guess(hi, base, inv))
        hist_lo[j] += 1
        hist_hi[kk] += 1
        if lo == hi and j > kk:         # planar on planes kk+1 .. j (1-based)
            diff[kk] += 1
            diff[j] -= 1


@njit(cache=True)
def _binned_axis(lo_a, hi_a, ids, n, bmin, bmax, sa, yzs, yz, c_leaf, q, counts):
    """Best binned plane of one axis: (cost, plane index 0..14 or -1).

    Counting rules of 2.6 at the stored plane value q_i (docs/kdtree.md): hi < q or
    (hi == q and lo < q) -> left; lo == hi == q -> left for planes 1-8, right for 9-15;
    lo < q < hi -> both; otherwise right. Equivalently N_L = #{lo < q} (+ planar on the
    plane for i <= 8) and N_R = #{hi > q} (+ planar on the plane for i >= 9), counted with
    a histogram over the 15 sorted plane values. counts (15, 2) receives N_L, N_R.
    """
    _binned_planes(bmin, bmax, q)
    hist_lo = np.zeros(16, np.int64)
    hist_hi = np.zeros(16, np.int64)
    diff = np.zeros(17, np.int64)
    _histogram(lo_a, hi_a, ids, n, q, hist_lo, hist_hi, diff)
    best = c_leaf
    best_i = -1
    cum_lo = 0
    cum_hi = n
    planar = 0
    for i in range(N_PLANES):
        cum_lo += hist_lo[i]
        cum_hi -= hist_hi[i]
        planar += diff[i]
        if i < 8:
            nl = cum_lo + planar
            nr = cum_hi
        else:
            nl = cum_lo
            nr = cum_hi + planar
        counts[i, 0] = nl
        counts[i, 1] = nr
        qi = q[i]
        if not (qi > bmin and qi < bmax):
            continue
        c = split_cost(sa, yzs, yz, qi - bmin, nl, nr)
        if c <= best:
            best = c
            best_i = i
    return best, best_i


@njit(cache=True)
def choose_binned(lo, hi, ids, n, box, q, counts, axis_cost, axis_pos):
    """Binned split of a node (2.5 + 2.6): (axis or -1 for a leaf, stored plane, cost).

    lo, hi: (3, N) quantised bounds; ids: the node's n triangle ids; box: (6,) float32;
    q: (15,) scratch; axis_cost / axis_pos (3,) receive each evaluated axis' best (NaN if
    not evaluated or skipped); counts (3, 15, 2) the per-plane counts.
    """
    c_leaf, limit, order = start_choice(n, box, axis_cost, axis_pos)
    best_cost = c_leaf
    best_axis = -1
    best_q = np.float32(0.0)
    for r in range(3):
        a = order[r]
        sa, yzs, yz, xy, xz = surface_terms(box, a)
        if xy == 0 or xz == 0 or yz == 0:
            continue
        c, i = _binned_axis(lo[a], hi[a], ids, n, box[a], box[3 + a], sa, yzs, yz, c_leaf,
                            q, counts[a])
        if i < 0:
            continue
        axis_cost[a] = c
        axis_pos[a] = q[i]
        if c < limit:
            return a, q[i], c
        if c < best_cost:
            best_cost = c
            best_axis = a
            best_q = q[i]
    return best_axis, best_q, best_cost


@njit(cache=True)
def classify_binned(lo_a, hi_a, seg, off, n, qv, tmp):
    """2.6 classification of the triangle ids seg[off:off+n] against the stored plane qv.

    Left: lo < qv or hi <= qv (planar triangles on the plane go left); right: hi > qv.
    Against the stored value, every triangle is in every leaf whose stored-split box it
    overlaps. Writes the right ids to seg[off+n:] and then the left ids after them (both
    in input order; seg must hold off + 3n entries, tmp n); returns (n_left, n_right).
    """
    nl = 0
    nr = 0
    top = off + n
    for k in range(off, top):        # branch-free: always write, advance if taken
        t = seg[k]
        tl = lo_a[t]
        th = hi_a[t]
        tmp[nl] = t
        nl += (tl < qv) | (th <= qv)
        seg[top + nr] = t
        nr += th > qv
    seg[top + nr:top + nr + nl] = tmp[:nl]
    return nl, nr
