"""Reading a packed tree back with its stored (f24) split values, in plain numpy.

Independent of the builder's own bookkeeping, so tests and tools can check what the device
will see: the pre-order layout, each node's box as derived from the stored splits, the
leaves' lists, and the tree's SAH cost.
"""
from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from rchal.spec.numformats import f24_decode_array
from rchal.spec.records import AXIS_LEAF, KD_NODE

from .cost import C_NODE, C_PRIM


def walk_kdtree(nodes: np.ndarray, box_min: np.ndarray, box_max: np.ndarray,
                node_start: int = 0) -> Iterator[tuple[int, np.ndarray, np.ndarray, int, float | int, int]]:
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
