"""Host-side SAH kd-tree builder of the driver kit (ALGORITHMS.md section 2), in numba.

What it builds
--------------
``build_kdtree(vertices)`` takes world-space triangles, (N, 3, 3) float32, and returns a
:class:`KdTree`: the nodes in the 8-byte ``KD_NODE`` format (HARDWARE.md 4.1), the leaf list
of absolute primitive indices (4.2), the padded root box (2.2) and statistics. It follows
the vendor's builder step by step:

* 2.1 per-triangle bounds quantised by clearing the low 7 bits of the float32 pattern
  (truncation to an f24 value); the scene box from the unquantised bounds; event flags
  planar (1) / start (2) / end (0);
* 2.2 the root box padded by 1e-4 of the extent (1e-4 absolute for a flat axis);
* 2.3 the root is always binned; a child with N > 512 is binned, a child with N <= 512
  switches to the exact event sweep for its whole subtree (events sorted once, children
  inherit them filtered in order, no re-sort); N <= 8 is always a leaf; no depth limit;
* 2.4 the cost model in float32 (C_node = 1.7072, C_prim = 3.4623 + 0.0068);
* 2.5 axes by decreasing extent (the vendor's strict comparisons), ties to the later
  candidate, an axis whose best cost is < 0.8 * C_leaf is taken at once, otherwise the
  cheapest axis if it beats C_leaf (between axes of equal cost the first one tried wins);
* 2.6 binned: 15 planes min + i (max - min) / 16 and the vendor's counting rules (planar
  triangles on plane i count left for i <= 8, right for i >= 9) and classification
  (planar on the plane always goes left);
* 2.7 exact: the merged sweep over the (lo, flag) and (hi, flag) sorted lists with the
  vendor's event ordering, counting and tie rules; exact leaves list their triangles in
  the lo-sorted order of axis x, binned leaves in input order;
* 2.8 depth-first pre-order output, left child = n + 1, right child patched in after the
  left subtree, absolute node, list and primitive indices.

What it does not do
-------------------
It does not place the tree in device memory, build the two-level top level (2.9), write
registers or encode triangles; ``node_start`` / ``list_start`` / ``prim_start`` are the
offsets the caller chose (HARDWARE.md 4.7). It does not look at the true triangle shape,
only at the quantised bounds, as the vendor does: a triangle's true extent may pass a plane
by less than one f24 ULP (2.1 truncates toward zero) and is then not listed on that side.

Choices where the spec is silent or where our issue asks for more
-----------------------------------------------------------------
* Binned planes are evaluated at the value the node stores. The node stores f24(p)
  (truncated), so every use of a binned candidate p_i - the counts, the cost, the
  classification and the children's box bound - uses q_i = f24(p_i), not the float p_i.
  Then a triangle is in every leaf whose stored-split box it overlaps (the issue: split
  planes that would misplace a triangle after f24 rounding must not lose it), and the
  builder's boxes are exactly the boxes a decoder gets from the stored splits. As the
  triangle bounds are f24 values too (2.1) and no f24 value lies between p and f24(p),
  this classifies like the vendor's float plane, except that a triangle that only touches
  the stored plane (starts on it for p > 0, ends on it for p < 0) is listed on its own
  side only where the vendor lists it on both; it differs in earnest only where f24 flushes
  (|p| < 2^-62) or saturates (|p| >= 2^65) while the bound quantisation of 2.1 does not.
  The cost is evaluated one f24 ULP or less away from the vendor's plane, so near-ties can
  pick a different plane, and the children's boxes end at f24(p) instead of p.
* A binned candidate whose stored value is not strictly inside the node box is skipped
  (it can only give an empty child or one equal to the parent); an exact candidate whose
  position is not exactly f24-representable (only outside the f24 range) is skipped too.
* Exact-sweep tie classification is made consistent with the sweep's own counts: a
  non-planar triangle that starts exactly on the chosen plane with the chosen start flag
  and a smaller index than the chosen triangle is counted on both sides by the sweep but
  classified left only by the vendor's rule 4 - it extends to the right, so we list it on
  both sides (and symmetrically for rule 2, which the SAH never reaches). This can only
  happen when float32 rounding makes successive start events cost exactly the same.
* No-progress guard: every split plane lies strictly inside the node box, so both child
  boxes are strictly smaller than the parent's and the recursion terminates without a depth
  limit. As a second line of defence, a split that would give a child equal to its parent
  in both triangle count and box makes the node a leaf instead (counted in
  ``stats.guard_leaves``; it never happens with the rule above).
* An axis with a zero box surface (SA = 0) is skipped by the exact sweep (the vendor would
  divide by zero and never accept a NaN/inf cost, the same outcome).
* Empty input: a single empty leaf; the root box is then the padded box of the origin,
  [-1e-4, 1e-4]^3.
* A child of a binned node with N <= 8 is a binned leaf (input order).

Cost reported in ``stats.sah_cost``: the SAH of the finished tree with the builder's cost
model, in float64, relative to the root box:
sum over inner nodes of C_node * SA(node) / SA(root) + sum over leaves of
(C_node + C_prim * n) * SA(leaf) / SA(root), SA = XY + XZ + YZ (half surface area). This is
the recursive split cost of 2.4 expanded over the tree; :func:`kdtree_sah` computes the same
number from packed nodes with the stored split values.

Implementation
--------------
All hot loops are numba ``njit(cache=True)`` over flat arrays, with explicit work stacks
(no recursion, no Python objects). The build runs in three steps:

1. ``_build_upper``: the binned nodes, depth-first; each non-root child with
   8 < N <= 512 becomes a placeholder node and a *job* (its triangle ids and box).
   Binned counting is a 16-bucket histogram per axis (plane estimate + exact fix-up
   against the 15 stored plane values), classification is branch-free.
2. ``_exact_jobs``: the exact subtrees, independent of each other, on a thread pool
   (``THREADS``, default min(4, CPUs); the numba worker releases the GIL). Per job the
   events of each axis are radix-sorted once into the vendor's merge order, which is a
   total order (see ``_radix_events``), so each node keeps one event list per axis, a
   child's lists are its parent's filtered in order, and the sweep is a single pass.
3. ``_assemble``: the job subtrees spliced into the placeholders, giving the pre-order
   tree with left child = n + 1 and the lists in leaf order; statistics.

No numba ``prange``: its OpenMP workers spin after a parallel region and compete with the
job threads on a small shared machine. The output is identical for any thread count.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numba import njit

from rchal.spec.numformats import f24_decode_array, f24_encode_array
from rchal.spec.records import AXIS_LEAF, KD_NODE

__all__ = [
    "C_NODE", "C_PRIM", "MAX_LEAF", "MAX_TDN", "KdTree", "KdTreeStats", "SplitChoice",
    "build_kdtree", "decode_kdtree", "walk_kdtree", "kdtree_sah", "triangle_bounds", "root_box",
    "choose_split_binned", "choose_split_exact",
]

C_NODE = np.float32(1.7072)
C_PRIM = np.float32(np.float32(3.4623) + np.float32(0.0068))
ACCEPT = np.float32(0.8)
PAD = np.float32(1e-4)
MAX_LEAF = 8          # m_dwMaxLeaf: a node with N <= 8 is a leaf
MAX_TDN = 512         # m_dwMaxTDN: a child with N <= 512 switches to the exact sweep
N_PLANES = 15         # binned candidates per axis
_F32_SIXTEEN = np.float32(16.0)

_JOB = 255            # placeholder axis of an upper-tree node whose subtree is an exact job
THREADS = max(1, min(4, os.cpu_count() or 1))
"""Threads for the exact subtrees (numba nogil); the result does not depend on it."""
_LEFT, _RIGHT, _BOTH = 1, 2, 3
_QMASK = np.uint32(0xFFFFFF80)
_F24_SAT_POS = np.uint32((191 << 23) | (0xFFFF << 7))   # decode of 0x7FFFFF


# --------------------------------------------------------------------------- bounds (2.1, 2.2)

def triangle_bounds(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """2.1: quantised per-triangle bounds (N, 3) float32 lo, hi and the unquantised scene box.

    Quantisation clears the low 7 bits of the float32 pattern (truncation toward zero to an
    f24 value); -0.0 is normalised to +0.0 so that equal positions compare and sort equal.
    For N = 0 the scene box is the origin.
    """
    lo, hi, *_, smin, smax = _bounds_kernel(_check_vertices(vertices))
    return lo.T, hi.T, smin, smax


def root_box(scene_min: np.ndarray, scene_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2.2: the padded root box, float32: +-1e-4 of the extent, +-1e-4 for a flat axis."""
    smin = np.asarray(scene_min, np.float32)
    smax = np.asarray(scene_max, np.float32)
    ext = smax - smin
    pad = np.where(ext != 0, ext * PAD, PAD).astype(np.float32)
    return (smin - pad).astype(np.float32), (smax + pad).astype(np.float32)


