"""Fuzz target: the command-stream decoder (rchal.capture.reader and rcstream's decode, check
and info), which reads files that users keep, share and send in bug reports.

Random bytes almost never pass a chunk's CRC-32 and zstandard frame, so the input is cut into
the parts of a stream file and most parts are wrapped as the format says: byte 0 picks the
preamble (valid, or the next 16 bytes as they are), the header (the recorder's own JSON with
a fuzzed memory size, or fuzzed JSON bytes) and how the rest is cut into chunks; each chunk
is a control byte (valid chunk of raw bytes / valid chunk of well-formed records built from
the bytes / wrong CRC / raw bytes / truncated here) and its length, so
the record parser, the frame grouping, the shadow memory model, the text and record
renderers and the JSON Lines export all see fuzzed records. The file is written to one temporary path per process.

Checked on every input: opening and reading raise nothing but ``StreamError`` (a ValueError
naming the file and the chunk); every record that comes out has a payload of the length its
kind says; the decode of every frame renders to text; the checker's findings are strings; a
stream that reads to its end exports to JSON Lines and imports back to the same records.
"""
from __future__ import annotations

import json
import os
import struct
import tempfile
import zlib

from rchal.capture import format as fmt
from rchal.capture.reader import StreamError, StreamReader
from rchal.spec.registers import INFO
from rcstream import jsonl
from rcstream.check import check as check_stream
from rcstream.decode import frames
from rcstream.info import summary, text

_PATH, _JSONL, _BACK = (os.path.join(tempfile.gettempdir(), f"rcsdk-fuzz-stream-{os.getpid()}{ext}")
                        for ext in (".rcs", ".jsonl", "-back.rcs"))
_CCTX = fmt.compressor()


def _header(mem_word: int) -> bytes:
    """The recorder's header with the current register-map revision and a fuzzed memory size."""
    values = {"format": fmt.FORMAT_VERSION, "revision": fmt.map_revision(), "url": "inproc://",
              "info": [int(w) for w in INFO.reset_words()], "mem_size": mem_word << 8,
              "precision": None, "created": "2026-12-23T00:00:00Z", "hash_limit": fmt.HASH_LIMIT,
              "level": fmt.LEVEL}
    return json.dumps(values, sort_keys=True).encode()


def _chunk(seq: int, raw: bytes, good_crc: bool = True) -> bytes:
    comp = _CCTX.compress(raw)
    crc = zlib.crc32(comp) ^ (0 if good_crc else 1)
    return fmt.CHUNK.pack(fmt.CHUNK_MAGIC, seq, len(comp), len(raw), crc) + comp


def build(data: bytes) -> bytes:
    """A stream file from the fuzzer's bytes (the layout of the module docstring)."""
    if len(data) < 6:
        return data
    control, pos = data[0], 1
    out = bytearray()
    if control & 1:
        out += fmt.preamble()
    else:
        out += data[pos:pos + fmt.PREAMBLE.size]
        pos += fmt.PREAMBLE.size
    if control & 2:
        mem_word = struct.unpack_from("<I", data.ljust(pos + 4, b"\0"), pos)[0]
        out += _chunk(0, _header(mem_word))
        pos += 4
    else:
        n = data[pos] if pos < len(data) else 0
        out += _chunk(0, data[pos + 1:pos + 1 + n])
        pos += 1 + n
    seq = 1
    while pos + 3 <= len(data):
        kind = data[pos]
        n = struct.unpack_from("<H", data, pos + 1)[0]
        body = data[pos + 3:pos + 3 + n]
        pos += 3 + n
        if kind % 8 < 3:
            out += _chunk(seq, body)
        elif kind % 8 < 5:
            out += _chunk(seq, _records(body))
        elif kind % 8 == 5:
            out += _chunk(seq, body, good_crc=False)
        elif kind % 8 == 6:
            out += body
        else:
            out += _chunk(seq, body)[:max(1, len(body) // 2)]
            break
        seq += 1
    return bytes(out)


_HEAD = struct.Struct("<BBHIH")
"""A record in the fuzzer's short form: kind, flags, label id, address, count."""


def _records(body: bytes) -> bytes:
    """Well-formed records from ``body``: each short head is widened to a RECORD head and takes
    the payload its kind needs from the bytes that follow (zero-padded at the end)."""
    out = bytearray()
    pos = 0
    while pos + _HEAD.size <= len(body):
        kind, flags, label, addr, n = _HEAD.unpack_from(body, pos)
        pos += _HEAD.size
        kind = 1 + kind % len(fmt.KINDS)
        flags &= fmt.FLAG_HASHED
        label %= 4
        n %= 512
        plen = {fmt.REG_WRITE: 4 * n, fmt.REG_READ: 4 * n, fmt.WAIT: fmt.WAIT_BODY.size,
                fmt.FRAME_START: 0, fmt.FRAME_END: 0}.get(kind, n)
        if kind == fmt.MEM_READ and flags:
            plen = fmt.DIGEST_BYTES
        payload = body[pos:pos + plen].ljust(plen, b"\0")
        pos += plen
        out += fmt.RECORD.pack(kind, flags, label, 0, addr, n) + payload
    return bytes(out)


def check(data: bytes) -> None:
    with open(_PATH, "wb") as f:
        f.write(build(data))
    try:
        reader = StreamReader(_PATH)
        for frame in frames(reader):
            for item in frame.items:
                lines = item.lines(True)
                assert all(isinstance(line, str) for line in lines)
        for tx in StreamReader(_PATH).records(labels=True):
            assert len(tx.data) == _expected_len(tx), (tx.kind, tx.n, len(tx.data))
        assert isinstance(text(summary(StreamReader(_PATH))), str)
        assert all(isinstance(f.text(), str) for f in check_stream(StreamReader(_PATH)))
        jsonl.export(StreamReader(_PATH), _JSONL)
    except StreamError:
        return
    # an export of a stream that reads to its end imports back to the same records
    jsonl.import_(_JSONL, _BACK)
    assert [_key(t) for t in StreamReader(_BACK).records(labels=True)] == \
        [_key(t) for t in StreamReader(_PATH).records(labels=True)]


def _key(tx) -> tuple:
    return tx.kind, tx.flags, tx.label_id, tx.t_ns, tx.addr, tx.n, tx.data


def _expected_len(tx) -> int:
    if tx.kind in (fmt.REG_WRITE, fmt.REG_READ):
        return 4 * tx.n
    if tx.kind == fmt.MEM_READ and tx.hashed:
        return fmt.DIGEST_BYTES
    if tx.kind == fmt.WAIT:
        return fmt.WAIT_BODY.size
    if tx.kind in (fmt.FRAME_START, fmt.FRAME_END):
        return 0
    return tx.n
