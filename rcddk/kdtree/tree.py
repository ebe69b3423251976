"""build_kdtree and what it returns: the tree in the device formats and its statistics.

The build runs bounds (bounds), the binned upper tree (upper) and the exact subtrees, both
on the thread pool (jobs), and the splice (assemble), then packs the nodes into KD_NODE
records with the caller's absolute offsets. docs/kdtree.md is the specification.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rchal.spec.records import KD_NODE, LIST_ENTRY

from . import jobs
from .assemble import assemble, tree_sah
from .bounds import bounds_kernel, check_vertices, root_box


@dataclass(frozen=True)
class KdTreeStats:
    """Statistics of a built tree (docs/kdtree.md defines ``sah_cost``)."""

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


def _absolute(lst: np.ndarray, prim_start: int) -> np.ndarray:
    """The list entries (local primitive numbers, int32) as LIST_ENTRY.primitive words: plus
    ``prim_start``, checked to fit in the field."""
    width = LIST_ENTRY.field("primitive").width
    if lst.size and int(lst.max()) + prim_start >> width:
        raise ValueError(f"list entry {int(lst.max()) + prim_start} (prim_start {prim_start}): "
                         f"does not fit in LIST_ENTRY.primitive's {width} bits")
    out = lst.astype(np.uint32)
    if prim_start:
        out += np.uint32(prim_start)
    return out


def build_kdtree(vertices: np.ndarray, node_start: int = 0, list_start: int = 0,
                 prim_start: int = 0) -> KdTree:
    """Build the vendor's SAH kd-tree over world-space triangles (N, 3, 3) float32.

    node_start, list_start, prim_start: absolute index of the first node, list entry and
    primitive (where the caller places the tree in device memory); they are written into
    the right-child and list fields and into the list entries.
    """
    for name, v in (("node_start", node_start), ("list_start", list_start), ("prim_start", prim_start)):
        if int(v) != v or v < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
    lo, hi, smin, smax = bounds_kernel(check_vertices(vertices))
    bmin, bmax = root_box(smin, smax)
    root = np.concatenate([bmin, bmax]).astype(np.float32)
    upper, u_lists, parts, ranges, guard = jobs.build_parts(lo, hi, root)
    guard += sum(int(pt[4]) for pt in parts)
    number, index, axis, boxes, lst, st = assemble(upper, u_lists, parts, ranges, int(node_start),
                                                   int(list_start))
    sah = tree_sah(axis, number, boxes, root)
    nodes = KD_NODE.pack(len(axis), number=number, index=index, axis=axis)
    lists = _absolute(lst, int(prim_start))
    leaves, empty, max_leaf, max_depth = (int(x) for x in st)
    nonempty = leaves - empty
    stats = KdTreeStats(nodes=len(axis), leaves=leaves, empty_leaves=empty,
                        mean_leaf_size=(len(lst) / nonempty) if nonempty else 0.0,
                        max_leaf_size=max_leaf, max_depth=max_depth, list_entries=len(lst),
                        sah_cost=float(sah), guard_leaves=guard)
    return KdTree(nodes=nodes, lists=lists, box_min=bmin, box_max=bmax, stats=stats,
                  node_boxes=boxes.reshape(-1, 2, 3), node_start=int(node_start),
                  list_start=int(list_start), prim_start=int(prim_start))
