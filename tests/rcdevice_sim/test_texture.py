"""Texture unit: tiled memory layout, the 6.7 integer bilinear filter, wrap modes, LOD rule.

The expectations are direct evaluations of ALGORITHMS.md 6.7 on the source image, so the
test also checks that the device un-tiles HARDWARE.md 6.2 correctly.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rchal.spec.records import mip_level_offset, texel_index
from rchal.spec.registers import TEXWORD_FIELDS
from rcdevice_sim.memory import DeviceMemory
from rcdevice_sim.texcache import TextureCache
from rcdevice_sim.abi import SLOT_DIFFUSE, TT_MAXLEVEL
from rcdevice_sim.units.texture import bilinear, nearest, select_level

RNG = np.random.default_rng(7)
TEX_BASE = 0x40000


def texword(address, log_w, log_h, repeat_u=1, repeat_v=1, mirror_u=0, mirror_v=0, mipmap=0, enable=1):
    vals = dict(address=address, log_width=log_w, log_height=log_h, repeat_u=repeat_u,
                repeat_v=repeat_v, mirror_u=mirror_u, mirror_v=mirror_v, mipmap=mipmap, enable=enable)
    w = 0
    for name, lsb, _width in TEXWORD_FIELDS:
        w |= int(vals[name]) << lsb
    return w


def tiled_words(levels: list[np.ndarray]) -> np.ndarray:
    """Texel words of every level (H, W, 4 uint8 RGBA) in the tiled layout."""
    h0, w0 = levels[0].shape[:2]
    lw, lh = int(math.log2(w0)), int(math.log2(h0))
    total = mip_level_offset(len(levels), lw, lh) if len(levels) > 1 else w0 * h0
    out = np.zeros(max(total, w0 * h0), dtype=np.uint32)
    for L, img in enumerate(levels):
        h, w = img.shape[:2]
        y, x = np.mgrid[0:h, 0:w]
        idx = mip_level_offset(L, lw, lh) + texel_index(x.ravel(), y.ravel(), w)
        c = img.reshape(-1, 4).astype(np.uint32)
        out[idx] = (c[:, 0] << 24) | (c[:, 1] << 16) | (c[:, 2] << 8) | c[:, 3]
    return out


def setup_texture(levels, **word):
    mem = DeviceMemory(1 << 20)
    mem.write(TEX_BASE, tiled_words(levels))
    h0, w0 = levels[0].shape[:2]
    tw = texword(TEX_BASE >> 12, int(math.log2(w0)), int(math.log2(h0)), **word)
    words = np.zeros((512, 2), dtype=np.uint32)
    words[3, 0] = tw
    table, data = TextureCache(mem).frame_tables(words, np.array([3]), 0)
    return table[3, SLOT_DIFFUSE], data, mem


def formula(img, u, v, wrap="repeat"):
    """ALGORITHMS 6.7 evaluated on the source image (repeat) or the HARDWARE 6.4 modes."""
    h, w = img.shape[:2]

    def coord(c, mode):
        if mode == "repeat":
            return int(math.floor((c - math.floor(c)) * 65536)) & 0xFFFF
        if mode == "mirror":
            f = int(math.floor((c - math.floor(c)) * 65536)) & 0xFFFF
            return 0xFFFF - f if int(math.floor(c)) % 2 else f
        return min(max(int(math.floor(c * 65536)) if c > 0 else 0, 0), 0xFFFF)

    s, t = coord(u, wrap), coord(v, wrap)
    x, y = (s * w) >> 16, (t * h) >> 16
    fx, fy = ((s * w * 256) >> 16) % 256, ((t * h * 256) >> 16) % 256

    def nxt(i, n):
        if i + 1 < n:
            return i + 1
        return 0 if wrap == "repeat" else n - 1

    x1, y1 = nxt(x, w), nxt(y, h)
    B = fx * (256 - fy) // 256
    C = (256 - fx) * fy // 256
    D = fx * fy // 256
    A = 256 - B - C - D

    def ch(px, py, c):
        val = int(img[py, px, c])
        return 256 if val == 255 else val

    out = []
    for c in range(4):
        r = (ch(x, y, c) * A // 64 + ch(x1, y, c) * B // 64 + ch(x, y1, c) * C // 64
             + ch(x1, y1, c) * D // 64) >> 2
        out.append(256 if r == 255 else r)
    return out


def test_bilinear_16x16_matches_the_integer_formula():
    img = RNG.integers(0, 256, size=(16, 16, 4), dtype=np.uint8)
    img[0, 0] = 255
    row, data, _ = setup_texture([img])
    out = np.zeros(4, dtype=np.int64)
    ctr = np.zeros(16, dtype=np.int64)
    coords = list(RNG.uniform(-3, 3, size=(400, 2))) + [(0.0, 0.0), (0.999, 0.999), (1 / 32, 3 / 32),
                                                      (-0.25, 0.5), (15.5 / 16, 0.0)]
    for u, v in coords:
        bilinear(data, row, 0, u, v, out, ctr)
        assert list(out) == formula(img, u, v), (u, v)
    assert ctr[2] == 4 * len(coords)


def test_texel_centres_and_corners():
    img = np.zeros((16, 16, 4), dtype=np.uint8)
    img[5, 3] = (200, 100, 50, 255)
    row, data, _ = setup_texture([img])
    out = np.zeros(4, dtype=np.int64)
    ctr = np.zeros(16, dtype=np.int64)
    bilinear(data, row, 0, 3 / 16, 5 / 16, out, ctr)   # texel corner: exactly that texel
    assert list(out) == [200, 100, 50, 256]
    nearest(data, row, 0, 3.9 / 16, 5.9 / 16, out, ctr)
    assert list(out) == [200, 100, 50, 255]           # raw bytes for normal maps


@pytest.mark.parametrize("wrap, word", [("clamp", dict(repeat_u=0, repeat_v=0)),
                                        ("mirror", dict(mirror_u=1, mirror_v=1))])
def test_clamp_and_mirror_wrap(wrap, word):
    img = RNG.integers(0, 256, size=(16, 16, 4), dtype=np.uint8)
    row, data, _ = setup_texture([img], **word)
    out = np.zeros(4, dtype=np.int64)
    ctr = np.zeros(16, dtype=np.int64)
    for u, v in RNG.uniform(-2.5, 2.5, size=(300, 2)):
        bilinear(data, row, 0, u, v, out, ctr)
        assert list(out) == formula(img, u, v, wrap), (u, v)


def test_mip_levels_and_the_lod_rule():
    levels = [RNG.integers(0, 256, size=(64 >> L, 32 >> L, 4), dtype=np.uint8) for L in range(3)]
    row, data, _ = setup_texture(levels, mipmap=1)
    assert row[TT_MAXLEVEL] == 2  # log2(min(32, 64)) - 3
    out = np.zeros(4, dtype=np.int64)
    ctr = np.zeros(16, dtype=np.int64)
    for L in range(3):
        for u, v in RNG.uniform(0, 1, size=(50, 2)):
            bilinear(data, row, L, u, v, out, ctr)
            assert list(out) == formula(levels[L], u, v)
    # level = ceil(log2(T * base_lod / distance)), on the f24 value, clamped to [0, 2]
    for lam, want in ((0.3, 0), (1.0, 0), (1.5, 1), (2.0, 1), (2.0001, 2), (3.0, 2), (100.0, 2)):
        assert select_level(lam, 1.0, 1.0, row, 1) == want, lam
    assert select_level(1 + 2 ** -20, 1.0, 1.0, row, 1) == 0  # fraction below f24 precision
    assert select_level(3.0, 1.0, 1.0, row, 0) == 0            # OPTION.lod off


def test_decoded_texture_is_cached_until_its_memory_is_written():
    img = RNG.integers(0, 256, size=(16, 16, 4), dtype=np.uint8)
    mem = DeviceMemory(1 << 20)
    mem.write(TEX_BASE, tiled_words([img]))
    cache = TextureCache(mem)
    words = np.zeros((512, 2), dtype=np.uint32)
    words[1, 0] = texword(TEX_BASE >> 12, 4, 4)
    a = cache.frame_tables(words, np.array([1]), 0)
    assert cache.frame_tables(words, np.array([1]), 0) is a
    mem.write(TEX_BASE, np.zeros(4, dtype=np.uint8))
    b = cache.frame_tables(words, np.array([1]), 0)
    assert b is not a and b[1][0, 3] == 0
