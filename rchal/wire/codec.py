"""Link frames on the wire: the byte layout, ``encode`` and a streaming ``Decoder``.

One frame layout serves requests (host to device) and responses (device to host); the
layout and every number here are specified in docs/link-protocol.md. The decoder is the
only place that looks at raw bytes from a link, so it is written to survive anything: it
never raises, holds at most two maximum frames of bytes, consumes input on every step, and
reports every byte it discards as a ``Rejection`` with a reason. Its work per byte is bounded
on every input (false magics, forged headers, nested near-frames): false candidates are
checked in bulk, and the payload CRCs it computes are bounded by a credit earned per byte.
"""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, replace
from enum import Enum, IntEnum

import numpy as np
from numba import njit

MAGIC = b"RL"
"""First two bytes of every frame ("RayCore Link")."""
VERSION = 1
"""Protocol version this module speaks."""

HEADER = struct.Struct("<2sBBBBHIII")
"""magic, version, kind, opcode, reason, seq, addr, arg, payload length (20 bytes)."""
HEADER_SIZE = HEADER.size + 4
"""Header fields plus the header CRC32."""
CRC_SIZE = 4
OVERHEAD = HEADER_SIZE + CRC_SIZE
"""Bytes a frame adds to its payload."""

MIN_PAYLOAD = 256
"""Payload every device and host must accept; a register block always fits in one frame."""
PAYLOAD_LIMIT = 65536
"""Largest payload the protocol allows; bounds every buffer."""
FRAME_GAP = 0.1
"""Seconds of silence after which a receiver abandons a partial frame (Decoder.drop_stale)."""
CRC_CREDIT = 4
"""Payload-CRC bytes the decoder may compute per byte fed before a damaged frame is dropped
whole instead of rescanned from its second byte (bounds nested near-frames)."""


class Kind(IntEnum):
    """What a frame is."""

    REQUEST = 0
    ACK = 1
    NACK = 2
    BUSY = 3


class Op(IntEnum):
    """Request opcodes (responses echo the opcode they answer)."""

    REG_WRITE = 1
    REG_WRITE_BURST = 2
    REG_READ = 3
    MEM_WRITE = 4
    MEM_READ = 5
    WAIT_IRQ = 6
    RESET = 7
    INFO = 8
    AUTH = 9   # the token challenge, before INFO (docs/link-protocol.md, section 8)
    PING = 10  # a host's keepalive while idle; answered without touching the device


class Nack(IntEnum):
    """Reason codes a NACK carries."""

    NONE = 0
    BAD_CRC = 1
    BAD_OPCODE = 2
    BAD_LENGTH = 3
    TOO_LARGE = 4
    BUSY = 5
    DEVICE_ERROR = 6
    BAD_VERSION = 7
    UNSUPPORTED = 8
    WAIT_TIMEOUT = 9
    IN_USE = 10
    HANDSHAKE = 11      # a request other than AUTH or INFO before the handshake
    AUTH_REQUIRED = 12  # the server requires a token and the host sent none
    AUTH_FAILED = 13    # a wrong proof of the token, or a token the server does not take


@dataclass(frozen=True)
class Frame:
    """One decoded or to-be-encoded frame.

    ``kind``, ``op`` and ``reason`` are plain ints on decode (an unknown opcode is the
    server's to answer, not the decoder's to reject); the enums above compare equal to them.
    """

    kind: int
    op: int
    seq: int
    addr: int = 0
    arg: int = 0
    payload: bytes = b""
    reason: int = 0
    version: int = VERSION

    @property
    def wire_size(self) -> int:
        return OVERHEAD + len(self.payload)


class Reject(str, Enum):
    """Why the decoder discarded bytes."""

    NO_SYNC = "no_sync"                # bytes before (or without) a magic
    BAD_HEADER_CRC = "bad_header_crc"  # a magic whose header CRC fails: false sync or corruption
    TOO_LARGE = "too_large"            # authentic header announcing more than the decoder accepts
    BAD_CRC = "bad_crc"                # authentic header, payload CRC fails
    STALE = "stale"                    # a partial frame abandoned after a silence (drop_stale)


@dataclass(frozen=True)
class Rejection:
    """``byte_count`` bytes discarded for ``reason``.

    ``header`` is the frame's header (empty payload) when the header CRC held, so the
    receiver knows which request was damaged and can NACK it by sequence number.
    """

    reason: Reject
    byte_count: int
    header: Frame | None = None


def _check_field(name: str, value: int, bits: int) -> None:
    if not 0 <= value < (1 << bits):
        raise ValueError(f"frame field {name}={value!r}: expected an unsigned {bits}-bit integer")


