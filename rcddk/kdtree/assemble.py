"""The finished tree (docs/kdtree.md, step 2.8): job subtrees spliced into the upper tree.

The result is the depth-first pre-order tree with left child = n + 1, the lists in leaf
order, and the statistics summed over it in that order.

The job subtrees come in parts (one per range of jobs a thread built, in job order); each
part is spliced straight from the thread's arrays (``splice``, once per part), so the parts
are not first concatenated: that copy of every node was a tenth of a 64k build on two
threads, mostly cache misses on the other core's data and page faults on the fresh array.
The nodes come out as their KD_NODE fields in final form (the split's f24 word or a leaf's
count, the absolute index), so that packing them needs no temporaries either.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from rchal.spec.numformats import f24_encode_array
from rchal.spec.records import AXIS_LEAF

from .cost import C_NODE, C_PRIM, half_area64
from .stack import COUNT, DEPTH, INDEX
from .upper import JOB

S_UPPER, S_LIST, S_LEAVES, S_EMPTY, S_MAX_LEAF, S_MAX_DEPTH = range(6)
"""The splice's state between parts: next upper node, next list entry, then the statistics
(leaves, empty leaves, largest leaf, deepest node)."""
STATE_SIZE = 6


@njit(cache=True)
def plan(u_axis, u_ints, n_u_lists, jn_nodes, jn_lists):
    """Where everything goes: (final index of every upper node, first node and first list
    entry of every job in the concatenated job stores, nodes, list entries)."""
    n_up = u_axis.shape[0]
    n_jobs = jn_nodes.shape[0]
    j_node_off = np.zeros(n_jobs + 1, np.int64)
    j_list_off = np.zeros(n_jobs + 1, np.int64)
    for j in range(n_jobs):
        j_node_off[j + 1] = j_node_off[j] + jn_nodes[j]
        j_list_off[j + 1] = j_list_off[j] + jn_lists[j]
    newidx = np.empty(n_up, np.int64)
    m = 0
    for u in range(n_up):
        newidx[u] = m
        m += jn_nodes[u_ints[u, INDEX]] if u_axis[u] == JOB else 1
    return newidx, j_node_off, j_list_off, m, n_u_lists + j_list_off[n_jobs]


@njit(cache=True)
def splice(upper, u_lists, u_words, part, p_lists, p_words, j0, j1, newidx, j_node_off,
           j_list_off, node_start, list_start, number, index, axis, box, lists, state):
    """Write the upper nodes from ``state[S_UPPER]`` on up to the first job at or past
    ``j1`` (all of them when ``j1`` is the number of jobs), with the nodes of jobs j0..j1-1
    from ``part`` (that part's node store, lists ``p_lists`` and split words ``p_words``).

    ``u_words``: the upper nodes' split words; ``node_start``, ``list_start``: the absolute
    index of the tree's first node and list entry. Fills number, index, axis, box (per final
    node) and lists; carries its place and the statistics in ``state``.
    """
    u_axis, _, u_ints, u_box = upper
    e_axis, _, e_ints, e_box = part
    n_up = u_axis.shape[0]
    n_jobs = j_node_off.shape[0] - 1
    e_base = j_node_off[j0]
    l_base = j_list_off[j0]
    lpos = state[S_LIST]
    leaves, empty, max_leaf, max_depth = state[S_LEAVES], state[S_EMPTY], state[S_MAX_LEAF], \
        state[S_MAX_DEPTH]
    u = state[S_UPPER]
    while u < n_up:
        i = newidx[u]
        if u_axis[u] == JOB:
            j = u_ints[u, INDEX]
            if j >= j1 and j1 < n_jobs:
                break
            e0 = j_node_off[j] - e_base
            for k in range(j_node_off[j + 1] - j_node_off[j]):
                e = e0 + k
                d = i + k
                a = e_axis[e]
                axis[d] = a
                for c in range(6):
                    box[d, c] = e_box[e, c]
                max_depth = max(max_depth, u_ints[u, DEPTH] + e_ints[e, DEPTH])
                if a == AXIS_LEAF:
                    n = e_ints[e, COUNT]
                    number[d] = n
                    index[d] = list_start + lpos + e_ints[e, INDEX]
                    leaves += 1
                    empty += n == 0
                    max_leaf = max(max_leaf, n)
                else:
                    number[d] = p_words[e]
                    index[d] = node_start + i + e_ints[e, INDEX]
            l0 = j_list_off[j] - l_base
            nl = j_list_off[j + 1] - j_list_off[j]
            lists[lpos:lpos + nl] = p_lists[l0:l0 + nl]
            lpos += nl
        else:
            a = u_axis[u]
            axis[i] = a
            for c in range(6):
                box[i, c] = u_box[u, c]
            max_depth = max(max_depth, u_ints[u, DEPTH])
            if a == AXIS_LEAF:
                n = u_ints[u, COUNT]
                number[i] = n
                index[i] = list_start + lpos
                leaves += 1
                empty += n == 0
                max_leaf = max(max_leaf, n)
                lists[lpos:lpos + n] = u_lists[u_ints[u, INDEX]:u_ints[u, INDEX] + n]
                lpos += n
            else:
                number[i] = u_words[u]
                index[i] = node_start + newidx[u_ints[u, INDEX]]
        u += 1
    state[S_UPPER] = u
    state[S_LIST] = lpos
    state[S_LEAVES], state[S_EMPTY], state[S_MAX_LEAF], state[S_MAX_DEPTH] = leaves, empty, \
        max_leaf, max_depth


@njit(cache=True)
def tree_sah(axis, number, box, root):
    """The SAH of the finished tree (docs/kdtree.md), summed in pre-order as kdtree_sah
    sums it: sum over nodes of (C_NODE, + C_PRIM x count for a leaf) x half area, over the
    root's half area."""
    sah = 0.0
    for i in range(axis.shape[0]):
        sa = half_area64(box, i)
        if axis[i] == AXIS_LEAF:
            sah += (np.float64(C_NODE) + np.float64(C_PRIM) * np.float64(number[i])) * sa
        else:
            sah += np.float64(C_NODE) * sa
    sa_root = half_area64(root.reshape(1, 6), 0)
    if sa_root > 0:
        sah = sah / sa_root
    return sah


