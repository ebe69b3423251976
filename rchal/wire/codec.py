"""Link frames on the wire: the byte layout, ``encode`` and a streaming ``Decoder``.

One frame layout serves requests (host to device) and responses (device to host); the
layout and every number here are specified in docs/link-protocol.md. The decoder is the
only place that looks at raw bytes from a link, so it is written to survive anything: it
never raises, holds at most two maximum frames of bytes, consumes input on every step, and
reports every byte it discards as a ``Rejection`` with a reason.
"""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, replace
from enum import Enum, IntEnum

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
    bytes of rejections returned + ``buffered``.
    """

    def __init__(self, max_payload: int = PAYLOAD_LIMIT) -> None:
        if not MIN_PAYLOAD <= max_payload <= PAYLOAD_LIMIT:
            raise ValueError(f"max_payload={max_payload!r}: expected {MIN_PAYLOAD}..{PAYLOAD_LIMIT}")
        self.max_payload = max_payload
        self.max_frame = OVERHEAD + max_payload
        self._buf = bytearray()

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
            self._buf += view[start:start + self.max_frame]
            self._parse(out)
        return out

    def _parse(self, out: list[Frame | Rejection]) -> None:
        buf = self._buf
        while buf:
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
                self._drop(1, Reject.BAD_HEADER_CRC, out)
                continue
            (length,) = struct.unpack_from("<I", buf, HEADER.size - 4)
            if length > self.max_payload:
                self._drop(HEADER_SIZE, Reject.TOO_LARGE, out, header)
                continue
            end = HEADER_SIZE + length
            if len(buf) < end + CRC_SIZE:
                return
            (crc,) = struct.unpack_from("<I", buf, end)
            with memoryview(buf) as whole:
                intact = zlib.crc32(whole[:end]) == crc
            if not intact:
                # Drop only the sync byte: the bytes after it may hold the next, intact frame
                # (a sender that stopped mid-frame and started again).
                self._drop(1, Reject.BAD_CRC, out, header)
                continue
            out.append(replace(header, payload=bytes(buf[HEADER_SIZE:end])))
            del buf[:end + CRC_SIZE]

    def _drop(self, n: int, reason: Reject, out: list[Frame | Rejection],
              header: Frame | None = None) -> None:
        del self._buf[:n]
        last = out[-1] if out else None
        if reason is Reject.NO_SYNC and isinstance(last, Rejection) and last.reason is Reject.NO_SYNC:
            out[-1] = Rejection(reason, last.byte_count + n)
        else:
            out.append(Rejection(reason, n, header))
