"""An in-memory pipe pair: a ByteStream for tests and benchmarks of both ends in one process.

Here (not with the host or the device side) so that tests of either end, and of the two
together, reach it without any layer importing another.
"""
from __future__ import annotations

import threading
import time

from .bytestream import ByteStream
from .errors import StreamClosed


class _PipeState:
    """The shared buffers of a pipe pair: one per direction, one lock for both."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.buffers = (bytearray(), bytearray())
        self.closed = False


class PipeStream(ByteStream):
    """One end of an in-memory pipe pair (thread-safe; ``read`` honours its timeout)."""

    def __init__(self, state: _PipeState, side: int, byte_time: float = 0.0) -> None:
        self._state = state
        self._inbox = state.buffers[side]
        self._outbox = state.buffers[1 - side]
        self.byte_time = byte_time

    def write(self, data: bytes) -> None:
        with self._state.cond:
            if self._state.closed:
                raise StreamClosed("pipe closed")
            self._outbox += data
            self._state.cond.notify_all()

    def read(self, max_bytes: int, timeout: float) -> bytes:
        deadline = time.monotonic() + timeout
        with self._state.cond:
            while not self._inbox:
                if self._state.closed:
                    raise StreamClosed("pipe closed")
                left = deadline - time.monotonic()
                if left <= 0:
                    return b""
                self._state.cond.wait(left)
            data = bytes(self._inbox[:max_bytes])
            del self._inbox[:max_bytes]
            return data

    def close(self) -> None:
        with self._state.cond:
            self._state.closed = True
            self._state.cond.notify_all()


def pipe_pair(byte_time: float = 0.0) -> tuple[PipeStream, PipeStream]:
    """Two connected ends; closing either closes both (the peer reads what is left, then
    StreamClosed)."""
    state = _PipeState()
    return PipeStream(state, 0, byte_time), PipeStream(state, 1, byte_time)
