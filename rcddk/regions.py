"""Device memory regions with a host mirror: grow without losing data, write only changes.

As the vendor driver does, the host keeps a mirror of every buffer and flushes only the
byte ranges that differ from what the device already holds (rounded out to 64-byte bursts).
When a region must grow it moves: a larger range is allocated, the mirror's valid bytes are
written there, and the old range is released, so nothing resident is lost. Each region
counts the bytes it sent, which the tests use to prove a static scene is uploaded once.
"""
from __future__ import annotations

import numpy as np

from rchal.hal import Hal
from rchal.spec.records import MEMORY_BURST
from .heap import DeviceHeap

MIN_CAPACITY = 4096


class Region:
    """One device buffer (nodes, list, primitives ...) and its host mirror."""

    def __init__(self, name: str, hal: Hal, heap: DeviceHeap, align: int = 64) -> None:
        self.name, self.hal, self.heap, self.align = name, hal, heap, align
        self.addr: int | None = None
        self.mirror = np.zeros(0, dtype=np.uint8)
        self.valid = 0
        self.bytes_written = 0
        self.moves = 0

    @property
    def capacity(self) -> int:
        return self.mirror.size

    def ensure(self, nbytes: int) -> bool:
        """Room for ``nbytes``; True when the region moved (its address changed)."""
        if self.addr is not None and nbytes <= self.capacity:
            return False
        cap = max(MIN_CAPACITY, -(-max(nbytes, 1) // 4096) * 4096, 2 * self.capacity)
        addr = self.heap.alloc(cap, self.align)
        mirror = np.zeros(cap, dtype=np.uint8)
        mirror[:self.valid] = self.mirror[:self.valid]
        if self.valid:
            self._send(addr, mirror[:self.valid])
        if self.addr is not None:
            self.heap.release(self.addr)
            self.moves += 1
        self.addr, self.mirror = addr, mirror
        return True

    def write(self, offset: int, data: np.ndarray) -> int:
        """Bring [offset, offset + len) to ``data``; sends only what differs. Returns bytes sent."""
        buf = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        end = offset + buf.size
        if offset < 0 or end > self.capacity:
            raise ValueError(f"region {self.name}: write of {buf.size} bytes at {offset} outside "
                             f"its {self.capacity} bytes (call ensure first)")
        if buf.size == 0:
            return 0
        fresh = max(0, end - max(offset, self.valid))
        first, last = _first_last_difference(self.mirror[offset:end], buf)
        if first < 0 and fresh == 0:
            return 0
        lo = offset + (first if first >= 0 else max(0, self.valid - offset))
        hi = offset + (last + 1 if first >= 0 else 0)
        hi = max(hi, end if fresh else hi)
        lo = lo // MEMORY_BURST * MEMORY_BURST
        hi = min(self.capacity, -(-hi // MEMORY_BURST) * MEMORY_BURST)
        self.mirror[offset:end] = buf
        self.valid = max(self.valid, end)
        assert self.addr is not None  # a capacity above 0 comes with an allocation
        self._send(self.addr + lo, self.mirror[lo:hi])
        return hi - lo

    def _send(self, addr: int, data: np.ndarray) -> None:
        self.hal.write_mem(addr, data)
        self.bytes_written += data.size

    def release(self) -> None:
        if self.addr is not None:
            self.heap.release(self.addr)
        self.addr, self.mirror, self.valid = None, np.zeros(0, dtype=np.uint8), 0


def _first_last_difference(old: np.ndarray, new: np.ndarray) -> tuple[int, int]:
    """First and last byte index where ``old`` and ``new`` differ, or (-1, -1).

    Compared as 8-byte words where the length allows (the byte positions are then found
    inside the first and last differing word), without listing every differing index.
    """
    n = old.size
    words = n // 8
    if words:
        ne = old[:8 * words].view(np.uint64) != new[:8 * words].view(np.uint64)
        if ne.any():
            w0 = int(ne.argmax())
            w1 = words - 1 - int(ne[::-1].argmax())
            lo = 8 * w0 + int((old[8 * w0:8 * w0 + 8] != new[8 * w0:8 * w0 + 8]).argmax())
            tail = old[8 * w1:8 * w1 + 8] != new[8 * w1:8 * w1 + 8]
            hi = 8 * w1 + 7 - int(tail[::-1].argmax())
        else:
            lo = hi = -1
    else:
        lo = hi = -1
    rest = np.flatnonzero(old[8 * words:] != new[8 * words:])
    if rest.size:
        hi = 8 * words + int(rest[-1])
        if lo < 0:
            lo = 8 * words + int(rest[0])
    return lo, hi