def _check_vertices(vertices: np.ndarray) -> np.ndarray:
    v = np.asarray(vertices)
    if v.ndim != 3 or v.shape[1:] != (3, 3):
        raise ValueError(f"vertices must have shape (N, 3, 3), got {v.shape}")
    if v.shape[0] >= 1 << 24:
        raise ValueError(f"{v.shape[0]} triangles: node and list fields are 24 bits wide")
    v = np.ascontiguousarray(v, dtype=np.float32)
    if not np.isfinite(v).all():
        raise ValueError("vertices must be finite")
    return v


def _quantise_bits(x: np.ndarray) -> np.ndarray:
    b = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32) & _QMASK
    b[b == np.uint32(0x80000000)] = 0
    return b.view(np.float32)


def _order_keys(x: np.ndarray) -> np.ndarray:
    """uint32 keys whose integer order is the float order of x (x without -0.0 or NaN)."""
    b = x.view(np.uint32)
    return np.where(b & np.uint32(0x80000000), ~b, b | np.uint32(0x80000000)).astype(np.uint32)


def _f24_exact(x: np.ndarray) -> np.ndarray:
    """True where a quantised bound is exactly an f24 value (not flushed or saturated)."""
    b = x.view(np.uint32)
    e = (b >> 23) & 0xFF
    return (b == 0) | ((e >= 65) & (e <= 191))


@dataclass(frozen=True)
class _Prepared:
    lo: np.ndarray      # (3, N) float32 quantised
    hi: np.ndarray
    flo: np.ndarray     # (3, N) uint8 event flags
    fhi: np.ndarray
    okl: np.ndarray     # (3, N) bool: bound is f24-exact
    okh: np.ndarray
    klo: np.ndarray     # (3, N) uint32 order keys
    khi: np.ndarray


def _prepare(lo_q: np.ndarray, hi_q: np.ndarray) -> _Prepared:
    lo = np.ascontiguousarray(np.asarray(lo_q, np.float32).T)
    hi = np.ascontiguousarray(np.asarray(hi_q, np.float32).T)
    planar = lo == hi
    flo = np.where(planar, 1, 2).astype(np.uint8)
    fhi = np.where(planar, 1, 0).astype(np.uint8)
    return _Prepared(lo, hi, flo, fhi, _f24_exact(lo), _f24_exact(hi), _order_keys(lo), _order_keys(hi))


# --------------------------------------------------------------------------- numba kernels

@njit(cache=True)
def _f24q_inplace(a):
    """The value an f24 field stores for each float32 of a (HARDWARE.md 5.1), in place."""
    b = a.view(np.uint32)
    for k in range(b.size):
        e = (b[k] >> np.uint32(23)) & np.uint32(0xFF)
        if e <= 64:
            b[k] = np.uint32(0)
        elif e >= 192:
            b[k] = (b[k] & np.uint32(0x80000000)) | _F24_SAT_POS
        else:
            b[k] = b[k] & _QMASK


@njit(cache=True)
def _f24q_array(x):
    out = x.copy()
    _f24q_inplace(out)
    return out


@njit(cache=True, inline="always")
def _split_cost(sa, yzs, yz, ell, nl, nr):
    """2.4 split cost in float32: C_node + [SA_L (C_node + C_prim N_L) + SA_R (...)] / SA."""
    sal = yzs * ell + yz
    sar = sa - yzs * ell
    return C_NODE + (sal * (C_NODE + C_PRIM * np.float32(nl))
                     + sar * (C_NODE + C_PRIM * np.float32(nr))) / sa


@njit(cache=True, inline="always")
def _leaf_cost(n):
    return C_NODE + C_PRIM * np.float32(n)


@njit(cache=True)
def _axis_order(ex, ey, ez):
    """2.5: axes by decreasing extent with the vendor's strict comparisons."""
    if ex > ey and ex > ez:
        if ey > ez:
            return 0, 1, 2
        return 0, 2, 1
    if ey > ez:
        if ex > ez:
            return 1, 0, 2
        return 1, 2, 0
    if ex > ey:
        return 2, 0, 1
    return 2, 1, 0


@njit(cache=True, inline="always")
def _surface_terms(box, a):
    """SA, Y+Z and Y*Z for split axis a of box (float32, box = min xyz, max xyz)."""
    b = (a + 1) % 3
    c = (a + 2) % 3
    x = box[3 + a] - box[a]
    y = box[3 + b] - box[b]
    z = box[3 + c] - box[c]
    return x * y + x * z + y * z, y + z, y * z, x * y, x * z


