"""build_kdtree and what it returns: the tree in the device formats and its statistics.

The build runs bounds (bounds), the binned upper tree (upper), the exact subtrees on the
thread pool (jobs) and the splice (assemble), then packs the nodes into KD_NODE records
with the caller's absolute offsets. docs/kdtree.md is the specification.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rchal.spec.numformats import f24_encode_array
from rchal.spec.records import AXIS_LEAF, KD_NODE

from . import jobs
from .assemble import assemble
from .bounds import bounds_kernel, check_vertices, root_box
from .upper import build_upper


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
    upper, u_lists, job_ids, job_off, job_n, job_box, guard = build_upper(lo, hi, root)
    parts = jobs.run_jobs((lo, hi, job_ids, job_off, job_n, job_box))
    job_nodes = tuple(np.concatenate([pt[0][k] for pt in parts]) for k in range(4))
    e_lists, jn_nodes, jn_lists = (np.concatenate([pt[k] for pt in parts]) for k in (1, 2, 3))
    guard += sum(int(pt[4]) for pt in parts)
    axis, split, index, count, boxes, lst, st, sah = assemble(
        upper, u_lists, job_nodes, e_lists, jn_nodes, jn_lists, root)
    leaf = axis == AXIS_LEAF
    number = np.where(leaf, count.astype(np.uint32), f24_encode_array(split))
    idx = np.where(leaf, index + int(list_start), index + int(node_start))
    nodes = KD_NODE.pack(len(axis), number=number, index=idx, axis=axis)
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
