"""The interface every transport implements, and the errors a transport raises.

A transport moves register words and memory bytes between the host and one device. Register
addresses are byte offsets in register space (HARDWARE.md section 1); the HAL above turns
fields into words. Every call that can stall takes its bound from ``timeout`` and raises
``LinkTimeout`` when it passes; nothing blocks forever.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable

import numpy as np

# Declared with the wire format (both ends raise them); re-exported here for the host side.
from .wire.errors import LinkTimeout, StreamClosed, TransportError
from .wire.protocol import DeviceModel

DEFAULT_TIMEOUT = 10.0
"""Seconds a transport waits for one answer before it gives up."""

ProgressCallback = Callable[[int, int], None]
"""Called as (bytes done, bytes total) during long transfers."""

__all__ = ["DEFAULT_TIMEOUT", "DeviceModel", "LinkTimeout", "ProgressCallback", "StreamClosed",
           "Transport", "TransportError"]


class Transport(ABC):
    """A link to one device."""

    url: str = ""
    precision: str | None = None
    """The precision variant the URL asked for (``?precision=``), None when it named none."""
    compat: str | None = None
    """The API convention profile the URL asked for (``?compat=``, checked by rcapi), None when
    it named none; a host option that no scheme's opener receives."""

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

    def close(self) -> None:  # noqa: B027 (an optional hook: most transports override it)
        """Release the link; the default has nothing to release."""

    def __enter__(self) -> "Transport":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