def encode(frame: Frame) -> bytes:
    """The wire bytes of ``frame``; ValueError names a field that does not fit."""
    for name, bits in (("version", 8), ("kind", 8), ("op", 8), ("reason", 8), ("seq", 16),
                       ("addr", 32), ("arg", 32)):
        _check_field(name, int(getattr(frame, name)), bits)
    if len(frame.payload) > PAYLOAD_LIMIT:
        raise ValueError(f"frame payload of {len(frame.payload)} bytes: expected at most {PAYLOAD_LIMIT}")
    fields = HEADER.pack(MAGIC, frame.version, frame.kind, frame.op, frame.reason, frame.seq,
                         frame.addr, frame.arg, len(frame.payload))
    header = fields + struct.pack("<I", zlib.crc32(fields))
    crc = zlib.crc32(frame.payload, zlib.crc32(header))
    return b"".join((header, frame.payload, struct.pack("<I", crc)))


class Decoder:
    """Turns a byte stream into frames and rejections, incrementally.

    ``max_payload`` bounds what it accepts; the internal buffer never exceeds twice the
    largest frame. The byte accounting is exact: bytes fed = bytes of frames returned +
    bytes of rejections returned + ``buffered``. ``work`` counts what decoding cost: the
    ``parses`` (one per piece fed or stale byte dropped), their ``steps`` (Python-level
    iterations), header ``candidates`` checked in bulk and ``crc_bytes`` of payload CRCs;
    ``work_bound`` states the limits every input stays within.
    """

    def __init__(self, max_payload: int = PAYLOAD_LIMIT) -> None:
        if not MIN_PAYLOAD <= max_payload <= PAYLOAD_LIMIT:
            raise ValueError(f"max_payload={max_payload!r}: expected {MIN_PAYLOAD}..{PAYLOAD_LIMIT}")
        self.max_payload = max_payload
        self.max_frame = OVERHEAD + max_payload
        self._buf = bytearray()
        self._credit = 0
        self.work = dict.fromkeys(("parses", "steps", "candidates", "crc_bytes"), 0)

    @property
    def buffered(self) -> int:
        """Bytes held waiting for the rest of a frame."""
        return len(self._buf)

    def drop_stale(self) -> list[Frame | Rejection]:
        """Give up on the partial frame held, returning any complete frames found behind it.

        A sender writes a frame without pauses, so a partial frame followed by silence was
        cut short (a host that went away mid-frame). Without this, its announced length would
        swallow the next sender's first frames. Receivers call it after FRAME_GAP of silence;
        the buffer is empty afterwards.
        """
        out: list[Frame | Rejection] = []
        while self._buf:
            self._drop(1, Reject.STALE, out, self._authentic_header())
            self._parse(out)
        return out

    def _authentic_header(self) -> Frame | None:
        """The header at the start of the buffer, if it is complete and its CRC holds."""
        buf = self._buf
        if len(buf) < HEADER_SIZE or not buf.startswith(MAGIC):
            return None
        fields = bytes(buf[:HEADER.size])
        if zlib.crc32(fields) != struct.unpack_from("<I", buf, HEADER.size)[0]:
            return None
        _, version, kind, op, reason, seq, addr, arg, _ = HEADER.unpack(fields)
        return Frame(kind, op, seq, addr, arg, b"", reason, version)

    def feed(self, data: bytes) -> list[Frame | Rejection]:
        """Frames and rejections completed by ``data``, in stream order."""
        out: list[Frame | Rejection] = []
        view = memoryview(data).cast("B")
        for start in range(0, len(view), self.max_frame):
            piece = view[start:start + self.max_frame]
            self._credit = min(self._credit + CRC_CREDIT * len(piece), 2 * CRC_CREDIT * self.max_frame)
            self._buf += piece
            self._parse(out)
        return out

    def _parse(self, out: list[Frame | Rejection]) -> None:
        buf = self._buf
        self.work["parses"] += 1
        while buf:
            self.work["steps"] += 1
            pos = buf.find(MAGIC)
            if pos < 0:
                keep = 1 if buf[-1] == MAGIC[0] else 0  # may be the first half of a magic
                if len(buf) > keep:
                    self._drop(len(buf) - keep, Reject.NO_SYNC, out)
                return
            if pos:
                self._drop(pos, Reject.NO_SYNC, out)
            if len(buf) < HEADER_SIZE:
                return
            header = self._authentic_header()
            if header is None:
                self._drop(self._next_candidate(), Reject.BAD_HEADER_CRC, out)
                continue
            (length,) = struct.unpack_from("<I", buf, HEADER.size - 4)
            if length > self.max_payload:
                self._drop(HEADER_SIZE, Reject.TOO_LARGE, out, header)
                continue
            end = HEADER_SIZE + length
            if len(buf) < end + CRC_SIZE:
                return
            (crc,) = struct.unpack_from("<I", buf, end)
            self.work["crc_bytes"] += end
            self._credit -= end
            with memoryview(buf) as whole:
                intact = zlib.crc32(whole[:end]) == crc
            if not intact:
                # Drop only the sync byte: the bytes after it may hold the next, intact frame
                # (a sender that stopped mid-frame and started again), unless the credit for
                # such rescans is spent (nested forged frames): then the whole frame goes.
                self._drop(1 if self._credit >= 0 else end + CRC_SIZE, Reject.BAD_CRC, out, header)
                continue
            out.append(replace(header, payload=bytes(buf[HEADER_SIZE:end])))
            del buf[:end + CRC_SIZE]

    def _next_candidate(self) -> int:
        """Offset (> 0) of the next magic whose header may be authentic or is still incomplete,
        or of the end of the buffer (less a trailing first half of a magic) if there is none.

        The buffer starts with a false magic; the candidates behind it are checked by one
        compiled scan (``_scan_headers``), so a stream of false magics ("RLRL...") costs
        tens of nanoseconds per magic, not a Python step each.
        """
        arr = np.frombuffer(self._buf, dtype=np.uint8)
        try:
            offset, checked = _scan_headers(arr, 1, _CRC_TABLE)
        finally:
            del arr  # release the export before the buffer is resized
        self.work["candidates"] += checked
        return offset

    def _drop(self, n: int, reason: Reject, out: list[Frame | Rejection],
              header: Frame | None = None) -> None:
        del self._buf[:n]
        last = out[-1] if out else None
        if reason in _MERGED and isinstance(last, Rejection) and last.reason is reason and last.header is None:
            out[-1] = Rejection(reason, last.byte_count + n)
        else:
            out.append(Rejection(reason, n, header))


