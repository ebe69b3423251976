"""Texel positions of texture words: the inverse of ``rchal.spec.records.texel_index``.

A texture is its mip levels one after the other (``mip_level_offset``), each level stored in
8x8 tiles of 4x4 quads. The inverse is built by evaluating the spec's own ``texel_index`` over
a level's grid, so the layout stays declared once.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from rchal.spec.records import TEXEL_SHIFT, mip_level_offset, texel_index

TILE = 8
"""Texels per side of a tile."""


@lru_cache(maxsize=64)
def _inverse(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of each DWORD index of a level of width x height texels."""
    y, x = np.mgrid[0:height, 0:width]
    idx = texel_index(x.ravel(), y.ravel(), width)
    xs = np.empty(width * height, np.int64)
    ys = np.empty(width * height, np.int64)
    xs[idx] = x.ravel()
    ys[idx] = y.ravel()
    return xs, ys


def texel_positions(index: np.ndarray, log_w: int, log_h: int,
                    levels: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(level, x, y) of DWORD ``index`` (an array) inside a texture of 2^log_w x 2^log_h."""
    index = np.asarray(index, np.int64)
    starts = np.array([mip_level_offset(k, log_w, log_h) for k in range(levels + 1)], np.int64)
    if index.size and (index.min() < 0 or index.max() >= starts[-1]):
        raise ValueError(f"texel index {int(index.min())}..{int(index.max())} outside a "
                         f"{1 << log_w}x{1 << log_h} texture of {levels} levels ({int(starts[-1])} words)")
    level = np.searchsorted(starts, index, side="right") - 1
    x = np.empty_like(index)
    y = np.empty_like(index)
    for k in np.unique(level).tolist():
        sel = level == k
        xs, ys = _inverse(1 << (log_w - k), 1 << (log_h - k))
        x[sel] = xs[index[sel] - starts[k]]
        y[sel] = ys[index[sel] - starts[k]]
    return level, x, y


def texture_lines(words: np.ndarray, first: int, log_w: int, log_h: int, levels: int) -> list[str]:
    """A line per tile touched, then a line per texel word with its level and (x, y)."""
    level, x, y = texel_positions(np.arange(first, first + words.size), log_w, log_h, levels)
    s = TEXEL_SHIFT
    out = []
    tile = None
    for k, w in enumerate(words.tolist()):
        lv, tx, ty = int(level[k]), int(x[k]) // TILE, int(y[k]) // TILE
        if (lv, tx, ty) != tile:
            tile = (lv, tx, ty)
            out.append(f"tile ({tx}, {ty}) of level {lv} ({1 << (log_w - lv)}x{1 << (log_h - lv)}): "
                       f"texels ({tx * TILE}, {ty * TILE})..({tx * TILE + TILE - 1}, {ty * TILE + TILE - 1})")
        out.append(f"  texel L{lv} ({int(x[k])}, {int(y[k])}) word {first + k} = {w:#010x} "
                   f"(r {(w >> s[0]) & 255}, g {(w >> s[1]) & 255}, b {(w >> s[2]) & 255}, a {(w >> s[3]) & 255})")
    return out
