"""The device end of the link protocol: requests from a ByteStream applied to a DeviceModel.

Device calls run on one worker thread, so the serving loop keeps reading the link while a
call is in progress: it sends a BUSY keepalive every ``keepalive_interval`` and answers a
retransmission of the running request with BUSY too. The last answered request and its
response are kept; a byte-identical retransmission is answered from that cache and never
re-applied. That one entry suffices because the link is ordered and the host has one
request outstanding: every copy of request n precedes request n + 1.
"""
from __future__ import annotations

import threading
import time
from collections import Counter
from concurrent.futures import Future, ThreadPoolExecutor, wait
from enum import Enum
from typing import Callable, Sequence

import numpy as np

from rchal.wire.bytestream import ByteStream
from rchal.wire.codec import FRAME_GAP, VERSION, Decoder, Frame, Kind, Nack, Op, Reject, Rejection, encode
from rchal.wire.errors import LinkTimeout, StreamClosed
from rchal.wire.protocol import (DEVICE_MAX_PAYLOAD, KEEPALIVE_INTERVAL, WAIT_ANSWER, WAIT_REQUEST,
                                      DeviceModel, LinkInfo)

READ_CHUNK = 65536
"""Bytes asked of the stream per read."""
POLL = 0.05
"""Seconds the idle loop blocks in one read (the stop event's latency)."""
BUSY_POLL = 0.005
"""Seconds between completion checks while a device call runs."""

Answer = tuple[Kind, Nack, bytes]
"""What executing a request produced: ACK or NACK, the reason, the payload."""


class EndReason(str, Enum):
    """Why ``serve_forever`` returned."""

    STOPPED = "stopped"          # the stop event was set
    PEER_CLOSED = "peer_closed"  # the stream reported the host gone; accept a new connection
    IDLE = "idle"                # no byte for idle_timeout seconds


