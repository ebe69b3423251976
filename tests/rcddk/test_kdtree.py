"""rcddk.kdtree: the vendor's SAH kd-tree builder (ALGORITHMS.md section 2).

Invariants are checked on the decoded tree, i.e. with the STORED (f24) split values: every
triangle is listed in every leaf whose box its quantised bounds overlap; every node's box
is the box the decoder derives; the tree is in pre-order with left child = n + 1 and the
absolute offsets; every node's split (or leaf decision) is the one the per-node choosers
give for the node's triangle set and box; the choosers agree with a brute-force Python
evaluation of every candidate with the same cost formula and counting rules.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from rchal.spec.numformats import f24_encode_array, f24_quantize_array
from rchal.spec.records import AXIS_LEAF, KD_NODE
from rcddk.kdtree import (
    C_NODE, C_PRIM, MAX_LEAF, MAX_TDN, KdTree, build_kdtree, choose_split_binned,
    choose_split_exact, decode_kdtree, kdtree_sah, root_box, triangle_bounds, walk_kdtree,
)
from rcddk.kdtree import bounds, cost, jobs
from rcddk.kdtree.upper import JOB, SUB, build_upper

F32 = np.float32
HYP = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- scenes

def random_scene(n, seed=0, size=0.05, extent=10.0, offset=0.0):
    rng = np.random.default_rng(seed)
    c = rng.random((n, 1, 3)) * extent
    v = c + rng.normal(size=(n, 3, 3)) * size
    return (v + offset).astype(np.float32)


def clustered_scene(n, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.random((6, 3)) * 20
    which = rng.integers(0, 6, n)
    c = centres[which] + rng.normal(size=(n, 3)) * 0.3
    v = c[:, None, :] + rng.normal(size=(n, 3, 3)) * 0.02
    return v.astype(np.float32)


def grid_scene(n, seed=0, cells=8):
    """Vertices on an integer grid: many bounds equal to each other and to binned planes."""
    rng = np.random.default_rng(seed)
    return rng.integers(0, cells + 1, (n, 3, 3)).astype(np.float32)


# --------------------------------------------------------------------------- tree checker

def _method(k, n, parent_n):
    """Which chooser decided node k: the root and N > 512 binned, otherwise exact."""
    return "binned" if (k == 0 or n > MAX_TDN) else "exact"


def check_tree(tree, verts, rederive=True):
    """All structural and geometric invariants of a built (or reference) tree."""
    n = len(verts)
    lo, hi, _, _ = triangle_bounds(verts)
    ns, ls, ps = tree.node_start, tree.list_start, tree.prim_start
    walk = list(walk_kdtree(tree.nodes, tree.box_min, tree.box_max, ns))
    m = len(walk)
    assert m == len(tree.nodes)
    pos = ls
    leaf_sets = {}
    for k, (idx, bmin, bmax, a, val, index) in enumerate(walk):
        assert idx == ns + k                                  # pre-order, left = n + 1
        if tree.node_boxes is not None:                       # nodes decode to their boxes
            np.testing.assert_array_equal(bmin, tree.node_boxes[k, 0])
            np.testing.assert_array_equal(bmax, tree.node_boxes[k, 1])
        if a == AXIS_LEAF:
            assert index == pos                               # lists in leaf order
            prims = tree.lists[pos - ls:pos - ls + val].astype(np.int64) - ps
            assert np.all((prims >= 0) & (prims < n))
            assert len(np.unique(prims)) == len(prims)
            leaf_sets[k] = prims
            pos += val
        else:
            assert ns + k + 1 < index < ns + m                # right child absolute
            assert bmin[a] < val < bmax[a]                    # stored split inside the box
    assert pos - ls == len(tree.lists)
    # every triangle in every leaf its quantised box overlaps (open overlap)
    seen = np.zeros(n, bool)
    for k, prims in leaf_sets.items():
        _, bmin, bmax = walk[k][:3]
        ov = np.all((lo < bmax) & (hi > bmin), axis=1)
        member = np.zeros(n, bool)
        member[prims] = True
        missing = np.flatnonzero(ov & ~member)
        assert missing.size == 0, f"leaf {k}: triangles {missing[:5]} overlap but are not listed"
        seen |= member
    assert seen.all(), "a triangle is in no leaf"
    if not rederive:
        return walk
    # node sets = union of the subtree's leaves; every decision re-derived by the choosers
    sets = [None] * m
    parent_n = np.zeros(m, np.int64)
    for k in range(m - 1, -1, -1):
        idx, bmin, bmax, a, val, index = walk[k]
        if a == AXIS_LEAF:
            sets[k] = np.sort(leaf_sets[k])
        else:
            sets[k] = np.union1d(sets[k + 1], sets[index - ns])
    for k in range(m):
        if walk[k][3] != AXIS_LEAF:
            parent_n[k + 1] = len(sets[k])
            parent_n[walk[k][5] - ns] = len(sets[k])
    for k in range(m):
        idx, bmin, bmax, a, val, index = walk[k]
        ids = sets[k]
        cnt = len(ids)
        meth = _method(k, cnt, parent_n[k])
        if a == AXIS_LEAF:
            if cnt <= MAX_LEAF:
                binned_leaf = k == 0 or parent_n[k] > MAX_TDN
                order = leaf_sets[k]
                if binned_leaf:
                    assert np.all(np.diff(order) > 0)         # binned leaves: input order
                continue
            chooser = choose_split_binned if meth == "binned" else choose_split_exact
            ch = chooser(lo[ids], hi[ids], bmin, bmax)
            assert ch.axis == -1, f"leaf {k} with {cnt} triangles, chooser splits {ch}"
            if meth == "exact":                               # lo-sorted order of axis x
                key = np.lexsort((ids, np.where(lo[ids, 0] == hi[ids, 0], 1, 2), lo[ids, 0]))
                np.testing.assert_array_equal(leaf_sets[k], ids[key])
            else:
                assert np.all(np.diff(leaf_sets[k]) > 0)
            continue
        chooser = choose_split_binned if meth == "binned" else choose_split_exact
        ch = chooser(lo[ids], hi[ids], bmin, bmax)
        assert ch.axis == a and F32(ch.position) == F32(val), (k, meth, ch.axis, a, ch.position, val)
        np.testing.assert_array_equal(sets[k + 1], ids[(ch.side & 1) > 0])
        np.testing.assert_array_equal(sets[index - ns], ids[(ch.side & 2) > 0])
    return walk


def check_stats(tree):
    s = tree.stats
    walk = list(walk_kdtree(tree.nodes, tree.box_min, tree.box_max, tree.node_start))
    leaves = [w for w in walk if w[3] == AXIS_LEAF]
    sizes = np.array([w[4] for w in leaves])
    assert s.nodes == len(walk) and s.leaves == len(leaves)
    assert s.empty_leaves == int(np.sum(sizes == 0))
    assert s.list_entries == len(tree.lists) == int(sizes.sum())
    assert s.max_leaf_size == int(sizes.max())
    if np.any(sizes > 0):
        assert s.mean_leaf_size == pytest.approx(sizes.sum() / np.sum(sizes > 0))
    assert s.sah_cost == pytest.approx(kdtree_sah(tree.nodes, tree.box_min, tree.box_max,
                                                  tree.node_start), rel=1e-12)
    # max depth from the walk
    depth = np.zeros(len(walk), np.int64)
    for k, w in enumerate(walk):
        if w[3] != AXIS_LEAF:
            depth[k + 1] = depth[k] + 1
            depth[w[5] - tree.node_start] = depth[k] + 1
    assert s.max_depth == int(depth.max())


# --------------------------------------------------------------------------- brute force

def f32_cost(sa, yzs, yz, ell, nl, nr):
    sal = F32(yzs * ell + yz)
    sar = F32(sa - F32(yzs * ell))
    return F32(C_NODE + F32(F32(sal * F32(C_NODE + C_PRIM * F32(nl)))
                            + F32(sar * F32(C_NODE + C_PRIM * F32(nr)))) / sa)


def axis_terms(bmin, bmax, a):
    ext = (bmax - bmin).astype(F32)
    x, y, z = ext[a], ext[(a + 1) % 3], ext[(a + 2) % 3]
    return F32(F32(x * y) + F32(x * z)) + F32(y * z), F32(y + z), F32(y * z), F32(x * y), F32(x * z)


def axis_order(ext):
    x, y, z = ext
    if x > y and x > z:
        return (0, 1, 2) if y > z else (0, 2, 1)
    if y > z:
        return (1, 0, 2) if x > z else (1, 2, 0)
    return (2, 0, 1) if x > y else (2, 1, 0)


def combine_axes(n, bmin, bmax, per_axis):
    """2.5 with per_axis(a) -> (cost, position) or None; returns (axis, position, cost)."""
    c_leaf = F32(C_NODE + C_PRIM * F32(n))
    best = (-1, None, c_leaf)
    for a in axis_order((bmax - bmin).astype(F32)):
        r = per_axis(a, c_leaf)
        if r is None:
            continue
        c, p = r
        if c < F32(F32(0.8) * c_leaf):
            return a, p, c
        if c < best[2]:
            best = (a, p, c)
    return best


def brute_binned(lo, hi, bmin, bmax, counts=None):
    """Every binned candidate of every evaluated axis; counts[a] = [(N_L, N_R)] * 15."""
    n = len(lo)

    def per_axis(a, c_leaf):
        sa, yzs, yz, xy, xz = axis_terms(bmin, bmax, a)
        if xy == 0 or xz == 0 or yz == 0:
            return None
        step = F32(F32(bmax[a] - bmin[a]) / F32(16))
        planes = np.array([F32(bmin[a] + F32(F32(i) * step)) for i in range(1, 16)], F32)
        q = f24_quantize_array(planes)
        best, best_p = c_leaf, None
        per_plane = []
        for i in range(1, 16):
            p = q[i - 1]
            nl = nr = 0
            for t in range(n):
                lo_t, h = lo[t, a], hi[t, a]
                if h < p or (h == p and lo_t < p):
                    nl += 1
                elif lo_t == h == p:
                    if i <= 8:
                        nl += 1
                    else:
                        nr += 1
                elif lo_t < p < h:
                    nl += 1
                    nr += 1
                else:
                    nr += 1
            per_plane.append((nl, nr))
            if not (bmin[a] < p < bmax[a]):
                continue
            c = f32_cost(sa, yzs, yz, F32(p - bmin[a]), nl, nr)
            if c <= best:
                best, best_p = c, p
        if counts is not None:
            counts[a] = per_plane
        return None if best_p is None else (best, best_p)

    return combine_axes(n, bmin, bmax, per_axis)


def exact_events(lo, hi, a):
    """All 2n events of axis a in the vendor's merge order (2.7), merged literally.

    Start list sorted by (lo, flag_lo), end list by (hi, flag_hi), stable in triangle order;
    next event: the smaller position; at equal positions the end event first if
    flag_start > flag_end, else the end event first if the start event's triangle has the
    larger index, else the start event; past the last start only end events remain.
    """
    n = len(lo)
    flo = [1 if lo[t, a] == hi[t, a] else 2 for t in range(n)]
    fhi = [1 if lo[t, a] == hi[t, a] else 0 for t in range(n)]
    S = sorted(range(n), key=lambda t: (lo[t, a], flo[t], t))
    E = sorted(range(n), key=lambda t: (hi[t, a], fhi[t], t))
    ev, i, j = [], 0, 0
    while j < n:
        if i >= n:
            end = True
        else:
            ts, te = S[i], E[j]
            ps, pe = lo[ts, a], hi[te, a]
            end = pe < ps or (pe == ps and (flo[ts] > fhi[te] or ts > te))
        if end:
            ev.append((float(hi[E[j], a]), "end"))
            j += 1
        else:
            ev.append((float(lo[S[i], a]), "start"))
            i += 1
    return ev


def brute_exact(lo, hi, bmin, bmax):
    n = len(lo)

    def per_axis(a, c_leaf):
        sa, yzs, yz, _, _ = axis_terms(bmin, bmax, a)
        if not sa > 0:
            return None
        ev = exact_events(lo, hi, a)
        best, best_p = c_leaf, None
        for k, (p, _kind) in enumerate(ev):
            p = F32(p)
            if p >= bmax[a]:
                break
            if p > bmin[a]:
                nl = sum(1 for e in ev[:k] if e[1] == "start")
                nr = n - sum(1 for e in ev[:k + 1] if e[1] == "end")
                c = f32_cost(sa, yzs, yz, F32(p - bmin[a]), nl, nr)
                if c <= best:
                    best, best_p = c, p
        return None if best_p is None else (best, best_p)

    return combine_axes(n, bmin, bmax, per_axis)


# --------------------------------------------------------------------------- median reference

def median_tree(verts):
    """A simple reference: split at the median centroid of the longest axis (stored plane)."""
    lo, hi, smin, smax = triangle_bounds(verts)
    bmin0, bmax0 = root_box(smin, smax)
    axis, number, index, lists = [], [], [], []

    def rec(ids, bmin, bmax):
        k = len(axis)
        axis.append(AXIS_LEAF)
        number.append(0)
        index.append(0)
        a = int(np.argmax(bmax - bmin))
        if len(ids) > MAX_LEAF:
            p = f24_quantize_array(np.array([np.median((lo[ids, a] + hi[ids, a]) / 2)], F32))[0]
            left = ids[(lo[ids, a] < p) | (hi[ids, a] <= p)]
            right = ids[hi[ids, a] > p]
            if bmin[a] < p < bmax[a] and len(left) < len(ids) and len(right) < len(ids):
                axis[k] = a
                number[k] = int(f24_encode_array(np.array([p], F32))[0])
                lmax, rmin = bmax.copy(), bmin.copy()
                lmax[a] = p
                rmin[a] = p
                rec(left, bmin, lmax)
                index[k] = len(axis)
                rec(right, rmin, bmax)
                return
        number[k] = len(ids)
        index[k] = len(lists)
        lists.extend(ids.tolist())

    rec(np.arange(len(verts)), bmin0, bmax0)
    nodes = KD_NODE.pack(len(axis), number=np.array(number, np.uint32),
                         index=np.array(index, np.uint32), axis=np.array(axis, np.uint32))
    return KdTree(nodes=nodes, lists=np.array(lists, np.uint32), box_min=bmin0, box_max=bmax0,
                  stats=None, node_boxes=None)


# --------------------------------------------------------------------------- unit tests

def test_constants_are_the_vendors_float32_values():
    assert C_NODE == F32(1.7072) and C_NODE.dtype == F32
    assert C_PRIM == F32(F32(3.4623) + F32(0.0068)) and C_PRIM.dtype == F32
    assert (MAX_LEAF, MAX_TDN) == (8, 512)


def test_f24_quantisation_kernel_matches_numformats():
    rng = np.random.default_rng(5)
    bits = rng.integers(0, 2**32, 20000, dtype=np.uint64).astype(np.uint32)
    x = bits.view(F32)
    x = x[np.isfinite(x)]
    special = np.array([0.0, -0.0, 1.0, -1.0, 2.0**-62, -(2.0**-62), 2.0**-63, 2.0**65,
                        -(2.0**65), 2.0**64 * 1.99, 1e-45, 0.1, 1e5 + 0.3], F32)
    x = np.concatenate([x, special])
    np.testing.assert_array_equal(bounds.f24q_array(x).view(np.uint32),
                                  f24_quantize_array(x).view(np.uint32))


def test_triangle_bounds_2_1_and_root_box_2_2():
    v = np.array([[[1.00001, -3.00001, 5.0], [2.5, -1.0, 5.0], [0.7, 2.0, 5.0]],
                  [[-0.0, 0.0, 5.0], [-0.0, 1.0, 5.0], [-0.0, 0.0, 5.0]]], F32)
    lo, hi, smin, smax = triangle_bounds(v)
    raw_lo, raw_hi = v.min(axis=1), v.max(axis=1)
    np.testing.assert_array_equal(smin, raw_lo.min(axis=0))     # unquantised scene box
    np.testing.assert_array_equal(smax, raw_hi.max(axis=0))
    exp = (raw_lo.view(np.uint32) & np.uint32(0xFFFFFF80)).view(F32)
    np.testing.assert_array_equal(lo, exp)
    assert lo[0, 0] < F32(0.7) and lo[0, 1] > F32(-3.00001)      # toward zero
    assert lo[1, 0].view(np.uint32) == 0                          # -0.0 normalised
    np.testing.assert_array_equal(f24_quantize_array(lo), lo)
    bmin, bmax = root_box(smin, smax)
    ext = (smax - smin).astype(F32)
    assert ext[2] == 0
    np.testing.assert_array_equal(bmin[:2], smin[:2] - ext[:2] * F32(1e-4))
    np.testing.assert_array_equal(bmax[:2], smax[:2] + ext[:2] * F32(1e-4))
    assert bmin[2] == smin[2] - F32(1e-4) and bmax[2] == smax[2] + F32(1e-4)
    assert bmin.dtype == F32 and bmax.dtype == F32


def test_axis_order_2_5():
    cases = {(3, 2, 1): (0, 1, 2), (3, 1, 2): (0, 2, 1), (3, 1, 1): (0, 2, 1),
             (2, 3, 1): (1, 0, 2), (1, 3, 2): (1, 2, 0), (1, 3, 1): (1, 2, 0),
             (2, 1, 3): (2, 0, 1), (1, 2, 3): (2, 1, 0), (1, 1, 1): (2, 1, 0),
             (3, 3, 1): (1, 0, 2), (1, 3, 3): (2, 1, 0)}
    for ext, order in cases.items():
        assert cost.axis_order(*map(F32, ext)) == order == axis_order(ext)


def test_input_validation_and_empty():
    with pytest.raises(ValueError):
        build_kdtree(np.zeros((4, 3), F32))
    with pytest.raises(ValueError):
        build_kdtree(np.full((2, 3, 3), np.nan, F32))
    t = build_kdtree(np.zeros((0, 3, 3), F32), node_start=8, list_start=16)
    f = KD_NODE.unpack(t.nodes)
    assert t.nodes.shape == (1, 2) and t.nodes.dtype == np.uint32
    assert (f["axis"][0], f["number"][0], f["index"][0]) == (AXIS_LEAF, 0, 16)
    assert t.lists.shape == (0,) and t.lists.dtype == np.uint32
    assert decode_kdtree(t.nodes, t.lists, t.box_min, t.box_max, 8, 16)[0][2].size == 0
    assert t.stats.leaves == 1 and t.stats.empty_leaves == 1 and t.stats.mean_leaf_size == 0.0
    np.testing.assert_array_equal(t.box_min, -F32(1e-4) * np.ones(3, F32))
    t64 = build_kdtree(random_scene(50).astype(np.float64))         # float64 -> float32 first
    np.testing.assert_array_equal(t64.nodes, build_kdtree(random_scene(50)).nodes)


def test_small_inputs_are_single_leaves():
    for n in range(1, MAX_LEAF + 1):
        t = build_kdtree(random_scene(n, seed=n))
        assert t.stats.nodes == 1 and t.stats.leaves == 1
        np.testing.assert_array_equal(t.lists, np.arange(n))          # input order


# --------------------------------------------------------------------------- choosers vs brute force

def bounds_strategy(max_n=24):
    coord = st.integers(0, 16)

    @st.composite
    def strat(draw):
        n = draw(st.integers(1, max_n))
        lo = np.zeros((n, 3), F32)
        hi = np.zeros((n, 3), F32)
        scale = draw(st.sampled_from([1.0, 0.37, 1e-3, 1e5 / 16]))
        off = draw(st.sampled_from([0.0, -5.0, 1e5]))
        for t in range(n):
            for a in range(3):
                x, y = draw(coord), draw(coord)
                if draw(st.booleans()):
                    y = x                                                  # planar
                lo[t, a], hi[t, a] = min(x, y) * scale + off, max(x, y) * scale + off
        lo, hi = bounds.quantise_bits(lo), bounds.quantise_bits(hi)
        # node box: the padded scene box or a sub-box cutting through the triangles
        box_kind = draw(st.integers(0, 2))
        if box_kind == 0:
            bmin, bmax = root_box(lo.min(axis=0), hi.max(axis=0))
        elif box_kind == 1:
            bmin = np.full(3, off, F32)
            bmax = np.full(3, 16 * scale + off, F32)
        else:
            b = [sorted((draw(coord), draw(coord))) for _ in range(3)]
            bmin = np.array([c[0] * scale + off for c in b], F32)
            bmax = np.array([(c[1] + 1) * scale + off for c in b], F32)
        return lo, hi, bmin.astype(F32), bmax.astype(F32)

    return strat()


@HYP
@given(bounds_strategy())
def test_binned_chooser_matches_brute_force(case):
    lo, hi, bmin, bmax = case
    ch = choose_split_binned(lo, hi, bmin, bmax)
    counts = {}
    a, p, c = brute_binned(lo, hi, bmin, bmax, counts)
    for ax, per_plane in counts.items():
        assert [tuple(x) for x in ch.counts[ax]] == per_plane, ax
    assert ch.axis == a
    if a >= 0:
        assert F32(ch.position) == p and F32(ch.cost) == c
        assert f24_quantize_array(np.array([ch.position], F32))[0] == F32(ch.position)
        check_side_geometry(lo[:, a], hi[:, a], F32(ch.position), ch.side)


@HYP
@given(bounds_strategy())
def test_exact_chooser_matches_brute_force(case):
    lo, hi, bmin, bmax = case
    ch = choose_split_exact(lo, hi, bmin, bmax)
    a, p, c = brute_exact(lo, hi, bmin, bmax)
    assert ch.axis == a
    if a >= 0:
        assert F32(ch.position) == p and F32(ch.cost) == c
        assert (ch.n_left, ch.n_right) == (ch.sweep_left, ch.sweep_right)  # counts consistent
        check_side_geometry(lo[:, a], hi[:, a], F32(ch.position), ch.side)


def check_side_geometry(lo, hi, p, side):
    """Against the stored plane: extends left -> listed left, extends right -> listed right."""
    assert np.all(side > 0)
    assert np.all(side[lo < p] & 1)
    assert np.all(side[hi > p] & 2)


def test_exact_sweep_planar_ties_follow_the_vendor_rules():
    # 12 planar triangles on x = 4 and a spread of others: planar ones split by index.
    n = 40
    rng = np.random.default_rng(3)
    lo = rng.integers(0, 8, (n, 3)).astype(F32)
    hi = lo + rng.integers(1, 3, (n, 3)).astype(F32)
    lo[:12, 0] = hi[:12, 0] = 4.0
    bmin, bmax = np.zeros(3, F32), np.full(3, 10, F32)
    ch = choose_split_exact(lo, hi, bmin, bmax)
    a, p, c = brute_exact(lo, hi, bmin, bmax)
    assert (ch.axis, ch.position, ch.cost) == (a, p, c)
    assert (ch.n_left, ch.n_right) == (ch.sweep_left, ch.sweep_right)


def test_binned_planar_counting_rule_planes_1_to_8_left():
    # Box [0, 16]: plane i is x = i. Flat triangles on planes 8 and 9 plus ones spanning
    # the box: the counts put planar triangles left on planes 1-8, right on planes 9-15.
    n = 20
    lo = np.zeros((n, 3), F32)
    hi = np.ones((n, 3), F32) * 16
    lo[:5, 0] = hi[:5, 0] = 8.0
    lo[5:12, 0] = hi[5:12, 0] = 9.0
    bmin, bmax = np.zeros(3, F32), np.full(3, 16, F32)
    ch = choose_split_binned(lo, hi, bmin, bmax)
    cx = ch.counts[0]
    assert tuple(cx[6]) == (8, 20)       # plane 7: 8 spanning + nothing left of it
    assert tuple(cx[7]) == (13, 15)      # plane 8: 5 planar on it count left
    assert tuple(cx[8]) == (13, 15)      # plane 9: 7 planar on it count right
    assert tuple(cx[9]) == (20, 8)
    counts = {}
    a, p, c = brute_binned(lo, hi, bmin, bmax, counts)
    assert counts[0] == [tuple(x) for x in cx]
    assert ch.axis == a and (a < 0 or F32(ch.position) == p)
    if a >= 0:    # classification: planar on the chosen plane always goes left (2.6)
        on = (lo[:, a] == hi[:, a]) & (lo[:, a] == F32(ch.position))
        assert np.all(ch.side[on] == 1)


def test_exact_start_ties_keep_triangles_on_both_sides():
    # A long thin box: at x = 2^-10, 250 triangles end and 250 start. The SAH of successive
    # start events there differs by less than half a float32 ULP, so the sweep's tie rule
    # ("later event wins") picks a later start event than the first. The vendor's rule 4
    # would list the earlier-index triangles that start there on the left only although
    # they extend to x = 1000; they must be (and are counted by the sweep) on both sides.
    n = 500
    p = F32(2.0 ** -10)
    lo = np.zeros((n, 3), F32)
    hi = np.zeros((n, 3), F32)
    hi[:, 1:] = F32(0.0078125)
    hi[:250, 0] = p
    lo[250:, 0] = p
    hi[250:, 0] = 1000.0
    bmin, bmax = np.zeros(3, F32), np.array([1000, 0.0078125, 0.0078125], F32)
    ch = choose_split_exact(lo, hi, bmin, bmax)
    assert ch.axis == 0 and F32(ch.position) == p
    assert not ch.is_end and ch.triangle > 250           # a tie moved the choice on
    a, bp, c = brute_exact(lo, hi, bmin, bmax)
    assert (ch.axis, F32(ch.position), F32(ch.cost)) == (a, bp, c)
    check_side_geometry(lo[:, 0], hi[:, 0], p, ch.side)
    assert (ch.n_left, ch.n_right) == (ch.sweep_left, ch.sweep_right)
    assert np.all(ch.side[250:ch.triangle] == 3) and np.all(ch.side[ch.triangle:] == 2)


# --------------------------------------------------------------------------- the stored split (issue)

def test_binned_split_is_classified_at_the_stored_plane():
    # Box [0, 1.1]: the binned planes are not f24 values; a triangle starting exactly at the
    # stored plane goes right only, one ending there left only, and every triangle that
    # extends across the stored value is on both sides.
    bmin, bmax = np.zeros(3, F32), np.array([1.1, 1, 1], F32)
    p8 = F32(F32(0) + F32(8) * F32(F32(1.1) / F32(16)))
    q8 = f24_quantize_array(np.array([p8], F32))[0]
    assert q8 != p8
    n = 40
    lo = np.zeros((n, 3), F32)
    hi = np.ones((n, 3), F32)
    lo[:20, 0], hi[:20, 0] = 0.0, q8           # end at the stored plane
    lo[20:, 0], hi[20:, 0] = q8, 1.1           # start at the stored plane
    ch = choose_split_binned(lo, hi, bmin, bmax)
    assert ch.axis == 0 and F32(ch.position) == q8
    assert np.all(ch.side[:20] == 1) and np.all(ch.side[20:] == 2)
    check_side_geometry(lo[:, 0], hi[:, 0], q8, ch.side)


@pytest.mark.parametrize("scale", [1e-20, 3e-19, 1e20])
def test_flushed_or_saturated_f24_planes_lose_no_triangle(scale):
    # Outside the f24 range the stored plane (0 or the saturated value) differs from the float
    # plane far more than a ULP; a float-plane classification would lose triangles here.
    v = (random_scene(1500, seed=11, size=0.05, extent=10.0, offset=-5.0) * F32(scale)).astype(F32)
    t = build_kdtree(v)
    check_tree(t, v, rederive=False)
    assert t.stats.guard_leaves == 0


# --------------------------------------------------------------------------- whole trees

@pytest.mark.parametrize("make", [
    lambda: random_scene(3000, seed=1),
    lambda: clustered_scene(3000, seed=2),
    lambda: grid_scene(2000, seed=3),
])
def test_tree_invariants_and_decisions(make):
    v = make()
    t = build_kdtree(v)
    check_tree(t, v)
    check_stats(t)
    assert t.stats.guard_leaves == 0


@HYP
@given(st.integers(9, 80), st.integers(0, 10**6), st.sampled_from(["grid", "random", "flat"]))
def test_small_trees_property(n, seed, kind):
    if kind == "grid":
        v = grid_scene(n, seed, cells=4)
    elif kind == "random":
        v = random_scene(n, seed, size=0.5, extent=3.0)
    else:
        v = random_scene(n, seed, size=0.5, extent=3.0)
        v[:, :, np.random.default_rng(seed).integers(0, 3)] = 1.0
    t = build_kdtree(v)
    check_tree(t, v)
    check_stats(t)


def degenerate_scenes():
    rng = np.random.default_rng(9)
    one = random_scene(1, seed=4)
    flat = random_scene(2000, seed=5, size=0.2)
    flat[:, :, 2] = 0.0
    flat_far = flat.copy()
    flat_far[:, :, 2] = 5000.0                 # the 1e-4 absolute pad is lost in float32
    needles = random_scene(1500, seed=6, size=0.0)
    needles[:, 1, 0] += 2.0
    needles[:, 2, 0] += 1.0
    mixed = np.concatenate([random_scene(700, seed=7, size=0.01), random_scene(20, seed=8, size=5)])
    return {
        "identical_20": np.repeat(one, 20, axis=0),
        "identical_1000": np.repeat(one, 1000, axis=0),
        "points": np.repeat(rng.random((600, 1, 3)).astype(F32), 3, axis=1),
        "flat": flat,
        "flat_far": flat_far,
        "needles": needles.astype(F32),
        "offset_1e5": random_scene(3000, seed=10, offset=1e5),
        "offset_1e5_tiny": random_scene(2000, seed=12, size=0.001, extent=2.0, offset=1e5),
        "scale_1e-4": (random_scene(2000, seed=13) * F32(1e-5)).astype(F32),
        "mixed_sizes": mixed,
    }


@pytest.mark.parametrize("name", list(degenerate_scenes()))
def test_degenerate_inputs_terminate_with_valid_trees(name):
    v = degenerate_scenes()[name]
    t = build_kdtree(v)
    check_tree(t, v, rederive=len(v) <= 2000)
    check_stats(t)
    assert t.stats.guard_leaves == 0
    if name == "identical_1000":
        assert t.stats.nodes == 1                  # no plane separates identical triangles


def test_absolute_offsets():
    v = random_scene(2500, seed=21)
    base = build_kdtree(v)
    t = build_kdtree(v, node_start=40, list_start=16, prim_start=7)
    fb, ft = KD_NODE.unpack(base.nodes), KD_NODE.unpack(t.nodes)
    np.testing.assert_array_equal(fb["axis"], ft["axis"])
    np.testing.assert_array_equal(fb["number"], ft["number"])
    leaf = fb["axis"] == AXIS_LEAF
    np.testing.assert_array_equal(ft["index"][leaf], fb["index"][leaf] + 16)
    np.testing.assert_array_equal(ft["index"][~leaf], fb["index"][~leaf] + 40)
    np.testing.assert_array_equal(t.lists, base.lists + 7)
    check_tree(t, v, rederive=False)
    lb = decode_kdtree(base.nodes, base.lists, base.box_min, base.box_max)
    lt = decode_kdtree(t.nodes, t.lists, t.box_min, t.box_max, node_start=40, list_start=16)
    assert len(lb) == len(lt)
    for (b0, b1, pb), (t0, t1, pt) in zip(lb, lt):
        np.testing.assert_array_equal(b0, t0)
        np.testing.assert_array_equal(b1, t1)
        np.testing.assert_array_equal(pt, pb + 7)


def test_offsets_past_their_fields_are_errors_not_wrapped():
    """A start that puts an index past its field (24-bit node and list indices, 32-bit
    primitives) is refused with the value, never stored modulo the field's width."""
    v = random_scene(300, seed=22)
    n = len(v)
    with pytest.raises(ValueError, match=f"list entry {n - 1 + 2 ** 32 - n + 1}"):
        build_kdtree(v, prim_start=2 ** 32 - n + 1)
    ok = build_kdtree(v, prim_start=2 ** 32 - n)
    assert int(ok.lists.max()) == 2 ** 32 - 1
    with pytest.raises(ValueError, match="index"):
        build_kdtree(v, node_start=2 ** 24)
    with pytest.raises(ValueError, match="index"):
        build_kdtree(v, list_start=2 ** 24)


