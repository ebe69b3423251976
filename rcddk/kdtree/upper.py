"""The upper, binned part of the tree (docs/kdtree.md, steps 2.3 and 2.6).

The root and every node with N > 512 are split with the binned chooser; a non-root child
with 8 < N <= 512 becomes a placeholder node and a job (its triangle ids and box) for the
exact sweep, built later by the jobs module.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from rchal.spec.records import AXIS_LEAF

from .binned import N_PLANES, choose_binned, classify_binned
from .cost import MAX_LEAF, MAX_TDN
from .stack import INDEX, grow, make_room, new_nodes, new_stack, no_progress, open_node, push_children, trim_nodes

JOB = 255             # placeholder axis of an upper-tree node whose subtree is an exact job


@njit(cache=True)
def build_upper(lo, hi, root):
    """The binned nodes in pre-order, from the (3, N) quantised bounds and the root box.

    Node kinds: inner (axis 0-2, split, index = right child), leaf (axis AXIS_LEAF, index =
    start in the upper list) and job placeholder (axis JOB, index = job number). Returns
    (nodes, upper list, job ids, job offsets, job counts, job boxes, guard leaves); a
    job's triangle ids are ascending.
    Triangle-id segments live on a LIFO buffer: a node's children are written above its
    own segment, right child first, so the left child (popped next) is on top. The node
    store and work stack get their room before each node (stack.make_room): the upper tree
    has few nodes, so the per-node reference counting that costs exact_jobs does not matter.
    """
    n_tri = lo.shape[1]
    axis, split, ints, boxes = new_nodes()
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

    bseg = np.empty(max(16, 4 * n_tri), np.int32)
    for k in range(n_tri):
        bseg[k] = k
    tmp_l = np.empty(n_tri + 1, np.int32)
    q = np.empty(N_PLANES, np.float32)
    counts = np.zeros((3, N_PLANES, 2), np.int64)
    axis_cost = np.empty(3, np.float32)
    axis_pos = np.empty(3, np.float32)
    box = np.empty(6, np.float32)

    s_int, s_box = new_stack(n_tri, root)
    sp = 1
    while sp > 0:
        cur = n_nodes
        axis, split, ints, boxes, s_int, s_box = make_room(axis, split, ints, boxes, s_int, s_box, cur, sp)
        sp -= 1
        off, n, depth = open_node(s_int, s_box, sp, split, ints, boxes, cur, 0, box)
        n_nodes += 1
        if depth > 0 and n > MAX_LEAF and n <= MAX_TDN:
            # the exact sweep takes over this subtree (a job, built later)
            job_off = grow(job_off, n_jobs + 1)
            job_n = grow(job_n, n_jobs + 1)
            job_box = grow(job_box, n_jobs + 1)
            job_ids = grow(job_ids, n_job_ids + n)
            job_ids[n_job_ids:n_job_ids + n] = bseg[off:off + n]
            job_off[n_jobs] = n_job_ids
            job_n[n_jobs] = n
            job_box[n_jobs] = box
            axis[cur] = JOB
            ints[cur, INDEX] = n_jobs
            n_jobs += 1
            n_job_ids += n
            continue
        a = -1
        qv = np.float32(0.0)
        if n > MAX_LEAF:
            a, qv, c = choose_binned(lo, hi, bseg[off:off + n], n, box, q, counts, axis_cost, axis_pos)
        nl = 0
        nr = 0
        if a >= 0:
            bseg = grow(bseg, off + 3 * n + 1)
            nl, nr = classify_binned(lo[a], hi[a], bseg, off, n, qv, tmp_l)
            if no_progress(box, a, qv, n, nl, nr):
                a = -1
                guard += 1
        if a < 0:
            u_lists = grow(u_lists, n_list + n)
            u_lists[n_list:n_list + n] = bseg[off:off + n]
            axis[cur] = AXIS_LEAF
            ints[cur, INDEX] = n_list
            n_list += n
            continue
        axis[cur] = a
        split[cur] = qv
        top = off + n
        sp = push_children(s_int, s_box, sp, cur, depth, box, a, qv, top, nr, top + nr, nl)
    return (trim_nodes(axis, split, ints, boxes, n_nodes), u_lists[:n_list].copy(), job_ids[:n_job_ids].copy(),
            job_off[:n_jobs].copy(), job_n[:n_jobs].copy(), job_box[:n_jobs].copy(), guard)
