"""The exact event sweep (docs/kdtree.md, step 2.7): event sort, sweep, classification.

A node's events are kept as three lists (one per axis) of 2n event ids, 2 * triangle +
(1 for an end event), in the vendor's merge order. That order is total, so the lists are
sorted once at the root of an exact subtree and a child's lists are its parent's filtered
in order; the sweep is a single pass over them.

The triangles are numbered 0..n-1 within an exact subtree, in the ascending order of their
scene ids, so every index comparison of the rules is unchanged: gather_bounds copies their
bounds into small arrays at the subtree root, which the sweeps and classifications of all
its nodes then read from the first-level cache instead of the scene-wide arrays, and
leaf_triangles maps the local numbers back to scene ids.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .bounds import bound_data
from .cost import BOTH, LEFT, RIGHT, split_cost, start_choice, surface_terms


@njit(cache=True)
def _sweep_axis(lo_a, hi_a, flo_a, fhi_a, okl_a, okh_a, EV, n, bmin, bmax, sa, yzs, yz, c_leaf):
    """2.7 sweep of one axis over its 2n events in merge order (see _radix_events).

    Returns (cost, p*, f*, t*, is_end, N_L, N_R); t* = -1 when no candidate beats C_leaf.
    """
    best = c_leaf
    bp = np.float32(0.0)
    bf = 0
    bt = -1
    bend = 0
    bnl = 0
    bnr = 0
    nl = 0
    nr = n
    for k in range(2 * n):
        ev = EV[k]
        t = ev >> 1
        is_end = ev & 1
        if is_end:
            p = hi_a[t]
        else:
            p = lo_a[t]
        nr -= is_end
        if p >= bmax:
            break
        if p > bmin and (okh_a[t] if is_end else okl_a[t]):
            c = split_cost(sa, yzs, yz, p - bmin, nl, nr)
            if c <= best:
                best = c
                bp = p
                bf = fhi_a[t] if is_end else flo_a[t]
                bt = t
                bend = is_end
                bnl = nl
                bnr = nr
        nl += 1 - is_end
    return best, bp, bf, bt, bend != 0, bnl, bnr


@njit(cache=True)
def choose_exact(lo, hi, flo, fhi, okl, okh, events, off, n, box, axis_cost, axis_pos):
    """Exact split of a node (2.5 + 2.7) over its three event lists at events[off:off+6n].

    Returns (axis or -1, p*, f*, t*, is_end, N_L, N_R, cost); axis_cost / axis_pos (3,)
    receive each evaluated axis' best (NaN if not evaluated or skipped).
    """
    c_leaf, limit, order = start_choice(n, box, axis_cost, axis_pos)
    r_axis = -1
    r_p = np.float32(0.0)
    r_f = 0
    r_t = -1
    r_end = False
    r_nl = 0
    r_nr = 0
    r_cost = c_leaf
    for r in range(3):
        a = order[r]
        sa, yzs, yz, xy, xz = surface_terms(box, a)
        if not sa > 0:
            continue
        EV = events[off + 2 * a * n: off + 2 * (a + 1) * n]
        c, p, f, t, is_end, nl, nr = _sweep_axis(lo[a], hi[a], flo[a], fhi[a], okl[a], okh[a],
                                                 EV, n, box[a], box[3 + a], sa, yzs, yz, c_leaf)
        if t < 0:
            continue
        axis_cost[a] = c
        axis_pos[a] = p
        if c < limit:
            return a, p, f, t, is_end, nl, nr, c
        if c < r_cost:
            r_axis, r_p, r_f, r_t, r_end, r_nl, r_nr, r_cost = a, p, f, t, is_end, nl, nr, c
    return r_axis, r_p, r_f, r_t, r_end, r_nl, r_nr, r_cost


@njit(cache=True, inline="always")
def _exact_side(lo, hi, fl, fh, t, p, f, ts, is_end):
    """2.7 classification (rules 1-5) of triangle t against the chosen event.

    Rules 2 and 4 are made consistent with the sweep counts for non-planar triangles
    (docs/kdtree.md): such a triangle that the tie rule would put on the side it does not
    extend into is listed on both sides, as the sweep counted it.
    """
    if hi < p or (hi == p and fh < f):
        return LEFT
    if hi == p and fh == f:
        if t < ts:
            return LEFT
        if t > ts:
            if f == 0:           # non-planar end tie: starts left of p, counted in both
                return BOTH
            return RIGHT
        return LEFT if is_end else RIGHT
    if lo > p or (lo == p and fl > f):
        return RIGHT
    if lo == p and fl == f:      # f == 2 here: a non-planar start tie
        if t < ts:
            return BOTH          # vendor: left; it extends right and the sweep counted both
        return RIGHT
    return BOTH


@njit(cache=True)
def classify_exact(lo_a, hi_a, flo_a, fhi_a, EV, n, p, f, ts, is_end, nl, nr, side):
    """Side of every triangle of an exact node (side indexed by triangle id); (n_L, n_R)."""
    cl = 0
    cr = 0
    for k in range(2 * n):
        ev = EV[k]
        if ev & 1:
            continue
        t = ev >> 1
        if nl == 0:
            s = RIGHT
        elif nr == 0:
            s = LEFT
        else:
            s = _exact_side(lo_a[t], hi_a[t], flo_a[t], fhi_a[t], t, p, f, ts, is_end)
        side[t] = s
        cl += s & LEFT
        cr += s >> 1
    return cl, cr


@njit(cache=True)
def _radix_events(kpos_s, flag_s, kpos_e, flag_e, n, out, base, a, b, hist):
    """out[base:base+2n] = the 2n events of one axis of triangles 0..n-1 in the vendor's
    merge order, as 2 * triangle + (1 for an end event).

    The vendor merges the (lo, flag_lo) list of start events with the (hi, flag_hi) list of
    end events: smaller position first; at equal positions the end event first if
    flag_start > flag_end, else the end event first if the start event's triangle has the
    larger index, else the start event. With start groups planar = 1 / start = 2 and end
    groups end = 0 / planar = 1 this is exactly the order of the key
    (position, group, triangle, start before end): non-planar ends, then the planar
    triangles' start/end pairs by index, then non-planar starts. A total order, so a child's
    event list is its parent's filtered in order (no re-sort) and the sweep is one pass.
    Stable LSD radix over the 34-bit (position key << 2 | group), the events laid out by
    (triangle, start/end) beforehand; constant digits are skipped.
    """
    for t in range(n):
        tt = np.uint64(2 * t)
        a[2 * t] = (((np.uint64(kpos_s[t]) << np.uint64(2)) | np.uint64(flag_s[t])) << np.uint64(30)) | tt
        end_key = ((np.uint64(kpos_e[t]) << np.uint64(2)) | np.uint64(flag_e[t])) << np.uint64(30)
        a[2 * t + 1] = end_key | (tt + np.uint64(1))
    m = 2 * n
    hist[:, :] = 0
    for k in range(m):
        x = a[k] >> np.uint64(30)
        for d in range(5):
            hist[d, (x >> np.uint64(8 * d)) & np.uint64(255)] += 1
    src = a
    dst = b
    for d in range(5):
        sh = np.uint64(30 + 8 * d)
        if m == 0 or hist[d, (src[0] >> sh) & np.uint64(255)] == m:
            continue
        s = 0
        for j in range(256):
            c = hist[d, j]
            hist[d, j] = s
            s += c
        for k in range(m):
            x = src[k]
            j = (x >> sh) & np.uint64(255)
            dst[hist[d, j]] = x
            hist[d, j] += 1
        src, dst = dst, src
    mask = np.uint64((1 << 30) - 1)
    for k in range(m):
        out[base + k] = np.int32(src[k] & mask)


@njit(cache=True)
def sort_events(klo, khi, flo, fhi, n, out, off):
    """The three event lists of an exact subtree root of triangles 0..n-1 (sorted once), at
    out[off:off+6n]."""
    a = np.empty(max(2 * n, 1), np.uint64)
    b = np.empty(max(2 * n, 1), np.uint64)
    hist = np.zeros((5, 256), np.int64)
    for ax in range(3):
        _radix_events(klo[ax], flo[ax], khi[ax], fhi[ax], n, out, off + 2 * ax * n, a, b, hist)


@njit(cache=True)
def gather_bounds(lo, hi, ids, n, l_lo, l_hi, l_flo, l_fhi, l_okl, l_okh, l_klo, l_khi):
    """Columns 0..n-1 of the l_ arrays (3, >= n): the quantised bounds lo, hi (3, N) of the
    triangles ids[0:n] (ascending) and their per-bound data (bounds.bound_data)."""
    lob = lo.view(np.uint32)
    hib = hi.view(np.uint32)
    for ax in range(3):
        for k in range(n):
            t = ids[k]
            l_lo[ax, k] = lo[ax, t]
            l_hi[ax, k] = hi[ax, t]
            fl, fh, okl, okh, kl, kh = bound_data(lob[ax, t], hib[ax, t])
            l_flo[ax, k] = fl
            l_fhi[ax, k] = fh
            l_okl[ax, k] = okl
            l_okh[ax, k] = okh
            l_klo[ax, k] = kl
            l_khi[ax, k] = kh


@njit(cache=True)
def split_events(ev, off, n, top, nl, nr, side):
    """The children's event lists from the parent's at ev[off:off+6n], filtered in order.

    The right child's block goes to ev[top:top+6nr], the left child's right after it (ev
    must hold top + 6 (nl + nr) + 1 entries). Branch-free: every event is written to both
    blocks and the write position advances on the sides it belongs to; a write past the
    end of a list lands on the start of the next list, which is written later, except for
    the last right list, whose end is the left block's first slot (saved and restored). A
    child that takes all triangles gets a copy of the parent's block.
    """
    lb = top + 6 * nr
    if nl == 0 or nr == 0:
        ev[top:top + 6 * n] = ev[off:off + 6 * n]
        return
    keep = ev[lb]
    for ax in range(3):
        if ax == 2:
            keep = ev[lb]
        src = off + 2 * ax * n
        wr = top + 2 * ax * nr
        wl = lb + 2 * ax * nl
        for k in range(src, src + 2 * n):
            e = ev[k]
            s = side[e >> 1]
            ev[wr] = e
            wr += s >> 1
            ev[wl] = e
            wl += s & 1
    ev[lb] = keep


@njit(cache=True)
def leaf_triangles(ev, off, n, ids, out, w):
    """The n triangles of an exact leaf into out[w:w+n] as scene ids (ids[local number]),
    in the lo-sorted order of axis x."""
    for k in range(off, off + 2 * n):
        e = ev[k]
        if not e & 1:
            out[w] = ids[e >> 1]
            w += 1
