"""Test tooling: an in-memory pipe pair, a fault-injecting relay (a bad cable), a silent board.

Both ends of the link are tested with these, alone and together, so they sit in rchal (which
tests of the device server may import) and depend on the wire contract only (``rchal.wire``).

``pipe_pair`` gives two connected ``ByteStream`` ends in one process. ``FaultyRelay`` forwards
bytes between two streams both ways and, at a given byte error rate, drops a byte, flips one
of its bits, sends it twice, or holds it (and everything behind it) back for ``delay``
seconds. A seeded RNG per direction picks where and what; ``injected`` counts every fault.
The cable can be pulled now (``pull_cable``) or after a given number of forwarded bytes, and
plugged back (``replug``). ``SilentBoard`` is a transport whose every read answers zeros:
to the driver a real board (SIMX.id reads 0) that never ends a frame.
"""
from __future__ import annotations

import math
import random
import threading
import time
from typing import Mapping

import numpy as np

from .transport import ProgressCallback, Transport
from .wire.bytestream import ByteStream
from .wire.errors import StreamClosed

__all__ = ["FAULT_KINDS", "FaultyRelay", "PipeStream", "SilentBoard", "pipe_pair"]


# the in-memory pipe ---------------------------------------------------------------------------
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


# the bad cable --------------------------------------------------------------------------------
FAULT_KINDS = ("drop", "flip", "duplicate", "delay")
CHUNK = 4096
POLL = 0.02


class FaultyRelay:
    """Forward ``host_side`` <-> ``device_side`` with faults; start with ``start()`` or ``with``.

    ``weights`` maps fault kinds (FAULT_KINDS) to relative frequencies; ``directions`` is
    "both", "to_device" or "to_host" (which way faults are injected; bytes always flow).
    ``pull_after_bytes`` pulls the cable once that many bytes (both ways together) have been
    forwarded. A pulled cable swallows everything, as an unplugged serial line would.
    """

    def __init__(self, host_side: ByteStream, device_side: ByteStream, *,
                 byte_error_rate: float = 0.0, seed: int = 0,
                 weights: Mapping[str, float] | None = None, delay: float = 0.02,
                 directions: str = "both", pull_after_bytes: int | None = None) -> None:
        if not 0.0 <= byte_error_rate < 1.0:
            raise ValueError(f"byte_error_rate={byte_error_rate!r}: expected 0 <= rate < 1")
        weights = dict(weights or dict.fromkeys(FAULT_KINDS, 1.0))
        unknown = set(weights) - set(FAULT_KINDS)
        if unknown:
            raise ValueError(f"unknown fault kinds {sorted(unknown)}: expected some of {FAULT_KINDS}")
        if directions not in ("both", "to_device", "to_host"):
            raise ValueError(f"directions={directions!r}: expected 'both', 'to_device' or 'to_host'")
        self.host_side, self.device_side = host_side, device_side
        self.rate = byte_error_rate
        self.kinds = list(weights)
        self.weights = [weights[k] for k in self.kinds]
        self.delay = delay
        self.directions = directions
        self.pull_after_bytes = pull_after_bytes
        self.injected = dict.fromkeys(FAULT_KINDS + ("forwarded", "swallowed"), 0)
        self._rngs = (random.Random(seed * 2), random.Random(seed * 2 + 1))
        self._lock = threading.Lock()
        self._pulled = False
        self.pulled_at: float | None = None
        """``time.monotonic()`` when the cable was pulled, for tests that time the host's reaction."""
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []

    def start(self) -> "FaultyRelay":
        for index, (src, dst, name) in enumerate(((self.host_side, self.device_side, "to_device"),
                                                 (self.device_side, self.host_side, "to_host"))):
            faulty = self.directions in ("both", name)
            t = threading.Thread(target=self._pump, args=(src, dst, self._rngs[index], faulty),
                                 name=f"relay-{name}", daemon=True)
            t.start()
            self._threads.append(t)
        return self

    def pull_cable(self) -> None:
        """From now on, nothing gets through in either direction."""
        with self._lock:
            self._pull()

    def _pull(self) -> None:
        if not self._pulled:
            self._pulled = True
            self.pulled_at = time.monotonic()

    def replug(self) -> None:
        with self._lock:
            self._pulled = False
            self.pulled_at = None
            self.pull_after_bytes = None

    @property
    def pulled(self) -> bool:
        return self._pulled

    def close(self) -> None:
        """Stop forwarding and close both streams."""
        self._stop.set()
        for t in self._threads:
            t.join()
        self.host_side.close()
        self.device_side.close()

    def __enter__(self) -> "FaultyRelay":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _pump(self, src: ByteStream, dst: ByteStream, rng: random.Random, faulty: bool) -> None:
        """Copy src to dst until stopped; a closed end closes the other (as a socket would)."""
        gap = self._gap(rng) if faulty else math.inf
        try:
            while not self._stop.is_set():
                data = src.read(CHUNK, POLL)
                if data:
                    data = self._admit(data)
                if data:
                    gap = self._forward(data, dst, rng, gap)
        except StreamClosed:
            src.close()
            dst.close()

    def _admit(self, data: bytes) -> bytes:
        """The part of ``data`` the cable lets through (pulls it when the byte budget runs out)."""
        with self._lock:
            if self._pulled:
                self.injected["swallowed"] += len(data)
                return b""
            if self.pull_after_bytes is not None:
                room = max(self.pull_after_bytes - self.injected["forwarded"], 0)
                if room < len(data):
                    self._pull()
                    self.injected["swallowed"] += len(data) - room
                    data = data[:room]
            self.injected["forwarded"] += len(data)
            return data

    def _forward(self, data: bytes, dst: ByteStream, rng: random.Random, gap: float) -> float:
        """Write ``data`` with the faults falling into it; returns the bytes left to the next."""
        out = bytearray()
        pos = 0
        while gap < len(data) - pos:
            at = pos + int(gap)
            out += data[pos:at]
            byte = data[at]
            kind = rng.choices(self.kinds, self.weights)[0]
            if kind == "flip":
                out.append(byte ^ (1 << rng.randrange(8)))
            elif kind == "duplicate":
                out += bytes((byte, byte))
            elif kind == "delay":
                dst.write(bytes(out))
                out.clear()
                time.sleep(self.delay)
                out.append(byte)
            with self._lock:
                self.injected[kind] += 1
            pos = at + 1
            gap = self._gap(rng)
        out += data[pos:]
        dst.write(bytes(out))
        return gap - (len(data) - pos)

    def _gap(self, rng: random.Random) -> float:
        """Bytes before the next fault: geometric with success probability ``rate``."""
        if self.rate == 0.0:
            return math.inf
        return math.floor(math.log(1.0 - rng.random()) / math.log1p(-self.rate))


# a silent board -------------------------------------------------------------------------------
class SilentBoard(Transport):
    """A board as far as the driver can tell: 64 MiB, every read zeros, every write taken."""

    MEMORY = 64 << 20

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        return np.zeros(count, np.uint32)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        pass

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        return np.zeros(nbytes, np.uint8)

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        pass

    def mem_size(self) -> int:
        return self.MEMORY