_MERGED = (Reject.NO_SYNC, Reject.BAD_HEADER_CRC)
"""Rejections without a header that consecutive drops add up into one."""


def prepare() -> None:
    """Compile (or load from numba's cache) the decoder's bulk scan now, so that the first
    false magic on a live link does not pause its reader for the compile (about a second)."""
    writable = np.frombuffer(bytearray(MAGIC * HEADER_SIZE), dtype=np.uint8)  # the type _next_candidate passes
    _scan_headers(writable, 1, _CRC_TABLE)


def work_bound(fed: int, parses: int) -> dict[str, int]:
    """Upper bounds of ``Decoder.work`` after ``fed`` bytes in ``parses`` parse calls.

    A step drops at least one byte or ends a parse; a step dropping a single byte is either
    a bulk skip of false magics (followed by a step that drops a whole header or frame) or
    a damaged frame's sync byte (paid for by at least 28 bytes of CRC credit), so steps are
    at most a third of the bytes. Each magic is checked in bulk at most once, and every
    payload CRC is paid for by the credit (CRC_CREDIT per byte) or by the bytes it consumes.
    """
    return {"steps": fed // 3 + 2 * parses, "candidates": fed // 2, "crc_bytes": (CRC_CREDIT + 1) * fed}


def _crc_table() -> np.ndarray:
    """The byte table of the reflected CRC32 that zlib.crc32 computes (polynomial 0xEDB88320)."""
    table = np.empty(256, dtype=np.uint32)
    for b in range(256):
        c = b
        for _ in range(8):
            c = (c >> 1) ^ 0xEDB88320 if c & 1 else c >> 1
        table[b] = c
    return table


_CRC_TABLE = _crc_table()


@njit(cache=True, nogil=True)
def _scan_headers(buf, start, table):
    """(offset, candidates checked): the first magic at or after ``start`` whose header CRC
    holds or whose header is incomplete, else the end of ``buf`` less a trailing "R"."""
    n = buf.shape[0]
    checked = 0
    for p in range(start, n - 1):
        if buf[p] != 0x52 or buf[p + 1] != 0x4C:
            continue
        if p + 24 > n:
            return p, checked
        checked += 1
        crc = np.uint32(0xFFFFFFFF)
        for i in range(p, p + 20):
            crc = table[(crc ^ buf[i]) & 0xFF] ^ (crc >> 8)
        crc ^= np.uint32(0xFFFFFFFF)
        stored = (np.uint32(buf[p + 20]) | (np.uint32(buf[p + 21]) << 8) | (np.uint32(buf[p + 22]) << 16)
                  | (np.uint32(buf[p + 23]) << 24))
        if crc == stored:
            return p, checked
    if n and buf[n - 1] == 0x52:
        return n - 1, checked
    return n, checked