@njit(cache=True)
def _binned_planes(bmin, bmax, q):
    """2.6 planes p_i = min + i (max - min) / 16, i = 1..15, stored as f24(p_i) in q."""
    step = (bmax - bmin) / _F32_SIXTEEN
    for i in range(N_PLANES):
        q[i] = bmin + np.float32(i + 1) * step
    _f24q_inplace(q)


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
def _hist_serial(lo_a, hi_a, ids, k0, k1, q, hist_lo, hist_hi, diff):
    # planes are about q[0] + i * step: count below x ~ (x - (q[0] - step)) / step
    span = np.float64(q[14]) - np.float64(q[0])
    inv = 14.0 / span if span > 0 else 0.0
    base = np.float64(q[0]) - (span / 14.0)
    for k in range(k0, k1):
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

    Counting rules of 2.6 at the stored plane value q_i (see the module docstring):
    hi < q or (hi == q and lo < q) -> left; lo == hi == q -> left for planes 1-8, right for
    9-15; lo < q < hi -> both; otherwise right. Equivalently N_L = #{lo < q} (+ planar on
    the plane for i <= 8) and N_R = #{hi > q} (+ planar on the plane for i >= 9), counted
    with a histogram over the 15 sorted plane values. counts (15, 2) receives N_L, N_R.
    """
    _binned_planes(bmin, bmax, q)
    hist_lo = np.zeros(16, np.int64)
    hist_hi = np.zeros(16, np.int64)
    diff = np.zeros(17, np.int64)
    _hist_serial(lo_a, hi_a, ids, 0, n, q, hist_lo, hist_hi, diff)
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
        c = _split_cost(sa, yzs, yz, qi - bmin, nl, nr)
        if c <= best:
            best = c
            best_i = i
    return best, best_i


@njit(cache=True)
def _choose_binned(lo, hi, ids, n, box, q, counts, axis_cost, axis_pos):
    """Binned split of a node (2.5 + 2.6): (axis or -1 for a leaf, stored plane, cost).

    axis_cost / axis_pos (3,) receive each evaluated axis' best (NaN if not evaluated or
    skipped); counts (3, 15, 2) the per-plane counts.
    """
    c_leaf = _leaf_cost(n)
    limit = ACCEPT * c_leaf
    for a in range(3):
        axis_cost[a] = np.nan
        axis_pos[a] = np.nan
    order = _axis_order(box[3] - box[0], box[4] - box[1], box[5] - box[2])
    best_cost = c_leaf
    best_axis = -1
    best_q = np.float32(0.0)
    for r in range(3):
        a = order[r]
        sa, yzs, yz, xy, xz = _surface_terms(box, a)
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
def _sweep_axis(lo_a, hi_a, flo_a, fhi_a, okl_a, okh_a, EV, n, bmin, bmax, sa, yzs, yz, c_leaf):
    """2.7 sweep of one axis over its 2n events in merge order (see _sort_events).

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
            c = _split_cost(sa, yzs, yz, p - bmin, nl, nr)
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
def _choose_exact(lo, hi, flo, fhi, okl, okh, events, off, n, box, axis_cost, axis_pos):
    """Exact split of a node (2.5 + 2.7) over its three event lists at events[off:off+6n].

    Returns (axis or -1, p*, f*, t*, is_end, N_L, N_R, cost).
    """
    c_leaf = _leaf_cost(n)
    limit = ACCEPT * c_leaf
    for a in range(3):
        axis_cost[a] = np.nan
        axis_pos[a] = np.nan
    order = _axis_order(box[3] - box[0], box[4] - box[1], box[5] - box[2])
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
        sa, yzs, yz, xy, xz = _surface_terms(box, a)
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

    Rules 2 and 4 are made consistent with the sweep counts for non-planar triangles (see
    the module docstring): such a triangle that the tie rule would put on the side it does
    not extend into is listed on both sides, as the sweep counted it.
    """
    if hi < p or (hi == p and fh < f):
        return _LEFT
    if hi == p and fh == f:
        if t < ts:
            return _LEFT
        if t > ts:
            if f == 0:           # non-planar end tie: starts left of p, counted in both
                return _BOTH
            return _RIGHT
        return _LEFT if is_end else _RIGHT
    if lo > p or (lo == p and fl > f):
        return _RIGHT
    if lo == p and fl == f:      # f == 2 here: a non-planar start tie
        if t < ts:
            return _BOTH         # vendor: left; it extends right and the sweep counted both
        return _RIGHT
    return _BOTH


@njit(cache=True)
def _exact_classify(lo_a, hi_a, flo_a, fhi_a, EV, n, p, f, ts, is_end, nl, nr, side):
    """Side of every triangle of an exact node (side indexed by triangle id); (n_L, n_R)."""
    cl = 0
    cr = 0
    for k in range(2 * n):
        ev = EV[k]
        if ev & 1:
            continue
        t = ev >> 1
        if nl == 0:
            s = _RIGHT
        elif nr == 0:
            s = _LEFT
        else:
            s = _exact_side(lo_a[t], hi_a[t], flo_a[t], fhi_a[t], t, p, f, ts, is_end)
        side[t] = s
        cl += s & _LEFT
        cr += s >> 1
    return cl, cr


@njit(cache=True)
def _radix_events(kpos_s, flag_s, kpos_e, flag_e, ids, n, out, base, a, b, hist):
    """out[base:base+2n] = the 2n events of one axis in the vendor's merge order, as
    2 * triangle + (1 for an end event).

    The vendor merges the (lo, flag_lo) list of start events with the (hi, flag_hi) list of
    end events: smaller position first; at equal positions the end event first if
    flag_start > flag_end, else the end event first if the start event's triangle has the
    larger index, else the start event. With start groups planar = 1 / start = 2 and end
    groups end = 0 / planar = 1 this is exactly the order of the key
    (position, group, triangle, start before end): non-planar ends, then the planar
    triangles' start/end pairs by index, then non-planar starts. A total order, so a child's
    event list is its parent's filtered in order (no re-sort) and the sweep is one pass.
    Stable LSD radix over the 34-bit (position key << 2 | group), the events laid out by
    (triangle, start/end) beforehand (ids ascending); constant digits are skipped.
    """
    for k in range(n):
        t = ids[k]
        tt = np.uint64(2 * t)
        a[2 * k] = (((np.uint64(kpos_s[t]) << np.uint64(2)) | np.uint64(flag_s[t])) << np.uint64(30)) | tt
        a[2 * k + 1] = (((np.uint64(kpos_e[t]) << np.uint64(2)) | np.uint64(flag_e[t])) << np.uint64(30)) | (tt + np.uint64(1))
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
def _sort_events(klo, khi, flo, fhi, ids, n, out, off):
    """The three event lists of an exact subtree root (sorted once), at out[off:off+6n]."""
    a = np.empty(max(2 * n, 1), np.uint64)
    b = np.empty(max(2 * n, 1), np.uint64)
    hist = np.zeros((5, 256), np.int64)
    for ax in range(3):
        _radix_events(klo[ax], flo[ax], khi[ax], fhi[ax], ids, n, out, off + 2 * ax * n, a, b, hist)


@njit(cache=True)
def _grow(a, need):
    if need <= a.shape[0]:
        return a
    cap = max(need, 2 * a.shape[0])
    b = np.empty(cap, a.dtype)
    b[:a.shape[0]] = a
    return b


@njit(cache=True)
def _grow2(a, need):
    if need <= a.shape[0]:
        return a
    cap = max(need, 2 * a.shape[0])
    b = np.empty((cap, a.shape[1]), a.dtype)
    b[:a.shape[0]] = a
    return b


@njit(cache=True, inline="always")
def _half_area64(box):
    x = np.float64(box[3]) - np.float64(box[0])
    y = np.float64(box[4]) - np.float64(box[1])
    z = np.float64(box[5]) - np.float64(box[2])
    return x * y + x * z + y * z


@njit(cache=True)
def _bounds_kernel(v):
    """2.1 for all triangles in one pass, in the (3, N) layout of the builder.

    Returns quantised lo, hi (float32), event flags flo, fhi, f24-exactness okl, okh,
    float-order keys klo, khi, and the unquantised scene box smin, smax.
    """
    n = v.shape[0]
    lo = np.empty((3, n), np.float32)
    hi = np.empty((3, n), np.float32)
    flo = np.empty((3, n), np.uint8)
    fhi = np.empty((3, n), np.uint8)
    okl = np.empty((3, n), np.bool_)
    okh = np.empty((3, n), np.bool_)
    klo = np.empty((3, n), np.uint32)
    khi = np.empty((3, n), np.uint32)
    nch = 1
    cmin = np.full((nch, 3), np.inf, np.float32)
    cmax = np.full((nch, 3), -np.inf, np.float32)
    lob = lo.view(np.uint32)
    hib = hi.view(np.uint32)
    size = (n + nch - 1) // nch
    for c in range(nch):
        for i in range(min(n, c * size), min(n, (c + 1) * size)):
            for a in range(3):
                x0 = v[i, 0, a]
                x1 = v[i, 1, a]
                x2 = v[i, 2, a]
                l = x0
                h = x0
                if x1 < l:
                    l = x1
                if x2 < l:
                    l = x2
                if x1 > h:
                    h = x1
                if x2 > h:
                    h = x2
                if l < cmin[c, a]:
                    cmin[c, a] = l
                if h > cmax[c, a]:
                    cmax[c, a] = h
                lo[a, i] = l
                hi[a, i] = h
                bl = lob[a, i] & _QMASK
                bh = hib[a, i] & _QMASK
                if bl == np.uint32(0x80000000):
                    bl = np.uint32(0)
                if bh == np.uint32(0x80000000):
                    bh = np.uint32(0)
                lob[a, i] = bl
                hib[a, i] = bh
                if bl == bh:
                    flo[a, i] = 1
                    fhi[a, i] = 1
                else:
                    flo[a, i] = 2
                    fhi[a, i] = 0
                el = (bl >> np.uint32(23)) & np.uint32(0xFF)
                eh = (bh >> np.uint32(23)) & np.uint32(0xFF)
                okl[a, i] = bl == 0 or (el >= 65 and el <= 191)
                okh[a, i] = bh == 0 or (eh >= 65 and eh <= 191)
                klo[a, i] = ~bl if (bl & np.uint32(0x80000000)) else (bl | np.uint32(0x80000000))
                khi[a, i] = ~bh if (bh & np.uint32(0x80000000)) else (bh | np.uint32(0x80000000))
    smin = np.zeros(3, np.float32)
    smax = np.zeros(3, np.float32)
    if n > 0:
        for a in range(3):
            smin[a] = cmin[0, a]
            smax[a] = cmax[0, a]
            for c in range(1, nch):
                if cmin[c, a] < smin[a]:
                    smin[a] = cmin[c, a]
                if cmax[c, a] > smax[a]:
                    smax[a] = cmax[c, a]
    return lo, hi, flo, fhi, okl, okh, klo, khi, smin, smax


@njit(cache=True)
def _build_upper(lo, hi, root):
    """The binned part of the driver (2.3, 2.6), depth-first with an explicit work stack.

    Emits nodes in pre-order: inner (axis 0-2, split, index = right child), leaf (axis 3,
    count, index = start in the upper list) and, for every non-root child with
    8 < N <= 512, a placeholder (axis _JOB, index = job number) for its exact subtree;
    the job's triangle ids (ascending) and box are recorded.
    Triangle-id segments live on a LIFO buffer: a node's children are written above its
    own segment, right child first, so the left child (popped next) is on top.
    """
    n_tri = lo.shape[1]
    cap = 64
    u_axis = np.empty(cap, np.uint8)
    u_split = np.zeros(cap, np.float32)
    u_index = np.zeros(cap, np.int64)
    u_count = np.zeros(cap, np.int64)
    u_depth = np.zeros(cap, np.int64)
    u_box = np.empty((cap, 6), np.float32)
    u_lists = np.empty(64, np.int32)
    job_ids = np.empty(max(16, n_tri + n_tri // 4), np.int32)
    job_off = np.empty(64, np.int64)
    job_n = np.empty(64, np.int64)
    job_box = np.empty((64, 6), np.float32)
    n_nodes = 0
    n_list = 0
    n_jobs = 0
    n_job_ids = 0
    guard = 0

    s_off = np.empty(64, np.int64)
    s_n = np.empty(64, np.int64)
    s_patch = np.empty(64, np.int64)
    s_depth = np.empty(64, np.int64)
    s_box = np.empty((64, 6), np.float32)

    bseg = np.empty(max(16, 4 * n_tri), np.int32)
    for k in range(n_tri):
        bseg[k] = k
    tmp_l = np.empty(n_tri + 1, np.int32)
    q = np.empty(N_PLANES, np.float32)
    counts = np.zeros((3, N_PLANES, 2), np.int64)
    axis_cost = np.empty(3, np.float32)
    axis_pos = np.empty(3, np.float32)
    box_l = np.empty(6, np.float32)
    box_r = np.empty(6, np.float32)

    s_off[0] = 0
    s_n[0] = n_tri
    s_patch[0] = -1
    s_depth[0] = 0
    s_box[0] = root
    sp = 1
    while sp > 0:
        sp -= 1
        off = s_off[sp]
        n = s_n[sp]
        depth = s_depth[sp]
        box = s_box[sp].copy()
        cur = n_nodes
        if cur >= u_axis.shape[0]:
            u_axis = _grow(u_axis, cur + 1)
            u_split = _grow(u_split, cur + 1)
            u_index = _grow(u_index, cur + 1)
            u_count = _grow(u_count, cur + 1)
            u_depth = _grow(u_depth, cur + 1)
            u_box = _grow2(u_box, cur + 1)
        if s_patch[sp] >= 0:
            u_index[s_patch[sp]] = cur
        u_box[cur] = box
        u_depth[cur] = depth
        u_count[cur] = n
        n_nodes += 1
        if depth > 0 and n > MAX_LEAF and n <= MAX_TDN:
            # the exact sweep takes over this subtree (a job, built later)
            if n_jobs >= job_n.shape[0]:
                job_off = _grow(job_off, n_jobs + 1)
                job_n = _grow(job_n, n_jobs + 1)
                job_box = _grow2(job_box, n_jobs + 1)
            job_ids = _grow(job_ids, n_job_ids + n)
            job_ids[n_job_ids:n_job_ids + n] = bseg[off:off + n]
            job_off[n_jobs] = n_job_ids
            job_n[n_jobs] = n
            job_box[n_jobs] = box
            u_axis[cur] = _JOB
            u_index[cur] = n_jobs
            n_jobs += 1
            n_job_ids += n
            continue
        a = -1
        qv = np.float32(0.0)
        if n > MAX_LEAF:
            a, qv, c = _choose_binned(lo, hi, bseg[off:off + n], n, box, q, counts, axis_cost, axis_pos)
        nl = 0
        nr = 0
        top = off + n
        if a >= 0:
            # Classify against the stored plane value qv = f24(p): the node stores qv, so
            # every triangle is in every leaf whose stored-split box it overlaps.
            bseg = _grow(bseg, top + 2 * n + 1)
            lo_a = lo[a]
            hi_a = hi[a]
            for k in range(off, top):        # branch-free: always write, advance if taken
                t = bseg[k]
                tl = lo_a[t]
                th = hi_a[t]
                tmp_l[nl] = t
                nl += (tl < qv) | (th <= qv)
                bseg[top + nr] = t
                nr += th > qv
            for k in range(6):
                box_l[k] = box[k]
                box_r[k] = box[k]
            box_l[3 + a] = qv
            box_r[a] = qv
            if (nl == n and box_l[3 + a] == box[3 + a]) or (nr == n and box_r[a] == box[a]):
                a = -1                       # no-progress guard (never reached, see docs)
                guard += 1
        if a < 0:
            u_lists = _grow(u_lists, n_list + n)
            u_lists[n_list:n_list + n] = bseg[off:off + n]
            u_axis[cur] = AXIS_LEAF
            u_index[cur] = n_list
            n_list += n
            continue
        bseg[top + nr:top + nr + nl] = tmp_l[:nl]
        u_axis[cur] = a
        u_split[cur] = qv
        if sp + 2 > s_off.shape[0]:
            s_off = _grow(s_off, sp + 2)
            s_n = _grow(s_n, sp + 2)
            s_patch = _grow(s_patch, sp + 2)
            s_depth = _grow(s_depth, sp + 2)
            s_box = _grow2(s_box, sp + 2)
        s_off[sp] = top
        s_n[sp] = nr
        s_patch[sp] = cur
        s_depth[sp] = depth + 1
        s_box[sp] = box_r
        s_off[sp + 1] = top + nr
        s_n[sp + 1] = nl
        s_patch[sp + 1] = -1
        s_depth[sp + 1] = depth + 1
        s_box[sp + 1] = box_l
        sp += 2
    return (u_axis[:n_nodes].copy(), u_split[:n_nodes].copy(), u_index[:n_nodes].copy(),
            u_count[:n_nodes].copy(), u_depth[:n_nodes].copy(), u_box[:n_nodes].copy(),
            u_lists[:n_list].copy(), job_ids[:n_job_ids].copy(), job_off[:n_jobs].copy(),
            job_n[:n_jobs].copy(), job_box[:n_jobs].copy(), guard)


@njit(cache=True, nogil=True)
def _exact_jobs(lo, hi, flo, fhi, okl, okh, klo, khi, job_ids, job_off, job_n, job_box, j0, j1):
    """Exact-sweep subtrees (2.7) of jobs j0..j1-1, each in pre-order from local index 0.

    Per job: events sorted once; each node's six sorted lists are a block of 6n ids on a
    LIFO buffer, children written above the parent (right block, then left block), filtered
    in order from the parent's lists. Node index fields are job-local (right child = local
    node index, leaf = local list index). Returns the nodes of all jobs concatenated, the
    lists, per-job node and list counts, and the number of guard leaves.
    """
    n_tri = lo.shape[1]
    cap = 64
    o_axis = np.empty(cap, np.uint8)
    o_split = np.zeros(cap, np.float32)
    o_index = np.zeros(cap, np.int64)
    o_count = np.zeros(cap, np.int64)
    o_depth = np.zeros(cap, np.int64)
    o_box = np.empty((cap, 6), np.float32)
    lists = np.empty(64, np.int32)
    jn_nodes = np.zeros(j1 - j0, np.int64)
    jn_lists = np.zeros(j1 - j0, np.int64)
    n_nodes = 0
    n_list = 0
    guard = 0

    s_off = np.empty(64, np.int64)
    s_n = np.empty(64, np.int64)
    s_patch = np.empty(64, np.int64)
    s_depth = np.empty(64, np.int64)
    s_box = np.empty((64, 6), np.float32)
    eseg = np.empty(6 * MAX_TDN * 16, np.int32)
    side = np.zeros(max(1, n_tri), np.uint8)
    axis_cost = np.empty(3, np.float32)
    axis_pos = np.empty(3, np.float32)
    box_l = np.empty(6, np.float32)
    box_r = np.empty(6, np.float32)

    for j in range(j0, j1):
        node_base = n_nodes
        list_base = n_list
        n0 = job_n[j]
        ids0 = job_ids[job_off[j]:job_off[j] + n0]
        eseg = _grow(eseg, 6 * n0)
        _sort_events(klo, khi, flo, fhi, ids0, n0, eseg, 0)
        s_off[0] = 0
        s_n[0] = n0
        s_patch[0] = -1
        s_depth[0] = 0
        s_box[0] = job_box[j]
        sp = 1
        while sp > 0:
            sp -= 1
            off = s_off[sp]
            n = s_n[sp]
            depth = s_depth[sp]
            box = s_box[sp].copy()
            cur = n_nodes
            if cur >= o_axis.shape[0]:
                o_axis = _grow(o_axis, cur + 1)
                o_split = _grow(o_split, cur + 1)
                o_index = _grow(o_index, cur + 1)
                o_count = _grow(o_count, cur + 1)
                o_depth = _grow(o_depth, cur + 1)
                o_box = _grow2(o_box, cur + 1)
            if s_patch[sp] >= 0:
                o_index[s_patch[sp]] = cur - node_base
            o_box[cur] = box
            o_depth[cur] = depth
            o_count[cur] = n
            n_nodes += 1
            a = -1
            if n > MAX_LEAF:
                a, p, f, ts, is_end, snl, snr, c = _choose_exact(lo, hi, flo, fhi, okl, okh, eseg,
                                                                 off, n, box, axis_cost, axis_pos)
            if a >= 0:
                EVa = eseg[off + 2 * a * n: off + 2 * (a + 1) * n]
                nl, nr = _exact_classify(lo[a], hi[a], flo[a], fhi[a], EVa, n, p, f, ts,
                                         is_end, snl, snr, side)
                for k in range(6):
                    box_l[k] = box[k]
                    box_r[k] = box[k]
                box_l[3 + a] = p
                box_r[a] = p
                if (nl == n and box_l[3 + a] == box[3 + a]) or (nr == n and box_r[a] == box[a]):
                    a = -1                   # no-progress guard (never reached, see docs)
                    guard += 1
            if a < 0:
                lists = _grow(lists, n_list + n)
                w = n_list
                for k in range(off, off + 2 * n):        # lo-sorted order of axis x
                    ev = eseg[k]
                    if not ev & 1:
                        lists[w] = ev >> 1
                        w += 1
                o_axis[cur] = AXIS_LEAF
                o_index[cur] = n_list - list_base
                n_list += n
                continue
            o_axis[cur] = a
            o_split[cur] = p
            # children: right block at top, left block above it, each the parent's event
            # lists filtered in order (branch-free: always write, advance if on that side)
            # (a write past the end of a list lands on the start of the next list, which is
            # written later, except for the last right list: its end is the left block's
            # first slot, saved and restored; a child that takes all triangles is a copy)
            top = off + 6 * n
            lb = top + 6 * nr
            eseg = _grow(eseg, lb + 6 * nl + 1)
            if nl == 0 or nr == 0:
                eseg[top:top + 6 * n] = eseg[off:off + 6 * n]
            else:
                keep = eseg[lb]
                for ax in range(3):
                    if ax == 2:
                        keep = eseg[lb]
                    src = off + 2 * ax * n
                    wr = top + 2 * ax * nr
                    wl = lb + 2 * ax * nl
                    for k in range(src, src + 2 * n):
                        ev = eseg[k]
                        s = side[ev >> 1]
                        eseg[wr] = ev
                        wr += s >> 1
                        eseg[wl] = ev
                        wl += s & 1
                eseg[lb] = keep
            if sp + 2 > s_off.shape[0]:
                s_off = _grow(s_off, sp + 2)
                s_n = _grow(s_n, sp + 2)
                s_patch = _grow(s_patch, sp + 2)
                s_depth = _grow(s_depth, sp + 2)
                s_box = _grow2(s_box, sp + 2)
            s_off[sp] = top
            s_n[sp] = nr
            s_patch[sp] = cur
            s_depth[sp] = depth + 1
            s_box[sp] = box_r
            s_off[sp + 1] = lb
            s_n[sp + 1] = nl
            s_patch[sp + 1] = -1
            s_depth[sp + 1] = depth + 1
            s_box[sp + 1] = box_l
            sp += 2
        jn_nodes[j - j0] = n_nodes - node_base
        jn_lists[j - j0] = n_list - list_base
    return (o_axis[:n_nodes].copy(), o_split[:n_nodes].copy(), o_index[:n_nodes].copy(),
            o_count[:n_nodes].copy(), o_depth[:n_nodes].copy(), o_box[:n_nodes].copy(),
            lists[:n_list].copy(), jn_nodes, jn_lists, guard)


@njit(cache=True)
def _assemble(u_axis, u_split, u_index, u_count, u_depth, u_box, u_lists,
              e_axis, e_split, e_index, e_count, e_depth, e_box, e_lists, jn_nodes, jn_lists, root):
    """Stitch the upper tree and the job subtrees into one pre-order tree (2.8).

    Returns axis, split, index (inner: right child, leaf: list start; local to the tree),
    count, box, list, and statistics (leaves, empty leaves, max leaf, max depth; SAH).
    """
    n_up = u_axis.shape[0]
    n_jobs = jn_nodes.shape[0]
    j_node_off = np.zeros(n_jobs + 1, np.int64)
    j_list_off = np.zeros(n_jobs + 1, np.int64)
    for j in range(n_jobs):
        j_node_off[j + 1] = j_node_off[j] + jn_nodes[j]
        j_list_off[j + 1] = j_list_off[j] + jn_lists[j]
    # final index of every upper node
    newidx = np.empty(n_up, np.int64)
    m = 0
    for u in range(n_up):
        newidx[u] = m
        m += jn_nodes[u_index[u]] if u_axis[u] == _JOB else 1
    n_list_total = u_lists.shape[0] + j_list_off[n_jobs]
    axis = np.empty(m, np.uint8)
    split = np.zeros(m, np.float32)
    index = np.zeros(m, np.int64)
    count = np.zeros(m, np.int64)
    box = np.empty((m, 6), np.float32)
    lists = np.empty(n_list_total, np.int32)
    leaves = 0
    empty = 0
    max_leaf = 0
    max_depth = 0
    sah = 0.0
    lpos = 0
    for u in range(n_up):
        i = newidx[u]
        if u_axis[u] == _JOB:
            j = u_index[u]
            e0 = j_node_off[j]
            l0 = j_list_off[j]
            for k in range(jn_nodes[j]):
                e = e0 + k
                d = i + k
                axis[d] = e_axis[e]
                split[d] = e_split[e]
                count[d] = e_count[e]
                box[d] = e_box[e]
                dep = u_depth[u] + e_depth[e]
                if dep > max_depth:
                    max_depth = dep
                if e_axis[e] == AXIS_LEAF:
                    index[d] = lpos + e_index[e]
                else:
                    index[d] = i + e_index[e]
            nl = jn_lists[j]
            lists[lpos:lpos + nl] = e_lists[l0:l0 + nl]
            lpos += nl
        else:
            axis[i] = u_axis[u]
            split[i] = u_split[u]
            count[i] = u_count[u]
            box[i] = u_box[u]
            if u_depth[u] > max_depth:
                max_depth = u_depth[u]
            if u_axis[u] == AXIS_LEAF:
                n = u_count[u]
                index[i] = lpos
                lists[lpos:lpos + n] = u_lists[u_index[u]:u_index[u] + n]
                lpos += n
            else:
                index[i] = newidx[u_index[u]]
    for i in range(m):                       # statistics in pre-order (as kdtree_sah sums)
        sa = _half_area64(box[i])
        if axis[i] == AXIS_LEAF:
            n = count[i]
            leaves += 1
            if n == 0:
                empty += 1
            if n > max_leaf:
                max_leaf = n
            sah += (np.float64(C_NODE) + np.float64(C_PRIM) * n) * sa
        else:
            sah += np.float64(C_NODE) * sa
    sa_root = _half_area64(root)
    if sa_root > 0:
        sah = sah / sa_root
    stats = np.array([leaves, empty, max_leaf, max_depth], np.int64)
    return axis, split, index, count, box, lists, stats, sah


# --------------------------------------------------------------------------- public API

@dataclass(frozen=True)
class KdTreeStats:
    """Statistics of a built tree (see the module docstring for ``sah_cost``)."""

    nodes: int
    leaves: int
    empty_leaves: int
    mean_leaf_size: float       # over non-empty leaves
    max_leaf_size: int
    max_depth: int              # root = 0
    list_entries: int
    sah_cost: float
    guard_leaves: int           # leaves made by the no-progress guard (expected 0)


@dataclass(frozen=True)
class KdTree:
    """A built kd-tree in the device formats.

    nodes: (M, 2) uint32 KD_NODE records, node i at absolute index node_start + i;
    lists: (L,) uint32 absolute primitive indices, entry j at absolute list_start + j;
    box_min, box_max: (3,) float32 padded root box (2.2);
    node_boxes: (M, 2, 3) float32 box of every node as the builder saw it (equal to the
    boxes a decoder derives from the stored splits; for tests and debugging).
    """

    nodes: np.ndarray
    lists: np.ndarray
    box_min: np.ndarray
    box_max: np.ndarray
    stats: KdTreeStats
    node_boxes: np.ndarray
    node_start: int = 0
    list_start: int = 0
    prim_start: int = 0


_EXECUTOR: ThreadPoolExecutor | None = None
_EXECUTOR_THREADS = 0


def _run_jobs(args: tuple) -> list[tuple]:
    """Build the exact subtrees: contiguous job ranges of about equal triangle counts (four
    per thread, so a thread slowed down by other load does not hold up the rest), run on a
    thread pool; the numba worker releases the GIL. The result does not depend on THREADS."""
    job_n = args[10]
    n_jobs = len(job_n)
    threads = max(1, int(THREADS))
    if threads == 1 or n_jobs < 2:
        return [_exact_jobs(*args, 0, n_jobs)]
    pieces = min(n_jobs, 4 * threads)
    cum = np.cumsum(job_n)
    cuts = [0] + [int(np.searchsorted(cum, cum[-1] * w / pieces)) for w in range(1, pieces)] + [n_jobs]
    ranges = [(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    global _EXECUTOR, _EXECUTOR_THREADS
    if _EXECUTOR is None or _EXECUTOR_THREADS != threads:
        if _EXECUTOR is not None:
            _EXECUTOR.shutdown(wait=False)
        _EXECUTOR = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="kdtree")
        _EXECUTOR_THREADS = threads
    futures = [_EXECUTOR.submit(_exact_jobs, *args, a, b) for a, b in ranges]
    return [f.result() for f in futures]


def build_kdtree(vertices: np.ndarray, node_start: int = 0, list_start: int = 0,
                 prim_start: int = 0) -> KdTree:
    """Build the vendor's SAH kd-tree over world-space triangles (N, 3, 3) float32.

    node_start, list_start, prim_start: absolute index of the first node, list entry and
    primitive (HARDWARE.md 4.7); they are written into the right-child and list fields and
    into the list entries.
    """
    for name, v in (("node_start", node_start), ("list_start", list_start), ("prim_start", prim_start)):
        if int(v) != v or v < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
    lo, hi, flo, fhi, okl, okh, klo, khi, smin, smax = _bounds_kernel(_check_vertices(vertices))
    bmin, bmax = root_box(smin, smax)
    root = np.concatenate([bmin, bmax]).astype(np.float32)
    (u_axis, u_split, u_index, u_count, u_depth, u_box, u_lists,
     job_ids, job_off, job_n, job_box, guard) = _build_upper(lo, hi, root)
    parts = _run_jobs((lo, hi, flo, fhi, okl, okh, klo, khi, job_ids, job_off, job_n, job_box))
    cat = [np.concatenate([pt[k] for pt in parts]) for k in range(9)]
    guard += sum(int(pt[9]) for pt in parts)
    axis, split, index, count, boxes, lst, st, sah = _assemble(
        u_axis, u_split, u_index, u_count, u_depth, u_box, u_lists, *cat, root)
    leaf = axis == AXIS_LEAF
    number = np.where(leaf, count.astype(np.uint32), f24_encode_array(split)).astype(np.uint32)
    idx = np.where(leaf, index + int(list_start), index + int(node_start)).astype(np.uint32)
    nodes = KD_NODE.pack(len(axis), number=number, index=idx, axis=axis.astype(np.uint32))
    lists = (lst.astype(np.int64) + int(prim_start)).astype(np.uint32)
    leaves, empty, max_leaf, max_depth = (int(x) for x in st)
    nonempty = leaves - empty
    stats = KdTreeStats(nodes=len(axis), leaves=leaves, empty_leaves=empty,
                        mean_leaf_size=(len(lst) / nonempty) if nonempty else 0.0,
                        max_leaf_size=max_leaf, max_depth=max_depth, list_entries=len(lst),
                        sah_cost=float(sah), guard_leaves=guard)
    return KdTree(nodes=nodes, lists=lists, box_min=bmin, box_max=bmax, stats=stats,
                  node_boxes=boxes.reshape(-1, 2, 3), node_start=int(node_start),
                  list_start=int(list_start), prim_start=int(prim_start))


def walk_kdtree(nodes: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, node_start: int = 0):
    """Pre-order walk of packed nodes with the stored splits; yields
    (absolute index, box_min, box_max, axis, split value or count, index field).

    Raises ValueError if the nodes are not a pre-order tree (left child = n + 1, right
    child after the left subtree) covering every node exactly once.
    """
    f = KD_NODE.unpack(np.asarray(nodes, np.uint32).reshape(-1, 2))
    axis = f["axis"].astype(np.int64)
    number = f["number"]
    index = f["index"].astype(np.int64)
    split = f24_decode_array(number)
    m = len(axis)
    if m == 0:
        raise ValueError("no nodes")
    stack = [(0, np.asarray(box_min, np.float32).copy(), np.asarray(box_max, np.float32).copy())]
    expect = 0
    while stack:
        i, bmin, bmax = stack.pop()
        if i != expect:
            raise ValueError(f"node {i + node_start} visited out of pre-order (expected {expect + node_start})")
        expect += 1
        a = int(axis[i])
        if a == AXIS_LEAF:
            yield i + node_start, bmin, bmax, a, int(number[i]), int(index[i])
            continue
        if a > 2:
            raise ValueError(f"node {i + node_start}: axis field {a}")
        r = int(index[i]) - node_start
        if not (i + 1 < r < m):
            raise ValueError(f"node {i + node_start}: right child {index[i]} out of range")
        s = np.float32(split[i])
        yield i + node_start, bmin, bmax, a, float(s), int(index[i])
        lmax = bmax.copy()
        lmax[a] = min(bmax[a], s)
        rmin = bmin.copy()
        rmin[a] = max(bmin[a], s)
        stack.append((r, rmin, bmax))
        stack.append((i + 1, bmin, lmax))
    if expect != m:
        raise ValueError(f"{m - expect} nodes not reachable from the root")


def decode_kdtree(nodes: np.ndarray, lists: np.ndarray, box_min: np.ndarray, box_max: np.ndarray,
                  node_start: int = 0, list_start: int = 0) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Leaves of a packed tree, walked with the STORED (f24) split values (pure numpy).

    Returns [(box_min (3,), box_max (3,), primitive indices (k,) uint32), ...] in pre-order
    (= list order). A child's box is the parent's clipped at the stored split. ``lists``
    holds the list entries from absolute index list_start on.
    """
    lists = np.asarray(lists, np.uint32)
    out = []
    for _, bmin, bmax, a, number, index in walk_kdtree(nodes, box_min, box_max, node_start):
        if a != AXIS_LEAF:
            continue
        j = index - list_start
        if j < 0 or j + number > len(lists):
            raise ValueError(f"leaf list {index}..{index + number} outside the list")
        out.append((bmin, bmax, lists[j:j + number].copy()))
    return out