def test_decoder_rejects_malformed_trees():
    t = build_kdtree(random_scene(200, seed=3))
    bad = t.nodes.copy()
    f = KD_NODE.unpack(bad)
    inner = int(np.flatnonzero(f["axis"] != AXIS_LEAF)[0])
    bad[inner] = KD_NODE.pack(1, number=f["number"][inner:inner + 1], index=np.array([inner + 1], np.uint32),
                              axis=f["axis"][inner:inner + 1])[0]
    with pytest.raises(ValueError):
        decode_kdtree(bad, t.lists, t.box_min, t.box_max)


@pytest.mark.parametrize("make", [lambda: random_scene(4000, seed=31),
                                  lambda: clustered_scene(4000, seed=32)])
def test_sah_beats_a_median_split_tree(make):
    v = make()
    t = build_kdtree(v)
    ref = median_tree(v)
    check_tree(ref, v, rederive=False)           # the reference is a valid tree too
    ref_cost = kdtree_sah(ref.nodes, ref.box_min, ref.box_max)
    assert t.stats.sah_cost < ref_cost, (t.stats.sah_cost, ref_cost)


def test_build_is_deterministic():
    v = clustered_scene(5000, seed=41)
    a, b = build_kdtree(v), build_kdtree(v)
    np.testing.assert_array_equal(a.nodes, b.nodes)
    np.testing.assert_array_equal(a.lists, b.lists)


