"""The register file: the words of register space with the access rules of ``rchal.spec``.

Models: 32-bit words from byte 0 to the end of MATERIAL[511]; per bit, ro (writes ignored),
rw, w1c (writing 1 clears) as the spec tables declare, reserved bits read 0. Does not model:
the DMA engine window or the virtual-display registers (HARDWARE 2.9, ignored by the DDK).
Accesses outside register space or not word aligned are ignored and reported.
"""
from __future__ import annotations

import numpy as np

from rchal.spec.registers import BLOCKS, REGISTER_SPACE_BYTES, Block

NWORDS = REGISTER_SPACE_BYTES // 4


def _masks() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rw = np.zeros(NWORDS, dtype=np.uint32)
    w1c = np.zeros(NWORDS, dtype=np.uint32)
    reset = np.zeros(NWORDS, dtype=np.uint32)
    for b in BLOCKS:
        brw, bw1c = b.access_masks()
        breset = b.reset_words()
        for i in range(b.count):
            s = b.offset(i) // 4
            rw[s:s + b.dwords] = brw
            w1c[s:s + b.dwords] = bw1c
            reset[s:s + b.dwords] = breset
    return rw, w1c, reset


RW_MASK, W1C_MASK, RESET_WORDS = _masks()


class RegisterFile:
    """Register words with access rules; the device sets ro bits through ``set``."""

    def __init__(self) -> None:
        self.words = RESET_WORDS.copy()
        self.bad_access: int | None = None

    def reset(self) -> None:
        self.words[:] = RESET_WORDS

    def _span(self, addr: int, count: int) -> slice | None:
        if addr % 4 or addr < 0 or count < 0 or addr // 4 + count > NWORDS:
            if self.bad_access is None:
                self.bad_access = addr
            return None
        return slice(addr // 4, addr // 4 + count)

    def read(self, addr: int, count: int) -> np.ndarray:
        span = self._span(addr, count)
        if span is None:
            return np.zeros(max(count, 0), dtype=np.uint32)
        return self.words[span].copy()

    def write(self, addr: int, values: np.ndarray) -> bool:
        """Host write with access rules; False when the span is outside register space."""
        values = np.asarray(values, dtype=np.uint32).reshape(-1)
        span = self._span(addr, values.size)
        if span is None:
            return False
        old = self.words[span]
        rw, w1c = RW_MASK[span], W1C_MASK[span]
        new = (old & ~rw) | (values & rw)
        self.words[span] = new & ~(values & w1c)
        return True

    def block_words(self, block: Block, index: int = 0) -> np.ndarray:
        s = block.offset(index) // 4
        return self.words[s:s + block.dwords]

    def get(self, block: Block, name: str, index: int = 0) -> int:
        """Raw bits of a field (f24 fields as their 24-bit word)."""
        f = block.field(name)
        return (int(self.words[(block.offset(index) + f.offset) // 4]) & f.mask) >> f.lsb

    def set(self, block: Block, name: str, value: int, index: int = 0) -> None:
        """Device-side update of a field, whatever its host access."""
        f = block.field(name)
        i = (block.offset(index) + f.offset) // 4
        self.words[i] = (int(self.words[i]) & ~f.mask) | ((int(value) << f.lsb) & f.mask)
