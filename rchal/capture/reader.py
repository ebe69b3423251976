"""Reading a stream file: chunk by chunk, never the whole file at once.

``StreamReader(path)`` checks the preamble (a wrong format version names both versions) and
the header (UTF-8 JSON holding what a reader relies on: ``mem_size`` 1..4 GiB, ``info`` as 4
words, ``url`` and ``revision`` strings; a stream of another register-map revision is
refused naming both), then ``records()`` yields ``Tx`` objects in stream order. A chunk whose
checksum or length does not hold, an empty chunk, or a record no recorder writes (a length
past its chunk, text that is not UTF-8, a wait with a reached flag other than 0 / 1 or a
time that is not finite), raises ``StreamError`` naming the chunk, so nothing downstream
meets a value the format does not allow; a file that ends inside a chunk (a process killed
while writing) reads up to its last complete chunk and ``stopped`` says where. A file is
never read whole, and nothing is allocated from a size the file declares beyond those bounds.

Frames: frame 0 starts with the stream; a frame ends at its FRAME_END marker and the reads
that follow it (framebuffer read-back, counters); the next frame starts at the first write
or API call after that. ``Tx.frame`` carries the number. Records after the last FRAME_END that hold no
write stay in the last frame.
"""
from __future__ import annotations

import json
import math
import os
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from ..spec.registers import INFO
from . import format as fmt

_OPENS = (fmt.REG_WRITE, fmt.MEM_WRITE, fmt.API_CALL)
_TEXTS = (fmt.LABEL, fmt.API_CALL)
"""Record kinds whose payload is text (UTF-8, as the recorder writes it)."""


@dataclass(slots=True)
class Tx:
    """One record of a stream: a transaction, a frame marker or a label definition."""

    kind: int
    flags: int
    label: str
    t_ns: int
    addr: int
    n: int
    data: bytes
    frame: int = 0
    seq: int = 0
    label_id: int = 0
    chunk: int = 0

    @property
    def name(self) -> str:
        return fmt.KINDS[self.kind]

    def words(self) -> np.ndarray:
        """Register words of a reg_write / reg_read."""
        return np.frombuffer(self.data, dtype=np.uint32)

    def bytes_(self) -> np.ndarray:
        """Memory bytes of a mem_write / mem_read (not hashed)."""
        return np.frombuffer(self.data, dtype=np.uint8)

    @property
    def hashed(self) -> bool:
        return bool(self.flags & fmt.FLAG_HASHED)

    def wait(self) -> tuple[int, int, float, float, bool]:
        """(value, word, timeout, waited, reached) of a wait record."""
        v, w, t, waited, reached = fmt.WAIT_BODY.unpack(self.data)
        return v, w, t, waited, bool(reached)


@dataclass
class Chunk:
    seq: int
    offset: int
    raw: bytes


@dataclass
class Header:
    """The stream's header chunk."""

    values: dict
    version: int
    raw: bytes = field(repr=False, default=b"")

    def __getitem__(self, key: str):
        return self.values[key]

    def get(self, key: str, default=None):
        return self.values.get(key, default)