@pytest.mark.parametrize("threads", [2, 3, 4, 7])
def test_result_does_not_depend_on_the_thread_count(monkeypatch, threads):
    # With more threads than one the upper tree stops at depth 1, 2 or 3 and its binned
    # subtrees there are built apart and spliced in (jobs.build_parts): the scene has such
    # subtrees at every one of those depths, and at depth 3 an exact job of its own too.
    v = clustered_scene(6000, seed=51)
    lo, hi, smin, smax = bounds.bounds_kernel(bounds.check_vertices(v))
    root = np.concatenate(bounds.root_box(smin, smax)).astype(F32)
    depth = (threads - 1).bit_length()
    top_axis = build_upper(lo, hi, np.arange(len(v), dtype=np.int32), root, 0, depth)[0][0]
    assert (top_axis == SUB).sum() >= 2 and (depth < 3 or JOB in top_axis)
    monkeypatch.setattr(jobs, "THREADS", 1)
    one = build_kdtree(v)
    monkeypatch.setattr(jobs, "THREADS", threads)
    many = build_kdtree(v)
    np.testing.assert_array_equal(one.nodes, many.nodes)
    np.testing.assert_array_equal(one.lists, many.lists)
    np.testing.assert_array_equal(one.node_boxes, many.node_boxes)
    assert one.stats == many.stats


