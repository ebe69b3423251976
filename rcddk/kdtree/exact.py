"""The exact event sweep (docs/kdtree.md, step 2.7): event sort, sweep, classification.

A node's events are kept as three lists (one per axis) of 2n event ids, 2 * triangle +
(1 for an end event), in the vendor's merge order. That order is total, so the lists are
sorted once at the root of an exact subtree and a child's lists are its parent's filtered
in order; the sweep is a single pass over them.

The triangles are numbered 0..n-1 within an exact subtree, in the ascending order of their
scene ids, so every index comparison of the rules is unchanged. gather_bounds copies their
bounds into small arrays at the subtree root, which the sweeps and classifications of all
its nodes then read from the first-level cache instead of the scene-wide arrays, and
leaf_triangles maps the local numbers back to scene ids. The arrays are indexed by event
id (per axis: position, flag, f24-exactness and sort key of bound 2 * triangle + (0 lo,
1 hi)), so the sweep reads an event's data without branching on its kind.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .bounds import bound_data
from .cost import BOTH, LEFT, RIGHT, split_cost, start_choice, surface_terms


@njit(cache=True, inline="always")
def choose_exact(pos, flag, ok, events, off, n, box, axis_cost, axis_pos):
    """Exact split of a node (2.5 + 2.7) over its three event lists at events[off:off+6n].

    pos, flag, ok: (3, >= 2n) per-event data (module docstring). Returns (axis or -1, p*,
    f*, t*, is_end, N_L, N_R, cost); axis_cost / axis_pos (3,) receive each evaluated axis'
    best (NaN if not evaluated or skipped).
    Each axis is one 2.7 sweep over its 2n events in merge order (see _radix_events),
    written out here: a sweep function would take the arrays again, and numba counts a
    reference to every array argument of every call (inlined too) on every node.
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
        bmin = box[a]
        bmax = box[3 + a]
        base = off + 2 * a * n
        c = c_leaf
        p = np.float32(0.0)
        f = 0
        t = -1
        end = 0
        nl = 0
        nr = 0
        sl = 0
        sr = n
        for k in range(2 * n):
            ev = events[base + k]
            is_end = ev & 1
            q = pos[a, ev]
            sr -= is_end
            if q >= bmax:
                break
            if q > bmin and ok[a, ev]:
                cq = split_cost(sa, yzs, yz, q - bmin, sl, sr)
                if cq <= c:
                    c = cq
                    p = q
                    f = flag[a, ev]
                    t = ev >> 1
                    end = is_end
                    nl = sl
                    nr = sr
            sl += 1 - is_end
        if t < 0:
            continue
        axis_cost[a] = c
        axis_pos[a] = p
        if c < limit:
            return a, p, f, t, end != 0, nl, nr, c
        if c < r_cost:
            r_axis, r_p, r_f, r_t, r_end, r_nl, r_nr, r_cost = a, p, f, t, end != 0, nl, nr, c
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


@njit(cache=True, inline="always")
def classify_exact(pos, flag, a, events, base, n, p, f, ts, is_end, nl, nr, side):
    """Side of every triangle of an exact node split on axis a, whose events of that axis
    are events[base:base+2n] (side indexed by triangle); (n_L, n_R).

    Branch-free over the kinds of events: a triangle is classified at both of its events
    (the same side twice) and counted at its start event.
    """
    force = RIGHT if nl == 0 else (LEFT if nr == 0 else 0)
    cl = 0
    cr = 0
    for k in range(2 * n):
        ev = events[base + k]
        t = ev >> 1
        s = force
        if s == 0:
            s = _exact_side(pos[a, 2 * t], pos[a, 2 * t + 1], flag[a, 2 * t], flag[a, 2 * t + 1],
                            t, p, f, ts, is_end)
        side[t] = s
        start = 1 - (ev & 1)
        cl += (s & LEFT) * start
        cr += (s >> 1) * start
    return cl, cr


@njit(cache=True)
def _radix_events(key_a, flag_a, n, out, base, a, b, hist):
    """out[base:base+2n] = the 2n events of one axis of triangles 0..n-1 in the vendor's
    merge order, as event ids 2 * triangle + (1 for an end event).

    The vendor merges the (lo, flag_lo) list of start events with the (hi, flag_hi) list of
    end events: smaller position first; at equal positions the end event first if
    flag_start > flag_end, else the end event first if the start event's triangle has the
    larger index, else the start event. With start groups planar = 1 / start = 2 and end
    groups end = 0 / planar = 1 this is exactly the order of the key
    (position, group, triangle, start before end): non-planar ends, then the planar
    triangles' start/end pairs by index, then non-planar starts. A total order, so a child's
    event list is its parent's filtered in order (no re-sort) and the sweep is one pass.
    Stable LSD radix over the 34-bit (position key << 2 | group), the events laid out by
    event id beforehand; constant digits are skipped.
    """
    for ev in range(2 * n):
        a[ev] = (((np.uint64(key_a[ev]) << np.uint64(2)) | np.uint64(flag_a[ev])) << np.uint64(30)) | np.uint64(ev)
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
def sort_events(key, flag, n, out, off):
    """The three event lists of an exact subtree root of triangles 0..n-1 (sorted once), at
    out[off:off+6n]; key, flag: (3, >= 2n) per-event sort keys and flags."""
    a = np.empty(max(2 * n, 1), np.uint64)
    b = np.empty(max(2 * n, 1), np.uint64)
    hist = np.zeros((5, 256), np.int64)
    for ax in range(3):
        _radix_events(key[ax], flag[ax], n, out, off + 2 * ax * n, a, b, hist)


@njit(cache=True)
def gather_bounds(lo, hi, ids, n, pos, flag, ok, key):
    """Columns 0..2n-1 of the per-event arrays pos, flag, ok, key (3, >= 2n) (module
    docstring) from the quantised bounds lo, hi (3, N) of the triangles ids[0:n] (ascending),
    with the per-bound data of bounds.bound_data."""
    lob = lo.view(np.uint32)
    hib = hi.view(np.uint32)
    for ax in range(3):
        for k in range(n):
            t = ids[k]
            pos[ax, 2 * k] = lo[ax, t]
            pos[ax, 2 * k + 1] = hi[ax, t]
            fl, fh, okl, okh, kl, kh = bound_data(lob[ax, t], hib[ax, t])
            flag[ax, 2 * k] = fl
            flag[ax, 2 * k + 1] = fh
            ok[ax, 2 * k] = okl
            ok[ax, 2 * k + 1] = okh
            key[ax, 2 * k] = kl
            key[ax, 2 * k + 1] = kh


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def leaf_triangles(ev, off, n, ids, out, w):
    """The n triangles of an exact leaf into out[w:w+n] as scene ids (ids[local number]),
    in the lo-sorted order of axis x.

    Branch-free: every event is written and the position advances at start events, so out
    must hold w + n + 1 entries (an end event last in the list writes one past the end).
    """
    for k in range(off, off + 2 * n):
        e = ev[k]
        out[w] = ids[e >> 1]
        w += 1 - (e & 1)
