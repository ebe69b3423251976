"""The command-stream file: a preamble, then checksummed zstandard chunks of records.

    preamble   8s magic "RCSTREAM", u16 format version, u16 0, u32 0
    chunk      4s "RCCK", u32 sequence number (0, 1, ...), u32 compressed length,
               u32 raw length, u32 CRC-32 of the compressed bytes; the zstandard frame
    chunk 0    the header: UTF-8 JSON (url, device INFO words, memory size, register map
               revision, precision, creation time, the memory-read hash limit)
    chunk 1..  records, each a ``RECORD`` head and its payload; no record straddles chunks

A record head is (kind u8, flags u8, label id u16, time ns u64, addr u32, n u32); what
``addr``, ``n`` and the payload mean depends on the kind (``KINDS``). Label ids refer to
LABEL records earlier in the stream (0: no label). The recorder ends a chunk at every frame
end, so a crash loses at most the frame in progress. All integers are little-endian.
"""
from __future__ import annotations

import functools
import hashlib
import struct
from typing import BinaryIO

try:
    import zstandard
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("command streams need the zstandard package: pip install 'rcsdk[streams]'") from e

from ..spec.records import RECORDS
from ..spec.registers import BLOCKS

MAGIC = b"RCSTREAM"
FORMAT_VERSION = 1
PREAMBLE = struct.Struct("<8sHHI")
CHUNK_MAGIC = b"RCCK"
CHUNK = struct.Struct("<4sIIII")
RECORD = struct.Struct("<BBHQII")
WAIT_BODY = struct.Struct("<IIddB")
"""WAIT payload: awaited value, the word last read, timeout s, seconds waited, reached."""

REG_WRITE, REG_READ, MEM_WRITE, MEM_READ, WAIT, FRAME_START, FRAME_END, LABEL, API_CALL = range(1, 10)
KINDS = {
    REG_WRITE: "reg_write",      # addr: register byte address; n: words; payload: the words
    REG_READ: "reg_read",        # the same, payload: the words the device returned
    MEM_WRITE: "mem_write",      # addr: device byte address; n: bytes; payload: the bytes
    MEM_READ: "mem_read",        # the same, payload: the bytes returned, or (FLAG_HASHED) their BLAKE2b-256
    WAIT: "wait",                # addr: register; n: mask; payload: WAIT_BODY
    FRAME_START: "frame_start",  # addr: frame number; after the CONTROL write with start set
    FRAME_END: "frame_end",      # addr: frame number; after the read or wait that saw CONTROL.end
    LABEL: "label",              # addr: label id; n: bytes; payload: the label, UTF-8
    API_CALL: "api_call",        # n: bytes; payload: the rc* call and its arguments, UTF-8
}
KIND_BY_NAME = {v: k for k, v in KINDS.items()}
FLAG_HASHED = 1
HASH_LIMIT = 64 << 20
"""Memory reads longer than this many bytes are kept as their BLAKE2b-256 digest."""
DIGEST_BYTES = 32
MAX_MEM_SIZE = 1 << 32
"""The largest device memory a header may declare: every device address is a 32-bit word."""
CHUNK_LIMIT = 8 << 20
"""Raw bytes after which the recorder ends a chunk even within a frame."""
LEVEL = 1
"""zstandard compression level of the recorder's chunks (kept in the header: an import
compresses at the level the stream was made with). Level 1 compresses an 800x480
framebuffer read-back in about half the time of level 3, for 2% more bytes."""


class StreamError(ValueError):
    """A stream file that cannot be read: the message names what and where."""


def digest(data: bytes | memoryview) -> bytes:
    return hashlib.blake2b(data, digest_size=DIGEST_BYTES).digest()


@functools.cache
def map_revision() -> str:
    """The register map and record layouts of ``rchal.spec`` as a short digest.

    Every layout property (block bases, sizes, field positions, kinds, access, resets; record
    sizes and field bits) goes in, docs do not: a stream records the revision it was made
    with, and a reader refuses a stream of another revision. Computed once per process (the
    spec's blocks and records are frozen dataclasses in tuples): every reader that opens a
    stream asks, and the digest of some 4,000 reprs took 0.7 ms, most of the time the
    fuzzers' corpus replay spent per case.
    """
    h = hashlib.sha256()
    for b in BLOCKS:
        h.update(repr((b.name, b.base, b.dwords, b.count, b.stride)).encode())
        for f in b.fields:
            h.update(repr((f.name, f.offset, f.lsb, f.width, f.kind, f.access, f.reset)).encode())
    for r in RECORDS:
        h.update(repr((r.name, r.size, sorted(r.constant.items()))).encode())
        for rf in r.fields:
            h.update(repr((rf.name, rf.bit, rf.width, rf.kind)).encode())
    return h.hexdigest()[:12]


COMPATIBLE_REVISIONS = {
    "f6fbf75f5ddc": "the map before SIMX version 2, which added clock_mhz and first_row in SIMX "
                    "words no earlier driver wrote; every other block, field and record is as it was",
}
"""Earlier revisions the current map extends without moving anything: a stream of one reads
and replays the same under it (its reads of the new fields are the device's counters' kind,
free in comparisons)."""


def readable_revision(revision: object) -> bool:
    """True for the current revision and the earlier ones it is compatible with."""
    return revision == map_revision() or revision in COMPATIBLE_REVISIONS


def preamble(version: int = FORMAT_VERSION) -> bytes:
    return PREAMBLE.pack(MAGIC, version, 0, 0)


def compressor(level: int = LEVEL) -> "zstandard.ZstdCompressor":
    return zstandard.ZstdCompressor(level=level)


def decompressor() -> "zstandard.ZstdDecompressor":
    return zstandard.ZstdDecompressor()


def chunk_bytes(seq: int, raw: bytes | bytearray, cctx: "zstandard.ZstdCompressor") -> bytes:
    """One chunk: its head and ``raw`` compressed."""
    import zlib
    comp = cctx.compress(raw)
    return CHUNK.pack(CHUNK_MAGIC, seq, len(comp), len(raw), zlib.crc32(comp)) + comp


class StreamWriter:
    """Writes a stream file: the preamble, the header chunk, then records in chunks.

    ``add`` buffers one record; ``end_chunk`` compresses and writes what is buffered and
    flushes the file (the recorder calls it at every frame end); a chunk also ends when the
    buffer passes ``CHUNK_LIMIT``.
    """

    def __init__(self, path, header: bytes, version: int = FORMAT_VERSION, level: int = LEVEL) -> None:
        self._cctx = compressor(level)
        self._file: BinaryIO | None = open(path, "wb")
        self._file.write(preamble(version))
        self._buf = bytearray(header)
        self.seq = 0
        self.end_chunk()

    @property
    def closed(self) -> bool:
        return self._file is None

    def add(self, kind: int, flags: int, label: int, t_ns: int, addr: int, n: int, payload=b"") -> None:
        self._buf += RECORD.pack(kind, flags, label, t_ns, addr, n)
        self._buf += payload
        if len(self._buf) >= CHUNK_LIMIT:
            self.end_chunk()

    def end_chunk(self) -> None:
        if not self._buf or self._file is None:
            return
        self._file.write(chunk_bytes(self.seq, self._buf, self._cctx))
        self._file.flush()
        self.seq += 1
        self._buf = bytearray()

    def close(self) -> None:
        if self._file is not None:
            self.end_chunk()
            self._file.close()
            self._file = None