def test_binned_counts_of_a_large_node_match_the_literal_rules():
    # The histogram counting (plane estimate + exact fix-up) against the 2.6 rules, vectorised.
    n = 20000
    rng = np.random.default_rng(61)
    lo = bounds.quantise_bits(rng.integers(0, 17, (n, 3)).astype(F32))
    hi = bounds.quantise_bits(lo + rng.integers(0, 3, (n, 3)).astype(F32))
    bmin, bmax = np.zeros(3, F32), np.full(3, 16, F32)
    ch = choose_split_binned(lo, hi, bmin, bmax)
    for a in range(3):
        if np.isnan(ch.axis_cost[a]) and not np.any(ch.counts[a]):
            continue
        q = np.arange(1, 16, dtype=F32)
        lo_q, h = lo[:, a][:, None], hi[:, a][:, None]
        left = (h < q) | ((h == q) & (lo_q < q)) | ((lo_q == h) & (lo_q == q) & (np.arange(1, 16) <= 8))
        right = ((lo_q == h) & (lo_q == q) & (np.arange(1, 16) > 8)) | ((lo_q < q) & (q < h)) | \
            ((lo_q >= q) & ~((lo_q == h) & (lo_q == q)))
        both = (lo_q < q) & (q < h)
        np.testing.assert_array_equal(ch.counts[a][:, 0], (left | both).sum(axis=0))
        np.testing.assert_array_equal(ch.counts[a][:, 1], right.sum(axis=0))
