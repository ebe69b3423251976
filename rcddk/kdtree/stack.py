"""Depth-first node emission with an explicit work stack, shared by both builders.

A builder pops a work item (triangle segment, count, depth, box, parent to patch), records
it as the next node, and for a split pushes the right child and then the left child, so
the left child is popped next and becomes node n + 1; the right child's index is patched
into its parent's index field when the right child is popped (docs/kdtree.md, step 2.8).

Nodes: four arrays axis (M,) uint8, split (M,) float32, ints (M, 3) int64, box (M, 6)
float32, with ints columns INDEX (right child or list start), COUNT (triangles) and DEPTH
(root = 0); a builder returns them as a tuple in that order. Work stack: two arrays ints
(S, 4) int64 (segment offset, count, parent to patch or -1, depth) and box (S, 6) float32.

The per-node steps (open_node, no_progress, push_children) are inlined into the builders'
loops at numba IR level; they take the arrays one by one and never reallocate: the caller
makes room before a node (has_room, make_room: one node row, two stack rows for the item
it pops). numba counts a reference, atomically, to an array on every pass of a loop that
unpacks it from a tuple or reassigns it, and these were most of the per-node cost of the
exact subtrees' bookkeeping; so jobs.exact_jobs grows its arrays in an outer loop and
builds nodes in an inner loop that reassigns none (docs/performance.md, issue 16).
make_room is inlined too: called, it was compiled once more for the literal first node
and stack counts (1-3 s of cold compile).
"""
from __future__ import annotations

import numpy as np
from numba import njit

INDEX, COUNT, DEPTH = 0, 1, 2


@njit(cache=True)
def grow(a, need):
    """a itself if it has at least `need` rows, else a copy with max(need, 2 len) rows."""
    if need <= a.shape[0]:
        return a
    b = np.empty((max(need, 2 * a.shape[0]),) + a.shape[1:], a.dtype)
    b[:a.shape[0]] = a
    return b


@njit(cache=True)
def new_nodes():
    """An empty node store (axis, split, ints, box; see the module docstring)."""
    return (np.empty(64, np.uint8), np.zeros(64, np.float32), np.zeros((64, 3), np.int64),
            np.empty((64, 6), np.float32))


@njit(cache=True)
def trim_nodes(axis, split, ints, box, m):
    """Copies of the first m nodes of a node store, as a tuple."""
    return axis[:m].copy(), split[:m].copy(), ints[:m].copy(), box[:m].copy()


@njit(cache=True)
def new_stack(n, box):
    """A work stack (ints, box) holding the root item: offset 0, n triangles, the given box."""
    s_int = np.empty((64, 4), np.int64)
    s_box = np.empty((64, 6), np.float32)
    s_int[0, 0] = 0
    s_int[0, 1] = n
    s_int[0, 2] = -1
    s_int[0, 3] = 0
    s_box[0] = box
    return s_int, s_box


@njit(cache=True, inline="always")
def has_room(axis, s_int, cur, sp):
    """True if the node store has a row for node cur and the work stack, whose top item is
    sp - 1, room for the two children that replace it."""
    return cur < axis.shape[0] and sp < s_int.shape[0]


@njit(cache=True, inline="always")
def make_room(axis, split, ints, box, s_int, s_box, cur, sp):
    """The node store and work stack (grown where needed) with the room of has_room."""
    return (grow(axis, cur + 1), grow(split, cur + 1), grow(ints, cur + 1), grow(box, cur + 1),
            grow(s_int, sp + 1), grow(s_box, sp + 1))


@njit(cache=True, inline="always")
def open_node(s_int, s_box, sp, split, ints, boxes, cur, base, box):
    """Record work item sp as node cur; its parent's right-child field gets cur - base.

    box (6,) receives the item's box (a caller's buffer: a copy per node would be an
    allocation per node). Returns (segment offset, count, depth); the node's axis and index
    are for the caller to set. The store must have row cur (has_room).
    """
    off = s_int[sp, 0]
    n = s_int[sp, 1]
    patch = s_int[sp, 2]
    depth = s_int[sp, 3]
    if patch >= 0:
        ints[patch, INDEX] = cur - base
    for k in range(6):
        box[k] = s_box[sp, k]
        boxes[cur, k] = box[k]
    split[cur] = 0
    ints[cur, COUNT] = n
    ints[cur, DEPTH] = depth
    return off, n, depth


@njit(cache=True, inline="always")
def no_progress(box, a, p, n, nl, nr):
    """True if a split at p on axis a gives a child equal to the node in count and box.

    The split choosers only take planes strictly inside the box, so this second line of
    defence against endless splitting never fires (counted in stats.guard_leaves).
    """
    return (nl == n and p == box[3 + a]) or (nr == n and p == box[a])


@njit(cache=True, inline="always")
def push_children(s_int, s_box, sp, parent, depth, box, a, p, off_r, nr, off_l, nl):
    """Push the right child (patching `parent`) and then the left child of a split at p.

    The children's boxes are the parent's box cut at p on axis a; the stack must have rows
    sp and sp + 1 (has_room). Returns the new stack pointer sp + 2.
    """
    s_int[sp, 0] = off_r
    s_int[sp, 1] = nr
    s_int[sp, 2] = parent
    s_int[sp, 3] = depth + 1
    s_int[sp + 1, 0] = off_l
    s_int[sp + 1, 1] = nl
    s_int[sp + 1, 2] = -1
    s_int[sp + 1, 3] = depth + 1
    for k in range(6):
        s_box[sp, k] = box[k]
        s_box[sp + 1, k] = box[k]
    s_box[sp, a] = p
    s_box[sp + 1, 3 + a] = p
    return sp + 2