def assemble(upper: tuple, u_lists: np.ndarray, parts: list[tuple], ranges: list[tuple[int, int]],
              node_start: int, list_start: int) -> tuple:
    """The upper tree (build_upper's nodes and list) and the job parts (exact_jobs' results
    for the job ranges ``ranges``, in job order) as one tree: per node its KD_NODE number,
    absolute index and axis and its box, then the list and the statistics (leaves, empty
    leaves, max leaf, max depth). ``node_start``, ``list_start``: the absolute index of the
    tree's first node and list entry."""
    jn_nodes = np.concatenate([pt[2] for pt in parts])
    jn_lists = np.concatenate([pt[3] for pt in parts])
    newidx, j_node_off, j_list_off, m, n_list = plan(upper[0], upper[2], len(u_lists), jn_nodes,
                                                     jn_lists)
    number = np.empty(m, np.uint32)
    index = np.empty(m, np.int64)
    axis = np.empty(m, np.uint8)
    boxes = np.empty((m, 6), np.float32)
    lst = np.empty(n_list, np.int32)
    state = np.zeros(STATE_SIZE, np.int64)
    u_words = f24_encode_array(upper[1])
    for pt, (j0, j1) in zip(parts, ranges):
        splice(upper, u_lists, u_words, pt[0], pt[1], f24_encode_array(pt[0][1]), j0, j1, newidx,
               j_node_off, j_list_off, node_start, list_start, number, index, axis, boxes, lst,
               state)
    return number, index, axis, boxes, lst, state[S_LEAVES:S_MAX_DEPTH + 1]
