"""Texture upload: RGBA mip levels into device memory and the material texture word.

One allocation per texture, 8 KB aligned (HARDWARE.md 6.1), levels appended at the DWORD
offsets of ``mip_level_offset``, texels tiled as ``texel_index`` says (6.2), each texel a
word R<<24 | G<<16 | B<<8 | A. The material's texture word (2.8) carries the address in
4 KB units relative to CONFIG.texture, the log2 sizes, the wrap bits, the mipmap bit and
the enable bit.

    up = upload_texture(driver, levels)          # levels: [(H, W, 4) uint8 RGBA, ...]
    driver.set_material(1, Material(texture=texture_word(up, enable=True)))
    release_texture(driver, up)                  # when no material uses it any more

The driver programs CONFIG.texture = 0, so device addresses are relative to 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rchal.spec.records import (MAX_TEXTURE_LOG, MIN_TEXTURE_LOG, TEXEL_SHIFT, TEXTURE_ALIGN,
                                TEXTURE_ADDRESS_UNIT, mip_level_offset, texel_index)
from rchal.spec.registers import TEXWORD_FIELDS

TEXTURE_BASE = 0  # the driver writes CONFIG.texture = 0
_FIELDS = {name: (lsb, width) for name, lsb, width in TEXWORD_FIELDS}


@dataclass(frozen=True)
class TextureUpload:
    """Where a texture lives in device memory."""

    address: int
    nbytes: int
    log_width: int
    log_height: int
    levels: int


def _log2(n: int) -> int:
    return n.bit_length() - 1


def tile_level(level: np.ndarray) -> np.ndarray:
    """(H, W, 4) uint8 RGBA -> (H*W,) uint32 texel words in the tiled order."""
    h, w = level.shape[:2]
    px = level.astype(np.uint32)
    words = np.zeros(h * w, dtype=np.uint32)
    packed = np.bitwise_or.reduce([px[..., c] << np.uint32(TEXEL_SHIFT[c]) for c in range(4)])
    y, x = np.mgrid[0:h, 0:w]
    words[texel_index(x.ravel(), y.ravel(), w)] = packed.ravel()
    return words


def mip_chain(level0: np.ndarray) -> list[np.ndarray]:
    """Level 0 and its 2x2 box-filtered levels (sum >> 2 per byte) down to min side 8."""
    levels = [level0]
    while min(levels[-1].shape[:2]) > 8:
        p = levels[-1].astype(np.uint16)
        s = p[0::2, 0::2] + p[1::2, 0::2] + p[0::2, 1::2] + p[1::2, 1::2]
        levels.append((s >> 2).astype(np.uint8))
    return levels


def texture_image(levels: list[np.ndarray]) -> tuple[np.ndarray, int, int]:
    """All levels as one DWORD image, and log2 width, height of level 0."""
    h, w = levels[0].shape[:2]
    lw, lh = _log2(w), _log2(h)
    if (1 << lw) != w or (1 << lh) != h or not (MIN_TEXTURE_LOG <= lw <= MAX_TEXTURE_LOG
                                               and MIN_TEXTURE_LOG <= lh <= MAX_TEXTURE_LOG):
        raise ValueError(f"texture {w}x{h}: sides must be powers of two, "
                         f"{1 << MIN_TEXTURE_LOG}..{1 << MAX_TEXTURE_LOG}")
    total = mip_level_offset(len(levels), lw, lh)
    out = np.zeros(total, dtype=np.uint32)
    for i, lev in enumerate(levels):
        if lev.shape[:2] != (h >> i, w >> i) or lev.shape[2] != 4:
            raise ValueError(f"level {i} of shape {lev.shape}: expected ({h >> i}, {w >> i}, 4)")
        off = mip_level_offset(i, lw, lh)
        out[off:off + lev.shape[0] * lev.shape[1]] = tile_level(lev)
    return out, lw, lh


def upload_texture(driver, levels: list[np.ndarray]) -> TextureUpload:
    """Allocate device memory (8 KB aligned) and write the tiled levels."""
    words, lw, lh = texture_image(levels)
    addr = driver.heap.alloc(words.nbytes, TEXTURE_ALIGN)
    driver.hal.write_mem(addr, words)
    return TextureUpload(addr, int(words.nbytes), lw, lh, len(levels))


def release_texture(driver, up: TextureUpload) -> None:
    driver.heap.release(up.address)


def texture_word(up: TextureUpload | None, *, repeat_u: bool = True, repeat_v: bool = True,
                 mirror_u: bool = False, mirror_v: bool = False, enable: bool = True) -> int:
    """The MATERIAL texture / normal word; without an upload the slot is off (0x0C000000
    with the repeat bits as given)."""
    vals = dict(repeat_u=int(repeat_u), repeat_v=int(repeat_v), mirror_u=int(mirror_u),
                mirror_v=int(mirror_v))
    if up is not None:
        vals.update(address=(up.address - TEXTURE_BASE) // TEXTURE_ADDRESS_UNIT,
                    log_width=up.log_width, log_height=up.log_height,
                    mipmap=int(up.levels > 1), enable=int(enable))
    word = 0
    for name, v in vals.items():
        lsb, width = _FIELDS[name]
        word |= (int(v) & ((1 << width) - 1)) << lsb
    return word
