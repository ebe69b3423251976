"""The acceleration structure handed to the device: a kd tree over a triangle range."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rchal.spec.records import AXIS_LEAF, KD_NODE


@dataclass
class Tree:
    nodes: np.ndarray    # (M, 2) uint32 KD_NODE records
    lists: np.ndarray    # (L,) uint32 absolute primitive indices
    box_min: np.ndarray  # (3,) padded root box
    box_max: np.ndarray


def padded_box(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scene AABB padded as ALGORITHMS.md 2.2: 1e-4 of the extent, 1e-4 absolute if flat."""
    if len(vertices) == 0:
        return np.zeros(3, np.float32), np.zeros(3, np.float32)
    v = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
    lo, hi = v.min(axis=0), v.max(axis=0)
    ext = hi - lo
    pad = np.where(ext != 0, ext * np.float32(1e-4), np.float32(1e-4)).astype(np.float32)
    return (lo - pad).astype(np.float32), (hi + pad).astype(np.float32)


def build_tree(vertices: np.ndarray, node_start: int = 0, list_start: int = 0,
               prim_start: int = 0) -> Tree:
    """A single-leaf tree over every triangle."""
    n = len(vertices)
    nodes = KD_NODE.pack(1, number=np.array([n], np.uint32), index=np.array([list_start], np.uint32),
                         axis=np.array([AXIS_LEAF], np.uint32))
    lo, hi = padded_box(vertices)
    return Tree(nodes, np.arange(prim_start, prim_start + n, dtype=np.uint32), lo, hi)