def kdtree_sah(nodes: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, node_start: int = 0) -> float:
    """SAH cost of a packed tree from its stored splits (same formula as stats.sah_cost)."""
    total = 0.0
    for _, bmin, bmax, a, number, _ in walk_kdtree(nodes, box_min, box_max, node_start):
        x, y, z = (float(bmax[k]) - float(bmin[k]) for k in range(3))
        sa = x * y + x * z + y * z
        if a == AXIS_LEAF:
            total += (float(C_NODE) + float(C_PRIM) * number) * sa
        else:
            total += float(C_NODE) * sa
    x, y, z = (float(box_max[k]) - float(box_min[k]) for k in range(3))
    sa_root = x * y + x * z + y * z
    return total / sa_root if sa_root > 0 else total


# --------------------------------------------------------------------------- split choosers (tests)

@dataclass(frozen=True)
class SplitChoice:
    """The split a chooser picks for one node.

    axis: 0..2, or -1 for a leaf; position: stored split value; cost, leaf_cost: float32;
    n_left, n_right: child counts from the classification; axis_cost, axis_position (3,):
    each evaluated axis' best (NaN if not evaluated); side: (n,) 1 left, 2 right, 3 both
    per input triangle (None for a leaf). Exact only: flag, triangle (chosen event's
    triangle, index into the input), is_end, sweep_left, sweep_right (the sweep's counts).
    Binned only: counts (3, 15, 2) N_L, N_R per plane of each evaluated axis.
    """

    axis: int
    position: float
    cost: float
    leaf_cost: float
    n_left: int
    n_right: int
    axis_cost: np.ndarray
    axis_position: np.ndarray
    side: np.ndarray | None
    flag: int = -1
    triangle: int = -1
    is_end: bool = False
    sweep_left: int = -1
    sweep_right: int = -1
    counts: np.ndarray | None = None


