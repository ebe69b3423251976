"""The interface every transport implements, and the errors a transport raises.

A transport moves register words and memory bytes between the host and one device. Register
addresses are byte offsets in register space (HARDWARE.md section 1); the HAL above turns
fields into words. Every call that can stall takes its bound from ``timeout`` and raises
``LinkTimeout`` when it passes; nothing blocks forever.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable, Protocol

import numpy as np

DEFAULT_TIMEOUT = 10.0
"""Seconds a transport waits for one answer before it gives up."""

ProgressCallback = Callable[[int, int], None]
"""Called as (bytes done, bytes total) during long transfers."""


class TransportError(RuntimeError):
    """A transport could not carry out a request (the link, not the device, failed)."""


class LinkTimeout(TransportError):
    """No answer within the timeout: the device or the link stalled."""


class DeviceModel(Protocol):
    """What a device exposes to a transport: the calls the link protocol carries."""

    def reg_read(self, addr: int, count: int) -> np.ndarray: ...
    def reg_write(self, addr: int, words: np.ndarray) -> None: ...
    def mem_read(self, addr: int, nbytes: int) -> np.ndarray: ...
    def mem_write(self, addr: int, data: np.ndarray) -> None: ...
    def mem_size(self) -> int: ...


class Transport(ABC):
    """A link to one device."""

    url: str = ""

    @abstractmethod
    def read_regs(self, addr: int, count: int) -> np.ndarray:
        """``count`` register words from byte address ``addr`` (uint32 array)."""

    @abstractmethod
    def write_regs(self, addr: int, words: np.ndarray) -> None:
        """Write consecutive register words from byte address ``addr`` in one transaction."""

    @abstractmethod
    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        """``nbytes`` bytes of device memory (uint8 array)."""

    @abstractmethod
    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        """Write bytes to device memory."""

    @abstractmethod
    def mem_size(self) -> int:
        """Bytes of device memory."""

    def close(self) -> None:
        """Release the link; the default has nothing to release."""

    def __enter__(self) -> "Transport":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
