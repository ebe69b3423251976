"""The host end of the link protocol: a Transport over any ByteStream.

One request is outstanding at a time. Each transmission gets ``reply_timeout`` seconds
(plus the wire time of the frames on slow links) to draw an answer; a silent or damaged
answer is retransmitted with the same sequence number up to ``retries`` times, so a dead
link is reported within (retries + 1) x reply_timeout seconds. A device that needs longer
says so with BUSY frames every KEEPALIVE_INTERVAL, which restart the wait, bounded by
``timeout`` (or by the WAIT_IRQ timeout plus ``timeout``). While the program using it is
idle the client sends PING every ``keepalive`` seconds, so a device server can tell a quiet
host from a vanished one; with a ``token`` it first proves the shared secret (AUTH).
"""
from __future__ import annotations

import os
import threading
import time
import weakref
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..wire.auth import (NONCE_SIZE, PROOF_SIZE, STEP_CHALLENGE, STEP_PROOF, device_proof, host_proof,
                         new_nonce, proof_holds)
from ..wire.bytestream import ByteStream
from ..wire.codec import (FRAME_GAP, MIN_PAYLOAD, OVERHEAD, VERSION, Decoder, Frame, Kind, Nack, Op, Reject,
                               Rejection, encode)
from ..wire.protocol import (BUSY_RETRY_DELAY, HOST_MAX_PAYLOAD, PING_INTERVAL, REPLY_TIMEOUT, RETRIES,
                             WAIT_ANSWER, WAIT_REQUEST, LinkInfo, negotiated_payload)
from ..transport import DEFAULT_TIMEOUT, LinkTimeout, ProgressCallback, Transport, TransportError

READ_CHUNK = 65536
"""Bytes asked of the stream per read."""


@dataclass(frozen=True)
class WaitResult:
    """The outcome of ``LinkClient.wait_reg``: whether the field reached the value in time."""

    reached: bool
    word: int
    waited: float


