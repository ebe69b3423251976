"""The finished tree (docs/kdtree.md, step 2.8): job subtrees spliced into the upper tree.

The result is the depth-first pre-order tree with left child = n + 1, the lists in leaf
order, and the statistics summed over it in that order.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from rchal.spec.records import AXIS_LEAF

from .cost import C_NODE, C_PRIM, half_area64
from .stack import COUNT, DEPTH, INDEX
from .upper import JOB


@njit(cache=True)
def assemble(upper, u_lists, jobs, e_lists, jn_nodes, jn_lists, root):
    """Stitch the upper nodes and the job nodes (node stores, see stack) into one tree.

    Returns axis, split, index (inner: right child, leaf: list start; local to the tree),
    count, box, list, statistics (leaves, empty leaves, max leaf, max depth) and the SAH.
    """
    u_axis, u_split, u_ints, u_box = upper
    e_axis, e_split, e_ints, e_box = jobs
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
        m += jn_nodes[u_ints[u, INDEX]] if u_axis[u] == JOB else 1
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
        if u_axis[u] == JOB:
            j = u_ints[u, INDEX]
            e0 = j_node_off[j]
            l0 = j_list_off[j]
            for k in range(jn_nodes[j]):
                e = e0 + k
                d = i + k
                axis[d] = e_axis[e]
                split[d] = e_split[e]
                count[d] = e_ints[e, COUNT]
                box[d] = e_box[e]
                dep = u_ints[u, DEPTH] + e_ints[e, DEPTH]
                if dep > max_depth:
                    max_depth = dep
                if e_axis[e] == AXIS_LEAF:
                    index[d] = lpos + e_ints[e, INDEX]
                else:
                    index[d] = i + e_ints[e, INDEX]
            nl = jn_lists[j]
            lists[lpos:lpos + nl] = e_lists[l0:l0 + nl]
            lpos += nl
        else:
            axis[i] = u_axis[u]
            split[i] = u_split[u]
            count[i] = u_ints[u, COUNT]
            box[i] = u_box[u]
            if u_ints[u, DEPTH] > max_depth:
                max_depth = u_ints[u, DEPTH]
            if u_axis[u] == AXIS_LEAF:
                n = u_ints[u, COUNT]
                index[i] = lpos
                lists[lpos:lpos + n] = u_lists[u_ints[u, INDEX]:u_ints[u, INDEX] + n]
                lpos += n
            else:
                index[i] = newidx[u_ints[u, INDEX]]
    for i in range(m):                       # statistics in pre-order (as kdtree_sah sums)
        sa = half_area64(box[i])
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
    sa_root = half_area64(root)
    if sa_root > 0:
        sah = sah / sa_root
    stats = np.array([leaves, empty, max_leaf, max_depth], np.int64)
    return axis, split, index, count, box, lists, stats, sah
