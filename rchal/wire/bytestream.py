"""The byte pipe the link protocol runs on, whatever carries it (serial, TCP, a test pipe)."""
from __future__ import annotations

from abc import ABC, abstractmethod

from .errors import StreamClosed

__all__ = ["ByteStream", "StreamClosed"]


class ByteStream(ABC):
    """An ordered, unframed, possibly lossy byte pipe.

    ``byte_time`` is the seconds one byte takes on the wire (10/baud for 8N1 serial) or 0
    when the carrier is fast enough not to matter; the host uses it to size frames and to
    stretch its reply deadline by the time a frame needs to cross.
    """

    byte_time: float = 0.0

    @abstractmethod
    def write(self, data: bytes) -> None:
        """Send all of ``data``; StreamClosed if the other end is gone."""

    @abstractmethod
    def read(self, max_bytes: int, timeout: float) -> bytes:
        """Up to ``max_bytes`` bytes as soon as any arrive, or b"" after ``timeout`` seconds.

        Raises StreamClosed once the other end is gone and nothing is left to read.
        """

    @abstractmethod
    def close(self) -> None:
        """Release the stream; the other end sees StreamClosed where the carrier can tell."""
