"""The register-level hardware abstraction layer: fields and blocks over a transport.

The HAL knows the register map (``rchal.spec``) and nothing about scenes: it writes and reads
whole blocks, single fields, raw words and device memory, and waits for a field to reach a
value with a timeout that names the register it was waiting on.
"""
from __future__ import annotations

import os
import time
from typing import Callable, Mapping

import numpy as np

from .spec.registers import U, Block
from .capture import wrap as capture_wrap
from .transport import ProgressCallback, Transport, TransportError

MemWriteObserver = Callable[[int, int], None]
"""Called as (device address, bytes) for every memory write the HAL sends."""


class DeviceTimeout(TransportError):
    """A register did not reach the awaited value in time."""


class Hal:
    """Register and memory access to one device through ``transport``.

    ``capture`` (or the ``RC_CAPTURE`` environment variable) names a command-stream file:
    every transaction is then recorded into it (``rchal.capture``, docs/streams.md).
    ``record=False`` records nothing whatever they say: a HAL over transports that are each
    recorded already (the driver's fan-out to several boards, rcddk.boards).
    """

    def __init__(self, transport: Transport, capture: str | os.PathLike | None = None,
                 record: bool = True) -> None:
        self.transport = capture_wrap(transport, capture) if record else transport
        self.mem_write_observers: list[MemWriteObserver] = []

    # raw words
    def read32(self, addr: int) -> int:
        return int(self.transport.read_regs(addr, 1)[0])

    def write32(self, addr: int, value: int) -> None:
        if not 0 <= value <= 0xFFFFFFFF:
            raise ValueError(f"register value {value:#x} at {addr:#x}: expected a 32-bit word")
        self.transport.write_regs(addr, np.array([value], dtype=np.uint32))

    def read_words(self, addr: int, count: int) -> np.ndarray:
        return self.transport.read_regs(addr, count)

    def write_words(self, addr: int, words: np.ndarray) -> None:
        self.transport.write_regs(addr, np.asarray(words, dtype=np.uint32))

    # blocks and fields
    def write_block(self, block: Block, values: Mapping[str, float | int] | np.ndarray,
                    index: int = 0) -> None:
        """Write a whole block instance in one transaction (as the DDK does)."""
        words = values if isinstance(values, np.ndarray) else block.pack(values)
        if words.size != block.dwords:
            raise ValueError(f"{block.name}: expected {block.dwords} DWORDs, got {words.size}")
        self.write_words(block.offset(index), words)

    def read_block(self, block: Block, index: int = 0) -> dict[str, float | int]:
        return block.unpack(self.read_words(block.offset(index), block.dwords))

    def read_field(self, block: Block, name: str, index: int = 0) -> float | int:
        """The field's value as ``Block.unpack`` gives it (f24 fields as floats), from the one
        DWORD that holds it (a poll of a status field reads and decodes nothing else)."""
        f = block.field(name)
        return f.value(self.read32(block.offset(index) + f.offset))

    def wait_for(self, block: Block, name: str, value: int, timeout: float,
                 index: int = 0, poll: float = 0.0005) -> float:
        """Poll until field ``name`` equals ``value``; returns the seconds waited.

        Raises DeviceTimeout naming the register after ``timeout`` seconds. A transport that
        can wait on the device side (``wait_reg``, the link's WAIT_IRQ) is asked to, so the
        wait costs one exchange instead of a REG_READ per poll.
        """
        f = block.field(name)
        wait_reg = getattr(self.transport, "wait_reg", None)
        if wait_reg is not None and f.kind == U:
            result = wait_reg(block.offset(index) + f.offset, f.mask, (int(value) << f.lsb) & f.mask, timeout)
            if result.reached:
                return result.waited
            raise DeviceTimeout(
                f"timed out after {timeout:.3g} s waiting for {block.name}.{name} "
                f"(byte {block.offset(index) + f.offset:#07x}, bits {f.msb}:{f.lsb}) "
                f"to become {value}; it is {(result.word & f.mask) >> f.lsb}")
        t0 = time.monotonic()
        delay = poll
        while True:
            current = self.read_field(block, name, index)
            waited = time.monotonic() - t0
            if current == value:
                return waited
            if waited > timeout:
                f = block.field(name)
                raise DeviceTimeout(
                    f"timed out after {timeout:.3g} s waiting for {block.name}.{name} "
                    f"(byte {block.offset(index) + f.offset:#07x}, bits {f.msb}:{f.lsb}) "
                    f"to become {value}; it is {current}")
            time.sleep(delay)
            delay = min(delay * 2, 0.01)

    # memory
    def write_mem(self, addr: int, data: np.ndarray | bytes,
                  progress: ProgressCallback | None = None) -> None:
        buf = np.frombuffer(data, dtype=np.uint8) if isinstance(data, (bytes, bytearray, memoryview)) \
            else np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        self.transport.write_mem(addr, buf, progress)
        for obs in self.mem_write_observers:
            obs(addr, buf.size)

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        return self.transport.read_mem(addr, nbytes, progress)

    def mem_size(self) -> int:
        return self.transport.mem_size()

    def close(self) -> None:
        self.transport.close()