def _node_inputs(lo_q, hi_q, box_min, box_max):
    lo_q = np.asarray(lo_q, np.float32).reshape(-1, 3)
    hi_q = np.asarray(hi_q, np.float32).reshape(-1, 3)
    prep = _prepare(_quantise_bits(lo_q), _quantise_bits(hi_q))
    box = np.concatenate([np.asarray(box_min, np.float32), np.asarray(box_max, np.float32)]).astype(np.float32)
    return prep, box, lo_q.shape[0]


def choose_split_binned(lo_q: np.ndarray, hi_q: np.ndarray, box_min: np.ndarray,
                        box_max: np.ndarray) -> SplitChoice:
    """The binned chooser (2.5, 2.6) on one node: triangles' quantised bounds (n, 3).

    Bounds are quantised again (a no-op for triangle_bounds output). Same code as the
    builder, N <= 8 is not special-cased here.
    """
    prep, box, n = _node_inputs(lo_q, hi_q, box_min, box_max)
    ids = np.arange(n, dtype=np.int32)
    q = np.empty(N_PLANES, np.float32)
    counts = np.zeros((3, N_PLANES, 2), np.int64)
    ac = np.empty(3, np.float32)
    ap = np.empty(3, np.float32)
    a, qv, c = _choose_binned(prep.lo, prep.hi, ids, n, box, q, counts, ac, ap)
    lc = float(_leaf_cost(n))
    if a < 0:
        return SplitChoice(-1, float("nan"), float(c), lc, n, 0, ac, ap, None, counts=counts)
    lo_a, hi_a = prep.lo[a], prep.hi[a]
    side = (np.where((lo_a < qv) | (hi_a <= qv), _LEFT, 0) | np.where(hi_a > qv, _RIGHT, 0)).astype(np.uint8)
    return SplitChoice(int(a), float(qv), float(c), lc, int(np.sum(side & _LEFT > 0)),
                       int(np.sum(side & _RIGHT > 0)), ac, ap, side, counts=counts)


