"""Device memory (the card's DDR) with bounds-checked access and write generations.

Models: a flat byte-addressed memory (256 MiB by default, like the Arria V board), burst
granularity ignored. Every access is checked; an access outside the memory touches nothing,
returns zeros for reads and reports an error through ``errors`` (never an exception into the
host). Each write bumps a generation counter for the 64 KiB pages it touches, so decoded
copies of records can tell whether their source bytes changed since they were decoded.
"""
from __future__ import annotations

import numpy as np

DEFAULT_SIZE = 256 << 20
PAGE_SHIFT = 16


class MemoryError_(Exception):
    """Internal: an out-of-range access (never leaves the device)."""


class DeviceMemory:
    """Flat device memory; ``last_error`` holds (code address) of the first bad access."""

    def __init__(self, size: int = DEFAULT_SIZE) -> None:
        if size <= 0 or size % 64:
            raise ValueError(f"device memory size {size}: expected a positive multiple of 64")
        self.data = np.zeros(size, dtype=np.uint8)
        self.words = self.data.view(np.uint32)
        self.generation = np.zeros((size >> PAGE_SHIFT) + 1, dtype=np.int64)
        self.write_count = 0
        self.bad_access: tuple[int, int] | None = None

    @property
    def size(self) -> int:
        return self.data.size

    def in_range(self, addr: int, nbytes: int) -> bool:
        return 0 <= addr and nbytes >= 0 and addr + nbytes <= self.data.size

    def _report(self, addr: int, nbytes: int) -> None:
        if self.bad_access is None:
            self.bad_access = (addr, nbytes)

    def read(self, addr: int, nbytes: int) -> np.ndarray:
        """A read-only view of ``nbytes`` at ``addr``, or zeros when out of range."""
        if not self.in_range(addr, nbytes):
            self._report(addr, nbytes)
            return np.zeros(max(nbytes, 0), dtype=np.uint8)
        view = self.data[addr:addr + nbytes]
        view = view.view()
        view.flags.writeable = False
        return view

    def write(self, addr: int, data: np.ndarray) -> bool:
        """Copy ``data`` (bytes) to ``addr``; False (and nothing written) when out of range."""
        buf = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        if not self.in_range(addr, buf.size):
            self._report(addr, buf.size)
            return False
        self.data[addr:addr + buf.size] = buf
        if buf.size:
            self.generation[addr >> PAGE_SHIFT:((addr + buf.size - 1) >> PAGE_SHIFT) + 1] += 1
        self.write_count += 1
        return True

    def generation_of(self, addr: int, nbytes: int) -> int:
        """A number that changes whenever any byte of [addr, addr+nbytes) is written."""
        if nbytes <= 0 or not self.in_range(addr, nbytes):
            return -1
        g = self.generation[addr >> PAGE_SHIFT:((addr + nbytes - 1) >> PAGE_SHIFT) + 1]
        return int(g.sum()) * 1_000_003 + int(g.max())

    def take_bad_access(self) -> tuple[int, int] | None:
        bad, self.bad_access = self.bad_access, None
        return bad
