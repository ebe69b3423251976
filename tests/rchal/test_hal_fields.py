"""Hal.read_field reads one DWORD and gives what Block.unpack gives for the whole block."""
from __future__ import annotations

import numpy as np
import pytest

from rchal.hal import Hal
from rchal.spec.registers import BLOCKS
from rchal.transport import Transport


class _Words(Transport):
    """Register space as random words; counts the DWORDs read."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.words: dict[int, int] = {}
        self.read = 0

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        self.read += count
        return np.array([self.words.setdefault(addr + 4 * i, int(self.rng.integers(0, 2**32)))
                         for i in range(count)], dtype=np.uint32)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        raise AssertionError("read_field wrote a register")

    def read_mem(self, addr, nbytes, progress=None):
        raise AssertionError("read_field read memory")

    def write_mem(self, addr, data, progress=None):
        raise AssertionError("read_field wrote memory")

    def mem_size(self) -> int:
        return 0


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.name)
def test_read_field_matches_unpack_of_the_block(block) -> None:
    t = _Words(seed=len(block.name))
    hal = Hal(t, record=False)
    index = block.count - 1
    whole = block.unpack(hal.read_words(block.offset(index), block.dwords))
    for f in block.fields:
        t.read = 0
        got = hal.read_field(block, f.name, index)
        assert t.read == 1, f"{block.name}.{f.name}: read {t.read} DWORDs, expected 1"
        assert got == whole[f.name] or (np.isnan(got) and np.isnan(whole[f.name])), f.name
