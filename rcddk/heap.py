"""Device memory allocation: a first-fit heap over the device's byte range.

The driver owns device memory; the heap hands out aligned ranges and takes them back, so a
deleted texture's memory is reused and a grown buffer can move. It never touches the device:
it only keeps the books.
"""
from __future__ import annotations


class OutOfDeviceMemory(MemoryError):
    """No free range of the requested size and alignment."""


class DeviceHeap:
    """First-fit allocator over [base, base + size)."""

    def __init__(self, size: int, base: int = 0) -> None:
        self.size = size
        self.free: list[tuple[int, int]] = [(base, base + size)]
        self.used: dict[int, int] = {}

    def alloc(self, nbytes: int, align: int = 64) -> int:
        if nbytes <= 0:
            raise ValueError(f"allocation of {nbytes} bytes: expected a positive size")
        for i, (s, e) in enumerate(self.free):
            a = (s + align - 1) // align * align
            if a + nbytes <= e:
                pieces = [(s, a)] if a > s else []
                if a + nbytes < e:
                    pieces.append((a + nbytes, e))
                self.free[i:i + 1] = pieces
                self.used[a] = nbytes
                return a
        raise OutOfDeviceMemory(f"no free {nbytes} bytes (align {align}) in device memory of "
                                f"{self.size} bytes; {self.bytes_free()} bytes free in "
                                f"{len(self.free)} ranges")

    def release(self, addr: int) -> None:
        nbytes = self.used.pop(addr, None)
        if nbytes is None:
            raise ValueError(f"release of {addr:#x}: not an allocated address")
        self.free.append((addr, addr + nbytes))
        self.free.sort()
        merged: list[tuple[int, int]] = []
        for s, e in self.free:
            if merged and merged[-1][1] == s:
                merged[-1] = (merged[-1][0], e)
            else:
                merged.append((s, e))
        self.free = merged

    def bytes_free(self) -> int:
        return sum(e - s for s, e in self.free)
