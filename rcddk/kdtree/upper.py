"""The upper, binned part of the tree (docs/kdtree.md, steps 2.3 and 2.6).

The root and every node with N > 512 are split with the binned chooser; a non-root child
with 8 < N <= 512 becomes a placeholder node and a job (its triangle ids and box) for the
exact sweep, built later by the jobs module. So that the binned nodes below the root's
first levels run on the job threads too, the builder can start from a given node (its
triangle ids, box and depth) and stop at a given depth, where a node with N > 512 becomes
the placeholder of a binned subtree built apart; splice_subtrees puts those subtrees in.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from rchal.spec.records import AXIS_LEAF

from .binned import N_PLANES, choose_binned, classify_binned
from .cost import MAX_LEAF, MAX_TDN
from .stack import INDEX, grow, make_room, new_nodes, new_stack, no_progress, open_node, push_children, trim_nodes

JOB = 255             # placeholder axis of an upper-tree node whose subtree is an exact job
SUB = 254             # placeholder axis of a node whose binned subtree is built apart (sub_depth)


@njit(cache=True, nogil=True)
def build_upper(lo, hi, ids, root, depth0, sub_depth):
    """The binned nodes in pre-order of the subtree of the triangles ids (ascending) with box
    root at depth depth0 (the whole tree: all triangle ids, the root box, 0), from the (3, N)
    quantised bounds.

    Node kinds: inner (axis 0-2, split, index = right child), leaf (axis AXIS_LEAF, index =
    start in the upper list), job placeholder (axis JOB, index = job number) and, at depth
    sub_depth (-1: none), the placeholder of a binned subtree with N > 512 (axis SUB,
    index = its number among the jobs, whose arrays hold its ids and box). Returns
    (nodes, upper list, job ids, job offsets, job counts, job boxes, guard leaves); a
    job's triangle ids are ascending.
    Triangle-id segments live on a LIFO buffer: a node's children are written above its
    own segment, right child first, so the left child (popped next) is on top. The node
    store and work stack get their room before each node (stack.make_room): the upper tree
    has few nodes, so the per-node reference counting that costs exact_jobs does not matter.
    """
    n_tri = ids.shape[0]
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
    bseg[:n_tri] = ids
    tmp_l = np.empty(n_tri + 1, np.int32)
    q = np.empty(N_PLANES, np.float32)
    counts = np.zeros((3, N_PLANES, 2), np.int64)
    axis_cost = np.empty(3, np.float32)
    axis_pos = np.empty(3, np.float32)
    box = np.empty(6, np.float32)

    s_int, s_box = new_stack(n_tri, root)
    s_int[0, 3] = depth0
    sp = 1
    while sp > 0:
        cur = n_nodes
        axis, split, ints, boxes, s_int, s_box = make_room(axis, split, ints, boxes, s_int, s_box, cur, sp)
        sp -= 1
        off, n, depth = open_node(s_int, s_box, sp, split, ints, boxes, cur, 0, box)
        n_nodes += 1
        if depth > 0 and n > MAX_LEAF and (n <= MAX_TDN or depth == sub_depth):
            # the exact sweep takes over this subtree (a job), or it is built apart (SUB)
            job_off = grow(job_off, n_jobs + 1)
            job_n = grow(job_n, n_jobs + 1)
            job_box = grow(job_box, n_jobs + 1)
            job_ids = grow(job_ids, n_job_ids + n)
            job_ids[n_job_ids:n_job_ids + n] = bseg[off:off + n]
            job_off[n_jobs] = n_job_ids
            job_n[n_jobs] = n
            job_box[n_jobs] = box
            axis[cur] = JOB if n <= MAX_TDN else SUB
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


def splice_subtrees(top: tuple, top_lists: np.ndarray, top_jobs: int,
                    subs: list[tuple]) -> tuple[tuple, np.ndarray, np.ndarray]:
    """The whole upper tree from build_upper's tree with its SUB placeholders and the subtrees.

    top, top_lists: build_upper's nodes and list, with top_jobs job entries (its JOB and
    SUB placeholders); subs: (nodes, list, number of jobs) of build_upper for each SUB
    placeholder, in pre-order. Returns the nodes and list of the whole upper tree in
    pre-order and the number of the first job of each of top's job entries: the jobs are
    numbered in the whole tree's pre-order (assemble.splice walks them in that order), a
    JOB entry being one job and a SUB entry its subtree's jobs in their own order. Numpy
    over the few binned nodes.
    """
    axis, split, ints, box = top
    at = np.flatnonzero(axis == SUB)
    size = np.ones(len(axis), np.int64)
    size[at] = [len(s[0][0]) for s in subs]
    new = np.cumsum(size) - size                     # final index of every top node
    jobs = np.ones(top_jobs, np.int64)
    jobs[ints[at, INDEX]] = [s[2] for s in subs]
    first = np.cumsum(jobs) - jobs                   # first final job of every job entry
    t_ints = ints.copy()
    inner = axis < AXIS_LEAF
    t_ints[inner, INDEX] = new[ints[inner, INDEX]]
    job = axis == JOB
    t_ints[job, INDEX] = first[ints[job, INDEX]]
    pieces = []
    lists = [top_lists]
    prev = 0
    list_off = len(top_lists)
    for p, (s_nodes, s_lists, _) in zip(at, subs):
        pieces.append((axis[prev:p], split[prev:p], t_ints[prev:p], box[prev:p]))
        s_axis = s_nodes[0]
        s_ints = s_nodes[2].copy()
        s_ints[s_axis < AXIS_LEAF, INDEX] += new[p]
        s_ints[s_axis == AXIS_LEAF, INDEX] += list_off
        s_ints[s_axis == JOB, INDEX] += first[ints[p, INDEX]]
        pieces.append((s_axis, s_nodes[1], s_ints, s_nodes[3]))
        lists.append(s_lists)
        list_off += len(s_lists)
        prev = p + 1
    pieces.append((axis[prev:], split[prev:], t_ints[prev:], box[prev:]))
    nodes = tuple(np.concatenate([pc[k] for pc in pieces]) for k in range(4))
    return nodes, np.concatenate(lists), first
