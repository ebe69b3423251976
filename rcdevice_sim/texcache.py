"""Texture fetch side: material texture words to decoded levels, cached per memory generation.

Models: HARDWARE.md 2.8 (texture word: address in 4 KB units relative to CONFIG.texture,
log2 sizes 4..10, repeat / mirror / mipmap / enable bits), 6.1 (levels appended while both
sides are > 8: log2(min(W, H)) - 2 levels, level L at DWORD offset
((4^L - 1)/3) << (log2 W + log2 H + 2 - 2L)) and 6.2 (texel word R 31:24, G 23:16, B 15:8,
A 7:0 in 8x8 tiles of four 4x4 quads). Each texture a used material enables is decoded into
a linear (texels, 4) RGBA uint8 block once and kept until memory under it is written; the
frame's atlas (all blocks concatenated, plus the per-material table of units/texture.py) is
rebuilt only when one of its textures changed.
Does not model: the texture cache, partial decode of levels the frame never reads.
Choices: a word with enable = 1 but a size outside 4..10 is error 7 (bad texture word);
a texture that runs past the end of device memory is error 7 with its byte address.
"""
from __future__ import annotations

import numpy as np

from rchal.spec.records import MAX_TEXTURE_LOG, MIN_TEXTURE_LOG, TEXTURE_ADDRESS_UNIT, \
    mip_level_count, mip_level_offset, texel_index
from rchal.spec.registers import ERR_TEXTURE, MATERIAL, TEXWORD_FIELDS
from .abi import MAX_LEVELS, N_SLOTS, SLOT_DIFFUSE, SLOT_NORMAL, TT_COLS, TT_ENABLE, TT_LOGH, \
    TT_LOGW, TT_MAXLEVEL, TT_MIPMAP, TT_MIRROR_U, TT_MIRROR_V, TT_OFF, TT_REPEAT_U, TT_REPEAT_V
from .memory import DeviceMemory
from .scene import MalformedImage
_TW = {name: (lsb, width) for name, lsb, width in TEXWORD_FIELDS}


def texword(word: int, name: str) -> int:
    lsb, width = _TW[name]
    return (int(word) >> lsb) & ((1 << width) - 1)


_INDEX_CACHE: dict[tuple[int, int], np.ndarray] = {}


def _level_index(w: int, h: int) -> np.ndarray:
    """DWORD index of every texel of a w x h level, row-major (y, x)."""
    key = (w, h)
    idx = _INDEX_CACHE.get(key)
    if idx is None:
        y, x = np.mgrid[0:h, 0:w]
        idx = texel_index(x.ravel(), y.ravel(), w)
        _INDEX_CACHE[key] = idx
    return idx


def texture_layout(log_w: int, log_h: int, mipmap: bool) -> list[tuple[int, int, int]]:
    """(DWORD offset, width, height) of every level the device may read."""
    n = mip_level_count(log_w, log_h) if mipmap else 1
    return [(mip_level_offset(L, log_w, log_h), 1 << (log_w - L), 1 << (log_h - L)) for L in range(n)]


def decode_levels(words: np.ndarray, log_w: int, log_h: int, mipmap: bool) -> np.ndarray:
    """Linear RGBA texels of every level, concatenated: (texels, 4) uint8."""
    parts = []
    for off, w, h in texture_layout(log_w, log_h, mipmap):
        t = words[off + _level_index(w, h)]
        parts.append(np.stack([(t >> 24) & 0xFF, (t >> 16) & 0xFF, (t >> 8) & 0xFF, t & 0xFF],
                              axis=1).astype(np.uint8))
    return np.concatenate(parts)


