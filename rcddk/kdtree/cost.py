"""The rules both split methods share (docs/kdtree.md, steps 2.3 to 2.5).

The driver's size thresholds, the float32 cost model, the axis order, the surface-area
terms of a node box and the side codes a classification gives each triangle.
"""
from __future__ import annotations

import numpy as np
from numba import njit

C_NODE = np.float32(1.7072)
C_PRIM = np.float32(np.float32(3.4623) + np.float32(0.0068))
ACCEPT = np.float32(0.8)   # an axis whose best cost is < ACCEPT * C_leaf is taken at once
MAX_LEAF = 8               # m_dwMaxLeaf: a node with N <= 8 is a leaf
MAX_TDN = 512              # m_dwMaxTDN: a child with N <= 512 switches to the exact sweep

LEFT, RIGHT, BOTH = 1, 2, 3   # side of a triangle after a split (bit 0 left, bit 1 right)


@njit(cache=True, inline="always")
def split_cost(sa, yzs, yz, ell, nl, nr):
    """2.4 split cost in float32: C_node + [SA_L (C_node + C_prim N_L) + SA_R (...)] / SA."""
    sal = yzs * ell + yz
    sar = sa - yzs * ell
    return C_NODE + (sal * (C_NODE + C_PRIM * np.float32(nl))
                     + sar * (C_NODE + C_PRIM * np.float32(nr))) / sa


@njit(cache=True, inline="always")
def leaf_cost(n):
    """2.4 leaf cost C_node + C_prim N in float32."""
    return C_NODE + C_PRIM * np.float32(n)


@njit(cache=True)
def axis_order(ex, ey, ez):
    """2.5: axes by decreasing extent with the vendor's strict comparisons."""
    if ex > ey and ex > ez:
        if ey > ez:
            return 0, 1, 2
        return 0, 2, 1
    if ey > ez:
        if ex > ez:
            return 1, 0, 2
        return 1, 2, 0
    if ex > ey:
        return 2, 0, 1
    return 2, 1, 0


@njit(cache=True, inline="always")
def start_choice(n, box, axis_cost, axis_pos):
    """2.5 start of a node's split choice: (C_leaf, acceptance limit, axis order).

    axis_cost / axis_pos (3,), the per-axis bests the chooser reports, are reset to NaN.
    """
    c_leaf = leaf_cost(n)
    for a in range(3):
        axis_cost[a] = np.nan
        axis_pos[a] = np.nan
    return c_leaf, ACCEPT * c_leaf, axis_order(box[3] - box[0], box[4] - box[1], box[5] - box[2])


@njit(cache=True, inline="always")
def surface_terms(box, a):
    """SA, Y+Z, Y*Z, X*Y, X*Z for split axis a of box (float32, box = min xyz, max xyz)."""
    b = (a + 1) % 3
    c = (a + 2) % 3
    x = box[3 + a] - box[a]
    y = box[3 + b] - box[b]
    z = box[3 + c] - box[c]
    return x * y + x * z + y * z, y + z, y * z, x * y, x * z


@njit(cache=True, inline="always")
def half_area64(boxes, i):
    """Half surface area XY + XZ + YZ of box ``boxes[i]`` (min xyz, max xyz) in float64 (the
    SAH statistics); the row is read in place (a row view per node costs its bookkeeping)."""
    x = np.float64(boxes[i, 3]) - np.float64(boxes[i, 0])
    y = np.float64(boxes[i, 4]) - np.float64(boxes[i, 1])
    z = np.float64(boxes[i, 5]) - np.float64(boxes[i, 2])
    return x * y + x * z + y * z