class LinkClient(Transport):
    """Transport over ``stream`` speaking the link protocol; negotiates with INFO on creation.

    ``stats`` counts requests, retries, timeouts, crc_errors (damaged frames either end saw),
    duplicates_seen (answers to an earlier sequence number), busy (keepalives received),
    device_busy (NACK BUSY) and garbage_bytes (bytes outside any frame); ``pings`` counts
    the keepalives sent while idle.
    """

    def __init__(self, stream: ByteStream, *, timeout: float = DEFAULT_TIMEOUT,
                 reply_timeout: float = REPLY_TIMEOUT, retries: int = RETRIES,
                 max_payload: int = HOST_MAX_PAYLOAD, url: str = "", token: str | None = None,
                 keepalive: float = PING_INTERVAL) -> None:
        self.stream = stream
        self.timeout = timeout
        self.reply_timeout = reply_timeout
        self.retries = retries
        self.url = url
        self.stats = dict.fromkeys(("requests", "retries", "timeouts", "crc_errors", "duplicates_seen",
                                    "busy", "device_busy", "garbage_bytes"), 0)
        self._decoder = Decoder(max_payload)
        self._pending: deque[Frame | Rejection] = deque()
        self._lock = threading.Lock()
        self._seq = int.from_bytes(os.urandom(2), "little")
        self._last_use = time.monotonic()
        self._closed = threading.Event()
        self.pings = 0
        self.payload = MIN_PAYLOAD
        if token is not None:
            self._authenticate(token)
        self.info = self.query_info()
        if self.info.version != VERSION or self.info.max_payload < MIN_PAYLOAD:
            raise TransportError(f"device {self.info.name!r} speaks version {self.info.version} with "
                                 f"max payload {self.info.max_payload}; expected version {VERSION} "
                                 f"and at least {MIN_PAYLOAD}")
        self.payload = negotiated_payload(max_payload, self.info.max_payload, stream.byte_time)
        if keepalive > 0:
            threading.Thread(target=self._keep_alive, args=(weakref.ref(self), keepalive, self._closed),
                             name="link-ping", daemon=True).start()

    # Transport
    def read_regs(self, addr: int, count: int) -> np.ndarray:
        _check_span("register read", addr, 4 * count)
        out = np.empty(count, dtype="<u4")
        per = self.payload // 4
        for i in range(0, count, per):
            n = min(per, count - i)
            ack = self._call(Op.REG_READ, addr + 4 * i, n, expect=4 * n)
            out[i:i + n] = np.frombuffer(ack.payload, dtype="<u4")
        return out.astype(np.uint32, copy=False)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        data = np.ascontiguousarray(words, dtype="<u4").reshape(-1)
        _check_span("register write", addr, data.nbytes)
        op = Op.REG_WRITE if data.size == 1 else Op.REG_WRITE_BURST
        per = self.payload // 4
        for i in range(0, data.size, per):
            self._call(op, addr + 4 * i, 0, data[i:i + per].tobytes(), expect=0)

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        _check_span("memory read", addr, nbytes)
        out = np.empty(nbytes, dtype=np.uint8)
        for start in range(0, nbytes, self.payload):
            n = min(self.payload, nbytes - start)
            ack = self._call(Op.MEM_READ, addr + start, n, expect=n)
            out[start:start + n] = np.frombuffer(ack.payload, dtype=np.uint8)
            if progress:
                progress(start + n, nbytes)
        return out

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        raw = (memoryview(data) if isinstance(data, (bytes, bytearray))
               else np.ascontiguousarray(data).data).cast("B")
        _check_span("memory write", addr, len(raw))
        for start in range(0, len(raw), self.payload):
            chunk = raw[start:start + self.payload]
            self._call(Op.MEM_WRITE, addr + start, 0, bytes(chunk), expect=0)
            if progress:
                progress(start + len(chunk), len(raw))

    def mem_size(self) -> int:
        return self.info.mem_size

    def close(self) -> None:
        self._closed.set()
        self.stream.close()

    # the rest of the protocol
    def query_info(self) -> LinkInfo:
        """Ask the device what it is and how large a payload it takes."""
        ack = self._call(Op.INFO)
        try:
            return LinkInfo.unpack(ack.payload)
        except ValueError as e:
            raise TransportError(f"malformed INFO answer: {e}") from e

    def _authenticate(self, token: str) -> None:
        """Prove ``token`` to the device server and check that it holds it too (AUTH)."""
        nonce = new_nonce()
        try:
            device_nonce = self._call(Op.AUTH, 0, STEP_CHALLENGE, nonce, expect=NONCE_SIZE).payload
            proof = self._call(Op.AUTH, 0, STEP_PROOF, host_proof(token, nonce, device_nonce),
                               expect=PROOF_SIZE).payload
        except TransportError as e:
            if "NACK BAD_OPCODE" in str(e):
                raise TransportError("a token was given but the device takes none (it does not know "
                                     "AUTH: an older server?)") from e
            raise
        if not proof_holds(device_proof(token, nonce, device_nonce), proof):
            raise TransportError("the device answered the token challenge with a wrong proof: it does not "
                                 "hold the token (another server on that address?)")

    @staticmethod
    def _keep_alive(ref: weakref.ref, interval: float, closed: threading.Event) -> None:
        """PING whenever the link has been idle ``interval`` seconds (the thread's body).

        It holds the client only by ``ref``, so a client dropped without ``close()`` is
        collected and its pings stop, as its session should; it also stops on close, on a
        device that does not know PING, and when the link fails (the next call reports it).
        """
        delay: float | None = interval
        while delay is not None and not closed.wait(max(0.05, delay)):
            client = ref()
            if client is None:
                return
            delay = client._ping_if_idle(interval)
            del client

    def _ping_if_idle(self, interval: float) -> float | None:
        """PING if idle for ``interval`` s; the seconds until the next look, or None to stop."""
        idle = time.monotonic() - self._last_use
        if idle < interval or not self._lock.acquire(blocking=False):
            return interval - idle
        try:
            if self._closed.is_set():
                return None
            answer = self._exchange(Op.PING, 0, 0, b"", 0, self.timeout)
            self._last_use = time.monotonic()
            self.pings += 1
        except TransportError:
            return None
        finally:
            self._lock.release()
        return interval if answer.kind == Kind.ACK else None

    def reset(self) -> None:
        """Ask the device to reset itself (TransportError if it cannot)."""
        self._call(Op.RESET, expect=0)

    def wait_reg(self, addr: int, mask: int, value: int, timeout: float) -> WaitResult:
        """Have the device wait until ``reg[addr] & mask == value``, for at most ``timeout`` s.

        The device polls locally and keeps the link alive with BUSY frames, so the wait costs
        one exchange however long it lasts.
        """
        if not 0 <= timeout * 1000 < 2 ** 32:
            raise ValueError(f"wait timeout {timeout!r} s: expected 0 .. {2 ** 32 // 1000} s")
        payload = WAIT_REQUEST.pack(mask, value, round(timeout * 1000))
        answer = self._call(Op.WAIT_IRQ, addr, 0, payload, expect=WAIT_ANSWER.size,
                            busy_limit=timeout + self.timeout, accept=(Nack.WAIT_TIMEOUT,))
        word, waited_ms = WAIT_ANSWER.unpack(answer.payload)
        return WaitResult(answer.kind == Kind.ACK, word, waited_ms / 1000)

    # one exchange
    def _call(self, op: Op, addr: int = 0, arg: int = 0, payload: bytes = b"", *,
              expect: int | None = None, busy_limit: float | None = None,
              accept: tuple[Nack, ...] = ()) -> Frame:
        """Send one request and return its ACK (or a NACK listed in ``accept``)."""
        with self._lock:
            self.stats["requests"] += 1
            try:
                answer = self._exchange(op, addr, arg, payload, expect or 0,
                                        self.timeout if busy_limit is None else busy_limit)
            finally:
                self._last_use = time.monotonic()
        if answer.kind == Kind.NACK and answer.reason not in accept:
            raise TransportError(f"device refused {op.name} at {addr:#x} (arg {arg}, {len(payload)} "
                                 f"payload bytes): NACK {_reason_name(answer.reason)}"
                                 f"{': ' + answer.payload.decode('utf-8', 'replace') if answer.payload else ''}")
        if expect is not None and len(answer.payload) != expect:
            raise TransportError(f"device answered {op.name} at {addr:#x} with {len(answer.payload)} "
                                 f"payload bytes; expected {expect}")
        return answer

    def _exchange(self, op: Op, addr: int, arg: int, payload: bytes, answer_len: int,
                  busy_limit: float) -> Frame:
        self._seq = (self._seq + 1) & 0xFFFF
        seq = self._seq
        request = encode(Frame(Kind.REQUEST, op, seq, addr, arg, payload))
        span = self.reply_timeout + self.stream.byte_time * (len(request) + OVERHEAD + answer_len)
        t0 = time.monotonic()
        give_up = t0 + busy_limit
        failures = 0
        while True:
            self.stream.write(request)
            deadline = time.monotonic() + span
            verdict = None
            while verdict is None:
                item = self._next_item(deadline)
                if item is None:
                    verdict = "silence"
                elif isinstance(item, Rejection):
                    verdict = self._rejected(item, seq)
                elif item.kind == Kind.REQUEST:
                    continue
                elif item.seq != seq or item.op != op:
                    self.stats["duplicates_seen"] += 1
                elif item.kind == Kind.BUSY:
                    self.stats["busy"] += 1
                    failures = 0
                    if time.monotonic() > give_up:
                        raise LinkTimeout(f"device still busy with {op.name} at {addr:#x} after "
                                          f"{busy_limit:.3g} s")
                    deadline = time.monotonic() + span
                elif item.kind == Kind.NACK and item.reason == Nack.BAD_CRC:
                    self.stats["crc_errors"] += 1
                    verdict = "damaged"
                elif item.kind == Kind.NACK and item.reason == Nack.BUSY:
                    self.stats["device_busy"] += 1
                    verdict = "device_busy"
                else:
                    return item
            if verdict == "device_busy":
                if time.monotonic() > give_up:
                    raise LinkTimeout(f"device busy with another request for {busy_limit:.3g} s; "
                                      f"{op.name} at {addr:#x} not sent")
                time.sleep(BUSY_RETRY_DELAY)
                continue
            if verdict == "silence":
                self.stats["timeouts"] += 1
            failures += 1
            if failures > self.retries:
                raise LinkTimeout(f"no valid answer to {op.name} at {addr:#x} (seq {seq}) after "
                                  f"{failures} transmissions in {time.monotonic() - t0:.2f} s "
                                  f"(last failure: {verdict}); is the link dead?")
            self.stats["retries"] += 1

    def _rejected(self, item: Rejection, seq: int) -> str | None:
        """Count a rejection; "damaged" when it was our answer (resend now, not at the deadline)."""
        if item.reason in (Reject.NO_SYNC, Reject.STALE):
            self.stats["garbage_bytes"] += item.byte_count
        else:
            self.stats["crc_errors"] += 1
        header = item.header
        if header is not None and header.seq == seq and header.kind != Kind.REQUEST:
            return "damaged"
        return None

    def _next_item(self, deadline: float) -> Frame | Rejection | None:
        """The next decoded item, or None once ``deadline`` passes."""
        while not self._pending:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            wait = min(left, FRAME_GAP) if self._decoder.buffered else left
            data = self.stream.read(READ_CHUNK, wait)
            if data:
                self._pending.extend(self._decoder.feed(data))
            elif self._decoder.buffered and wait >= FRAME_GAP:
                self._pending.extend(self._decoder.drop_stale())
        return self._pending.popleft()


def _check_span(what: str, addr: int, nbytes: int) -> None:
    if nbytes < 0 or not 0 <= addr <= addr + nbytes <= 2 ** 32:
        raise ValueError(f"{what} of {nbytes} bytes at {addr!r}: expected a non-negative size "
                         f"within the 32-bit address space")


def _reason_name(reason: int) -> str:
    try:
        return Nack(reason).name
    except ValueError:
        return f"unknown reason {reason}"
