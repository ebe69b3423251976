"""The kd-tree builder's part of ``python -m rcdevice_sim warmup`` (entry point group
``rcsdk.warmup``): one build over a small random mesh compiles every jitted function of the
builder (numba compiles a function whole, whichever of its branches the data takes)."""
from __future__ import annotations

import numpy as np

WARM_TRIANGLES = 2000
"""Enough for the binned upper levels and the exact subtrees to both run."""


class _Warm:
    """The entry point: called, it builds one tree (compiling the builder into the SDK's cache
    folder); ``label`` names it on the warmup's compile line."""

    label = "the kd-tree builder"

    def __call__(self) -> None:
        from .kdtree import build_kdtree

        rng = np.random.default_rng(0)
        centres = rng.random((WARM_TRIANGLES, 1, 3))
        tree = build_kdtree((centres + 0.01 * rng.normal(size=(WARM_TRIANGLES, 3, 3))).astype(np.float32))
        if tree.stats.nodes < 3:
            raise RuntimeError(f"kd-tree warmup: {tree.stats.nodes} nodes for {WARM_TRIANGLES} triangles")


warm = _Warm()