class StreamReader:
    """Iterates a stream file's chunks and records."""

    def __init__(self, path: str | os.PathLike, *, any_revision: bool = False) -> None:
        self.path = Path(path)
        self.stopped: str | None = None
        """None after a clean end of file, else where and why reading stopped early."""
        self.chunks_read = 0
        try:
            self.size = self.path.stat().st_size
        except OSError as e:
            raise StreamError(f"{self.path}: cannot open: {e.strerror}") from None
        with open(self.path, "rb") as f:
            pre = f.read(fmt.PREAMBLE.size)
        if len(pre) < fmt.PREAMBLE.size or pre[:8] != fmt.MAGIC:
            raise StreamError(f"{self.path}: not a command stream (no {fmt.MAGIC.decode()} preamble)")
        _, version, _, _ = fmt.PREAMBLE.unpack(pre)
        if version != fmt.FORMAT_VERSION:
            raise StreamError(f"{self.path}: stream format version {version}; this reader reads "
                              f"version {fmt.FORMAT_VERSION}")
        first = next(self.chunks(), None)
        if first is None:
            raise StreamError(f"{self.path}: no complete header chunk ({self.stopped or 'empty'})")
        try:
            values = json.loads(first.raw.decode("utf-8"))
        except ValueError:
            raise StreamError(f"{self.path}: chunk 0 (the header) is not UTF-8 JSON") from None
        problem = _header_problem(values)
        if problem:
            raise StreamError(f"{self.path}: chunk 0 (the header): {problem}")
        self.header = Header(values, version, first.raw)
        mine = fmt.map_revision()
        if not fmt.readable_revision(values.get("revision")) and not any_revision:
            raise StreamError(f"{self.path}: recorded with register map revision "
                              f"{values.get('revision')}; this rchal.spec is revision {mine}")

    def chunks(self) -> Iterator[Chunk]:
        """Every complete chunk, header first; sets ``stopped`` at a truncated tail."""
        dctx = fmt.decompressor()
        self.stopped = None
        with open(self.path, "rb") as f:
            f.seek(fmt.PREAMBLE.size)
            seq = 0
            while True:
                offset = f.tell()
                head = f.read(fmt.CHUNK.size)
                if not head:
                    return
                if len(head) < fmt.CHUNK.size:
                    self._stop(seq, offset, f"{len(head)} of the {fmt.CHUNK.size} bytes of its head")
                    return
                magic, cseq, clen, rlen, crc = fmt.CHUNK.unpack(head)
                if magic != fmt.CHUNK_MAGIC or cseq != seq:
                    raise StreamError(f"{self.path}: chunk {seq} at byte {offset} is corrupt "
                                      f"(head {head[:4]!r}, sequence {cseq})")
                comp = f.read(clen)
                if len(comp) < clen:
                    self._stop(seq, offset, f"{len(comp)} of its {clen} bytes")
                    return
                if zlib.crc32(comp) != crc:
                    raise StreamError(f"{self.path}: chunk {seq} at byte {offset} is corrupt "
                                      f"(CRC-32 {zlib.crc32(comp):#010x}, recorded {crc:#010x})")
                try:
                    raw = dctx.decompress(comp, max_output_size=rlen)
                except Exception as e:
                    raise StreamError(f"{self.path}: chunk {seq} at byte {offset} does not "
                                      f"decompress: {e}") from None
                if len(raw) != rlen:
                    raise StreamError(f"{self.path}: chunk {seq} at byte {offset} holds {len(raw)} "
                                      f"bytes, its head says {rlen}")
                if not raw:
                    raise StreamError(f"{self.path}: chunk {seq} at byte {offset} is corrupt (empty: "
                                      f"a recorder ends no chunk without a record)")
                self.chunks_read = seq + 1
                yield Chunk(seq, offset, raw)
                seq += 1

    def _stop(self, seq: int, offset: int, what: str) -> None:
        self.stopped = (f"truncated at byte {self.size}: chunk {seq} at byte {offset} is "
                        f"incomplete ({what}); read chunks 0..{seq - 1}")

    def records(self, *, labels: bool = False, markers: bool = True) -> Iterator[Tx]:
        """Every record after the header with its frame number and provenance label."""
        names = {0: ""}
        frame, ended, seq = 0, False, 0
        unpack = fmt.RECORD.unpack_from
        size = fmt.RECORD.size
        chunks = self.chunks()
        next(chunks)
        for chunk in chunks:
            raw, pos, end = chunk.raw, 0, len(chunk.raw)
            while pos < end:
                if pos + size > end:
                    raise StreamError(f"{self.path}: chunk {chunk.seq} at byte {chunk.offset} is "
                                      f"corrupt (a record head runs past its end)")
                kind, flags, lid, t_ns, addr, n = unpack(raw, pos)
                pos += size
                plen = _payload_len(kind, flags, n)
                if plen is None or pos + plen > end:
                    raise StreamError(f"{self.path}: chunk {chunk.seq} at byte {chunk.offset} is "
                                      f"corrupt (record kind {kind} with {n} at offset {pos - size})")
                data = raw[pos:pos + plen]
                pos += plen
                bad = _payload_problem(kind, data)
                if bad:
                    raise StreamError(f"{self.path}: chunk {chunk.seq} at byte {chunk.offset} is "
                                      f"corrupt (a {fmt.KINDS[kind]} record at offset {pos - plen - size} "
                                      f"{bad})")
                if kind == fmt.LABEL:
                    names[addr] = data.decode()
                    if not labels:
                        continue
                elif kind in _OPENS and ended:
                    frame += 1
                    ended = False
                elif kind == fmt.FRAME_END:
                    ended = True
                if not markers and kind in (fmt.FRAME_START, fmt.FRAME_END):
                    continue
                label = names.get(lid)
                if label is None:
                    raise StreamError(f"{self.path}: chunk {chunk.seq}: label {lid} used before "
                                      f"it is defined")
                yield Tx(kind, flags, label, t_ns, addr, n, data, frame, seq, lid, chunk.seq)
                seq += 1


def _payload_problem(kind: int, data: bytes) -> str | None:
    """What no recorder writes in a payload of ``kind`` (so export and import stay lossless)."""
    if kind in _TEXTS:
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            return "is not UTF-8"
    elif kind == fmt.WAIT:
        _, _, timeout, waited, reached = fmt.WAIT_BODY.unpack(data)
        if reached > 1 or not (math.isfinite(timeout) and math.isfinite(waited)):
            return f"has reached {reached}, timeout {timeout}, waited {waited}: expected 0 or 1 and finite times"
    return None


def _header_problem(values) -> str | None:
    """What makes a decoded header unusable (a file that is not the recorder's), or None."""
    if not isinstance(values, dict):
        return f"a JSON {type(values).__name__}, expected an object"
    mem = values.get("mem_size")
    if type(mem) is not int or not 0 < mem <= fmt.MAX_MEM_SIZE:
        return f"mem_size {mem!r}: expected an integer 1..{fmt.MAX_MEM_SIZE}"
    info = values.get("info")
    if not (isinstance(info, list) and len(info) == INFO.dwords
            and all(type(w) is int and 0 <= w <= 0xFFFFFFFF for w in info)):
        return f"info {info!r}: expected a list of {INFO.dwords} 32-bit words"
    for key in ("url", "revision"):
        if not isinstance(values.get(key), str):
            return f"{key} {values.get(key)!r}: expected a string"
    return None


def _payload_len(kind: int, flags: int, n: int) -> int | None:
    if kind in (fmt.REG_WRITE, fmt.REG_READ):
        return 4 * n
    if kind == fmt.MEM_WRITE:
        return n
    if kind == fmt.MEM_READ:
        return fmt.DIGEST_BYTES if flags & fmt.FLAG_HASHED else n
    if kind == fmt.WAIT:
        return fmt.WAIT_BODY.size
    if kind in (fmt.FRAME_START, fmt.FRAME_END):
        return 0
    if kind in (fmt.LABEL, fmt.API_CALL):
        return n
    return None


StreamError = fmt.StreamError
