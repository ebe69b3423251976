"""A shadow of the device: its register file and memory as the stream wrote them.

The memory regions come from the registers in force, never from the driver: CONFIG's base
addresses (nodes, list, primitives, primitive infos, transmit, framebuffer), SIMX's f32
extension pointers when SIMX.f32_enable is set, and the textures the MATERIAL texture and
normal-map words point at (a word whose sizes are outside 16..1024 texels, which the
device ends the frame on as a bad texture word, describes no region). Arrays whose length
no register gives (nodes, list, primitives, primitive infos) reach to the next region's
base. Memory is kept whole (a zero-filled array
the size of the device's, pages touched only where written) with the 64-byte bursts written.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from rchal.spec.records import (F32_STATE_BYTES, KD_NODE, LIST_ENTRY, MATERIAL_COUNT, MAX_TEXTURE_LOG,
                                MEMORY_BURST, MIN_TEXTURE_LOG, PRIMITIVE_INFO, PRIMITIVE_INFO_F32,
                                TEXTURE_ADDRESS_UNIT, TRANSMIT, TRIANGLE, TRIANGLE_F32, Record,
                                mip_level_count, mip_level_offset)
from rchal.spec.registers import BLOCKS, CONFIG, CONTROL, MATERIAL, REGISTER_SPACE_BYTES, SIMX, \
    TEXWORD_FIELDS

_TEX = {name: (lsb, width) for name, lsb, width in TEXWORD_FIELDS}
CONFIG_RECORDS = {"node": KD_NODE, "list": LIST_ENTRY, "primitive": TRIANGLE,
                  "primitive_info": PRIMITIVE_INFO, "transmit": TRANSMIT}
F32_RECORDS = {"f32_primitive": TRIANGLE_F32, "f32_primitive_info": PRIMITIVE_INFO_F32}


@dataclass(frozen=True)
class Region:
    """A range of device memory the registers describe."""

    name: str           # node, list, primitive, ..., framebuffer, texture, f32_state
    base: int
    size: int
    record: Record | None = None   # None: words (framebuffer, texture, f32 state)
    owner: str = ""     # which register points here: CONFIG.node, MATERIAL[3].texture
    texture: tuple[int, int, int] | None = None   # a texture's (log_width, log_height, levels)

    @property
    def end(self) -> int:
        return self.base + self.size


def _tex_field(word: np.ndarray, name: str) -> np.ndarray:
    lsb, width = _TEX[name]
    return (word >> np.uint32(lsb)) & np.uint32((1 << width) - 1)


@functools.cache
def _reset_regs() -> np.ndarray:
    """The register file after reset (every block's reset words at each instance), made once:
    the spec is fixed, and a replay, a check and a diff each start a shadow (the loop over the
    512 material instances was a millisecond per shadow). Read-only; a shadow copies it."""
    regs = np.zeros(REGISTER_SPACE_BYTES // 4, dtype=np.uint32)
    for b in BLOCKS:
        reset = b.reset_words()
        for i in range(b.count):
            o = b.offset(i) // 4
            regs[o:o + b.dwords] = reset
    regs.flags.writeable = False
    return regs


class Shadow:
    """Registers and memory after the transactions applied so far."""

    def __init__(self, mem_size: int) -> None:
        self.mem_size = int(mem_size)
        self.regs = _reset_regs().copy()
        self.reg_written = np.zeros(self.regs.size, dtype=bool)
        self.mem = np.zeros(self.mem_size, dtype=np.uint8)
        self.mem_written = np.zeros(-(-self.mem_size // MEMORY_BURST), dtype=bool)

    # applying transactions
    def write_regs(self, addr: int, words: np.ndarray) -> None:
        i = addr // 4
        if addr % 4 or i + words.size > self.regs.size:
            return
        self.regs[i:i + words.size] = words
        self.reg_written[i:i + words.size] = True

    def write_mem(self, addr: int, data: np.ndarray) -> None:
        end = min(addr + data.size, self.mem_size)
        if addr >= end:
            return
        self.mem[addr:end] = data[:end - addr]
        self.mem_written[addr // MEMORY_BURST:-(-end // MEMORY_BURST)] = True

    # reading the state
    def field(self, block, name: str, index: int = 0) -> int:
        f = block.field(name)
        return (int(self.regs[(block.offset(index) + f.offset) // 4]) & f.mask) >> f.lsb

    def written(self, block, name: str, index: int = 0) -> bool:
        return bool(self.reg_written[block.addr(name, index) // 4])

    def regions(self) -> list[Region]:
        """Every region the registers in force describe, by base address."""
        fixed, open_ended = [], []
        for name, rec in CONFIG_RECORDS.items():
            if self.written(CONFIG, name):
                base = self.field(CONFIG, name)
                if rec is TRANSMIT:
                    fixed.append(Region(name, base, MATERIAL_COUNT * TRANSMIT.size, rec, f"CONFIG.{name}"))
                else:
                    open_ended.append((name, base, rec, f"CONFIG.{name}"))
        if self.written(CONFIG, "framebuffer_0"):
            stride = self.field(CONTROL, "fb_stride") or self.field(CONTROL, "width")
            fixed.append(Region("framebuffer", self.field(CONFIG, "framebuffer_0"),
                                4 * stride * self.field(CONTROL, "height"), None, "CONFIG.framebuffer_0"))
        if self.field(SIMX, "f32_enable"):
            for name, rec in F32_RECORDS.items():
                open_ended.append((name, self.field(SIMX, name), rec, f"SIMX.{name}"))
            fixed.append(Region("f32_state", self.field(SIMX, "f32_state"), F32_STATE_BYTES, None,
                                "SIMX.f32_state"))
        fixed.extend(self._textures())
        bases = sorted({r.base for r in fixed} | {b for _, b, _, _ in open_ended} | {self.mem_size})
        for name, base, rec, owner in open_ended:
            nxt = next(b for b in bases if b > base) if base < self.mem_size else base
            fixed.append(Region(name, base, nxt - base, rec, owner))
        return sorted(fixed, key=lambda r: (r.base, r.name))

    def _textures(self) -> list[Region]:
        tex_base = self.field(CONFIG, "texture")
        out = {}
        m0 = MATERIAL.offset(0) // 4
        stride = MATERIAL.stride // 4
        for slot in ("texture", "normal"):
            f = MATERIAL.field(f"{slot}_address")
            words = self.regs[m0 + f.word:m0 + f.word + stride * MATERIAL.count:stride]
            on = np.flatnonzero(_tex_field(words, "enable"))
            for i in on.tolist():
                w = words[i:i + 1]
                lw, lh = int(_tex_field(w, "log_width")[0]), int(_tex_field(w, "log_height")[0])
                if not (MIN_TEXTURE_LOG <= lw <= MAX_TEXTURE_LOG and MIN_TEXTURE_LOG <= lh <= MAX_TEXTURE_LOG):
                    continue  # a bad texture word (the device ends the frame with error 7): no region
                levels = mip_level_count(lw, lh) if int(_tex_field(w, "mipmap")[0]) else 1
                base = tex_base + int(_tex_field(w, "address")[0]) * TEXTURE_ADDRESS_UNIT
                size = 4 * mip_level_offset(levels, lw, lh)
                out.setdefault(base, Region("texture", base, size, None, f"MATERIAL[{i}].{slot}",
                                                  (lw, lh, levels)))
        return list(out.values())


def locate(regions: list[Region], addr: int, n: int) -> list[tuple[Region | None, int, int]]:
    """Split [addr, addr + n) into (region or None, start, length) pieces."""
    out = []
    pos, end = addr, addr + n
    for r in regions:
        if r.end <= pos or r.size == 0:
            continue
        if r.base >= end:
            break
        if r.base > pos:
            out.append((None, pos, r.base - pos))
            pos = r.base
        stop = min(end, r.end)
        if stop > pos:
            out.append((r, pos, stop - pos))
            pos = stop
        if pos >= end:
            break
    if pos < end:
        out.append((None, pos, end - pos))
    return out
