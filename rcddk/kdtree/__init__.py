"""Host-side SAH kd-tree builder of the driver kit, the vendor's rules in numba.

docs/kdtree.md is the specification: the builder's steps, the choices where the vendor's
rules are silent, the statistics and which module holds which step. The public API is
re-exported here.
"""
from .bounds import root_box, triangle_bounds
from .choosers import SplitChoice, choose_split_binned, choose_split_exact
from .cost import C_NODE, C_PRIM, MAX_LEAF, MAX_TDN
from .decode import decode_kdtree, kdtree_sah, walk_kdtree
from .tree import KdTree, KdTreeStats, build_kdtree

__all__ = [
    "C_NODE", "C_PRIM", "MAX_LEAF", "MAX_TDN", "KdTree", "KdTreeStats", "SplitChoice",
    "build_kdtree", "decode_kdtree", "walk_kdtree", "kdtree_sah", "triangle_bounds", "root_box",
    "choose_split_binned", "choose_split_exact",
]