class LinkServer:
    """Serves ``device`` on ``stream``; one instance per connection (or per serial port).

    ``stats`` counts requests (executed), duplicates (answered from the cache or with BUSY),
    nacks, crc_errors, garbage_bytes and busy_sent; ``ops`` counts executed requests by
    opcode name. ``on_request``, if set, is called with every request about to be executed
    (the serving thread; a new host announces itself with INFO). ``pending`` are requests
    already read from the stream (the handshake's INFO), handled before anything else.
    """

    def __init__(self, device: DeviceModel, stream: ByteStream, *,
                 max_payload: int = DEVICE_MAX_PAYLOAD,
                 keepalive_interval: float = KEEPALIVE_INTERVAL, name: str = "rcdevice",
                 pending: Sequence[Frame] = ()) -> None:
        self.device = device
        self.stream = stream
        self.max_payload = max_payload
        self.keepalive_interval = keepalive_interval
        self.name = name
        self.stats = dict.fromkeys(("requests", "duplicates", "nacks", "crc_errors", "garbage_bytes",
                                    "busy_sent", "pings"), 0)
        self.ops: Counter[str] = Counter()
        self.on_request: Callable[[Frame], None] | None = None
        self._decoder = Decoder(max_payload)
        self._executor: ThreadPoolExecutor | None = None
        self._cached: tuple[Frame, bytes] | None = None
        self._running: tuple[Frame, Future[Answer], threading.Event] | None = None
        self._next_keepalive = 0.0
        self._pending = list(pending)

    def serve_forever(self, stop: threading.Event | None = None,
                      idle_timeout: float | None = None) -> EndReason:
        """Answer requests until ``stop`` is set, the host goes away, or the link idles."""
        stop = stop or threading.Event()
        self._executor = ThreadPoolExecutor(1, thread_name_prefix="link-device")
        last_rx = time.monotonic()
        try:
            for item in self._pending:
                self._handle(item)
            self._pending.clear()
            while not stop.is_set():
                self._finish_running()
                data = self.stream.read(READ_CHUNK, BUSY_POLL if self._running else POLL)
                now = time.monotonic()
                if data:
                    last_rx = now
                    items = self._decoder.feed(data)
                elif self._decoder.buffered and now - last_rx >= FRAME_GAP:
                    items = self._decoder.drop_stale()
                else:
                    items = []
                for item in items:
                    self._handle(item)
                if self._running and now >= self._next_keepalive:
                    self._send_busy(self._running[0])
                if idle_timeout is not None and not self._running and now - last_rx > idle_timeout:
                    return EndReason.IDLE
            return EndReason.STOPPED
        except (StreamClosed, LinkTimeout):  # gone, or no longer reading what we send
            return EndReason.PEER_CLOSED
        finally:
            self._abandon()

    # requests
    def _handle(self, item: Frame | Rejection) -> None:
        if isinstance(item, Rejection):
            self._rejected(item)
        elif item.kind != Kind.REQUEST:
            return
        elif item.op == Op.PING and not item.payload:
            self.stats["pings"] += 1
            self.stream.write(encode(Frame(Kind.ACK, item.op, item.seq, item.addr, item.arg)))
        elif self._running and item == self._running[0]:
            self.stats["duplicates"] += 1
            self._send_busy(item)
        elif self._cached and item == self._cached[0]:
            self.stats["duplicates"] += 1
            self.stream.write(self._cached[1])
        elif self._running:
            self._nack(item, Nack.BUSY, cache=False)
        else:
            reason = self._invalid(item)
            if reason is not Nack.NONE:
                self._nack(item, reason, cache=True)
            else:
                self._start(item)

    def _rejected(self, item: Rejection) -> None:
        if item.reason in (Reject.NO_SYNC, Reject.STALE):
            self.stats["garbage_bytes"] += item.byte_count
            return
        header = item.header
        if item.reason is not Reject.TOO_LARGE:
            self.stats["crc_errors"] += 1
        if header is not None and header.kind == Kind.REQUEST:
            self._nack(header, Nack.TOO_LARGE if item.reason is Reject.TOO_LARGE else Nack.BAD_CRC,
                       cache=False)

    def _invalid(self, req: Frame) -> Nack:
        """Why ``req`` cannot be executed, or Nack.NONE."""
        n = len(req.payload)
        if req.version != VERSION:
            return Nack.BAD_VERSION
        if req.op == Op.REG_WRITE:
            return Nack.NONE if n == 4 else Nack.BAD_LENGTH
        if req.op == Op.REG_WRITE_BURST:
            return Nack.NONE if n and n % 4 == 0 else Nack.BAD_LENGTH
        if req.op == Op.REG_READ:
            if n or not req.arg:
                return Nack.BAD_LENGTH
            return Nack.NONE if 4 * req.arg <= self.max_payload else Nack.TOO_LARGE
        if req.op == Op.MEM_WRITE:
            return Nack.NONE
        if req.op == Op.MEM_READ:
            if n:
                return Nack.BAD_LENGTH
            return Nack.NONE if req.arg <= self.max_payload else Nack.TOO_LARGE
        if req.op == Op.WAIT_IRQ:
            return Nack.NONE if n == WAIT_REQUEST.size else Nack.BAD_LENGTH
        if req.op in (Op.RESET, Op.INFO):
            return Nack.NONE if n == 0 else Nack.BAD_LENGTH
        if req.op == Op.AUTH:  # the gate of a listener takes tokens; a session or a pty does not
            return Nack.AUTH_FAILED
        if req.op == Op.PING:
            return Nack.BAD_LENGTH
        return Nack.BAD_OPCODE

    def _start(self, req: Frame) -> None:
        """Run ``req`` on the worker; answer now if it completes within one keepalive interval."""
        if self.on_request is not None:
            self.on_request(req)
        cancel = threading.Event()
        future = self._executor.submit(self._execute, req, cancel)
        self._running = (req, future, cancel)
        self.stats["requests"] += 1
        self.ops[_op_name(req.op)] += 1
        if wait([future], timeout=self.keepalive_interval).done:
            self._finish_running()
        else:
            self._send_busy(req)

    def _finish_running(self) -> None:
        if not self._running or not self._running[1].done():
            return
        req, future, _ = self._running
        self._running = None
        self._answer(req, *future.result(), cache=True)

    def _abandon(self) -> None:
        """Stop waiting for the running call (cancels a WAIT_IRQ), let it end, drop the worker."""
        if self._running:
            self._running[2].set()
            self._running = None
        if self._executor:
            self._executor.shutdown(wait=True)
            self._executor = None

    # answers
    def _send_busy(self, req: Frame) -> None:
        self.stats["busy_sent"] += 1
        self._next_keepalive = time.monotonic() + self.keepalive_interval
        self.stream.write(encode(Frame(Kind.BUSY, req.op, req.seq, req.addr)))

    def _nack(self, req: Frame, reason: Nack, cache: bool) -> None:
        self.stats["nacks"] += 1
        self._answer(req, Kind.NACK, reason, b"", cache)

    def _answer(self, req: Frame, kind: Kind, reason: Nack, payload: bytes, cache: bool) -> None:
        if kind == Kind.NACK:
            payload = payload[:self.max_payload]  # a long device error message
        wire = encode(Frame(kind, req.op, req.seq, req.addr, req.arg, payload, reason))
        if cache:
            self._cached = (req, wire)
        self.stream.write(wire)

    # the device calls (worker thread)
    def _execute(self, req: Frame, cancel: threading.Event) -> Answer:
        try:
            return self._dispatch(req, cancel)
        except Exception as e:  # the device's failure is the host's to see, not the server's to die of
            return Kind.NACK, Nack.DEVICE_ERROR, f"{type(e).__name__}: {e}".encode()

    def _dispatch(self, req: Frame, cancel: threading.Event) -> Answer:
        dev, op = self.device, req.op
        if op in (Op.REG_WRITE, Op.REG_WRITE_BURST):
            dev.reg_write(req.addr, np.frombuffer(req.payload, dtype="<u4").astype(np.uint32))
            return Kind.ACK, Nack.NONE, b""
        if op == Op.REG_READ:
            return _sized(np.asarray(dev.reg_read(req.addr, req.arg), dtype="<u4").tobytes(), 4 * req.arg)
        if op == Op.MEM_WRITE:
            dev.mem_write(req.addr, np.frombuffer(req.payload, dtype=np.uint8))
            return Kind.ACK, Nack.NONE, b""
        if op == Op.MEM_READ:
            return _sized(np.asarray(dev.mem_read(req.addr, req.arg), dtype=np.uint8).tobytes(), req.arg)
        if op == Op.WAIT_IRQ:
            return self._wait(req, cancel)
        if op == Op.RESET:
            reset = getattr(dev, "reset", None)
            if reset is None:
                return Kind.NACK, Nack.UNSUPPORTED, f"{type(dev).__name__} has no reset()".encode()
            reset()
            return Kind.ACK, Nack.NONE, b""
        info = LinkInfo(VERSION, self.max_payload, int(dev.mem_size()), self.keepalive_interval, self.name,
                        getattr(dev, "clock_mhz", None))
        return Kind.ACK, Nack.NONE, info.pack()

    def _wait(self, req: Frame, cancel: threading.Event) -> Answer:
        """Poll the register until the field matches, the timeout passes or the host is gone."""
        mask, value, timeout_ms = WAIT_REQUEST.unpack(req.payload)
        t0 = time.monotonic()
        deadline = t0 + timeout_ms / 1000
        delay = 0.0002
        while True:
            word = int(np.asarray(self.device.reg_read(req.addr, 1), dtype=np.uint32)[0])
            now = time.monotonic()
            waited = WAIT_ANSWER.pack(word, min(round((now - t0) * 1000), 2 ** 32 - 1))
            if word & mask == value:
                return Kind.ACK, Nack.NONE, waited
            if now >= deadline or cancel.is_set():
                return Kind.NACK, Nack.WAIT_TIMEOUT, waited
            cancel.wait(min(delay, deadline - now))
            delay = min(delay * 2, 0.005)


def _op_name(op: int) -> str:
    try:
        return Op(op).name
    except ValueError:
        return f"op{op}"


def _sized(payload: bytes, expected: int) -> Answer:
    """ACK with ``payload`` if the device returned what was asked, else DEVICE_ERROR."""
    if len(payload) != expected:
        return Kind.NACK, Nack.DEVICE_ERROR, f"device returned {len(payload)} bytes; expected {expected}".encode()
    return Kind.ACK, Nack.NONE, payload