class TextureCache:
    """Decoded textures keyed by (address, sizes, mipmap), valid for a memory generation."""

    def __init__(self, mem: DeviceMemory) -> None:
        self.mem = mem
        self._tex: dict[tuple, tuple[int, np.ndarray]] = {}
        self._atlas_key = None
        self._atlas = None

    def _texture(self, base: int, log_w: int, log_h: int, mipmap: bool, reg_addr: int):
        layout = texture_layout(log_w, log_h, mipmap)
        nbytes = 4 * (layout[-1][0] + layout[-1][1] * layout[-1][2])
        if not self.mem.in_range(base, nbytes):
            raise MalformedImage(ERR_TEXTURE, base, f"texture of {nbytes} bytes outside device "
                                 f"memory (material word at register {reg_addr:#x})")
        key = (base, log_w, log_h, mipmap)
        gen = self.mem.generation_of(base, nbytes)
        hit = self._tex.get(key)
        if hit is not None and hit[0] == gen:
            return key, gen, hit[1]
        words = self.mem.words[base // 4: (base + nbytes) // 4]
        data = decode_levels(words, log_w, log_h, mipmap)
        self._tex[key] = (gen, data)
        return key, gen, data

    def frame_tables(self, texwords: np.ndarray, used_materials: np.ndarray, texture_base: int):
        """(tex_table (512, N_SLOTS, TT_COLS) int64, tex_data (N, 4) uint8) for the frame."""
        table = np.zeros((texwords.shape[0], N_SLOTS, TT_COLS), dtype=np.int64)
        wanted = []
        for m in used_materials:
            for slot in (SLOT_DIFFUSE, SLOT_NORMAL):
                w = int(texwords[m, slot])
                if not texword(w, "enable"):
                    continue
                lw, lh = texword(w, "log_width"), texword(w, "log_height")
                reg = MATERIAL.addr("texture_address" if slot == SLOT_DIFFUSE else "normal_address", int(m))
                if not (MIN_TEXTURE_LOG <= lw <= MAX_TEXTURE_LOG and MIN_TEXTURE_LOG <= lh <= MAX_TEXTURE_LOG):
                    raise MalformedImage(ERR_TEXTURE, reg, f"texture word {w:#010x}: log2 size "
                                         f"{lw} x {lh}, expected {MIN_TEXTURE_LOG}..{MAX_TEXTURE_LOG}")
                mip = bool(texword(w, "mipmap"))
                base = texture_base + texword(w, "address") * TEXTURE_ADDRESS_UNIT
                wanted.append((int(m), slot, w, base, lw, lh, mip, reg))
        entries = [(e, *self._texture(e[3], e[4], e[5], e[6], e[7])) for e in wanted]
        atlas_key = tuple((e[0], e[1], e[2], key, gen) for e, key, gen, _ in entries)
        if atlas_key == self._atlas_key:
            return self._atlas
        keep = {key for _e, key, _g, _d in entries}
        self._tex = {k: v for k, v in self._tex.items() if k in keep}
        offsets: dict[tuple, int] = {}
        blocks = []
        total = 0
        for (m, slot, w, _base, lw, lh, mip, _reg), key, _gen, data in entries:
            if key not in offsets:
                offsets[key] = total
                blocks.append(data)
                total += data.shape[0]
            row = table[m, slot]
            row[TT_ENABLE] = 1
            row[TT_LOGW], row[TT_LOGH] = lw, lh
            layout = texture_layout(lw, lh, mip)
            row[TT_MAXLEVEL] = len(layout) - 1
            row[TT_MIPMAP] = int(mip)
            row[TT_REPEAT_U], row[TT_REPEAT_V] = texword(w, "repeat_u"), texword(w, "repeat_v")
            row[TT_MIRROR_U] = texword(w, "mirror_u") & texword(w, "repeat_u")
            row[TT_MIRROR_V] = texword(w, "mirror_v") & texword(w, "repeat_v")
            level_start = 0
            for L, (_off, lw_, lh_) in enumerate(layout[:MAX_LEVELS]):
                row[TT_OFF + L] = offsets[key] + level_start
                level_start += lw_ * lh_
        data = np.concatenate(blocks) if blocks else np.zeros((1, 4), dtype=np.uint8)
        self._atlas_key = atlas_key
        self._atlas = (table, np.ascontiguousarray(data))
        return self._atlas