def choose_split_exact(lo_q: np.ndarray, hi_q: np.ndarray, box_min: np.ndarray,
                       box_max: np.ndarray) -> SplitChoice:
    """The exact-sweep chooser (2.5, 2.7) on one node, lists sorted as at a switch.

    Triangle indices (local index = input order) are 0..n-1.
    """
    prep, box, n = _node_inputs(lo_q, hi_q, box_min, box_max)
    ids = np.arange(n, dtype=np.int32)
    lists = np.empty(6 * max(n, 1), np.int32)
    _sort_events(prep.klo, prep.khi, prep.flo, prep.fhi, ids, n, lists, 0)
    ac = np.empty(3, np.float32)
    ap = np.empty(3, np.float32)
    a, p, f, t, is_end, snl, snr, c = _choose_exact(prep.lo, prep.hi, prep.flo, prep.fhi, prep.okl,
                                                    prep.okh, lists, 0, n, box, ac, ap)
    lc = float(_leaf_cost(n))
    if a < 0:
        return SplitChoice(-1, float("nan"), float(c), lc, n, 0, ac, ap, None)
    side = np.zeros(max(n, 1), np.uint8)
    EV = lists[2 * a * n:2 * (a + 1) * n]
    cl, cr = _exact_classify(prep.lo[a], prep.hi[a], prep.flo[a], prep.fhi[a], EV, n, p, f, t,
                             is_end, snl, snr, side)
    return SplitChoice(int(a), float(p), float(c), lc, int(cl), int(cr), ac, ap, side[:n].copy(),
                       flag=int(f), triangle=int(t), is_end=bool(is_end), sweep_left=int(snl),
                       sweep_right=int(snr))
