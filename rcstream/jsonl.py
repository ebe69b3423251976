"""The lossless JSON Lines form of a stream: one line per record, chunk boundaries kept.

Line 1 holds the format version and the header chunk's JSON text verbatim; a line
``{"chunk": N}`` opens chunk N; every other line is one record with its kind, flags, label
id, time, addr and n, and its payload by kind: register ``words`` (integers), memory
``data`` (base64) or ``digest`` (hex, a hashed read), a wait's outcome, the ``text`` of a
label or an API call.
``prov`` is the label text, for people (import ignores it). Import re-encodes every record
and compresses every chunk as the recorder does, so the bytes come out the same.
"""
from __future__ import annotations

import base64
import json
import os
from pathlib import Path

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamError, StreamReader

JSONL_ID = "rcstream-jsonl"


def export(reader: StreamReader, out: str | os.PathLike) -> int:
    """Write ``reader``'s stream as JSON Lines; returns the number of records."""
    n = 0
    with open(out, "w") as f:
        f.write(json.dumps({"type": JSONL_ID, "format": reader.header.version,
                            "header": reader.header.raw.decode()}) + "\n")
        chunk = 0
        for tx in reader.records(labels=True):
            if tx.chunk != chunk:
                chunk = tx.chunk
                f.write(json.dumps({"chunk": chunk}) + "\n")
            f.write(json.dumps(_record(tx)) + "\n")
            n += 1
    if reader.stopped:
        raise StreamError(f"{reader.path}: exported up to the last complete chunk; {reader.stopped}")
    return n


def _record(tx) -> dict:
    d = {"kind": tx.name, "flags": tx.flags, "label": tx.label_id, "prov": tx.label,
         "t": tx.t_ns, "addr": tx.addr, "n": tx.n}
    if tx.kind in (fmt.REG_WRITE, fmt.REG_READ):
        d["words"] = tx.words().tolist()
    elif tx.kind in (fmt.MEM_WRITE, fmt.MEM_READ):
        if tx.hashed:
            d["digest"] = tx.data.hex()
        else:
            d["data"] = base64.b64encode(tx.data).decode()
    elif tx.kind == fmt.WAIT:
        d.update(zip(("value", "word", "timeout", "waited", "reached"), tx.wait()))
    elif tx.kind in (fmt.LABEL, fmt.API_CALL):
        d["text"] = tx.data.decode()
    return d


def _payload(d: dict) -> bytes:
    kind = fmt.KIND_BY_NAME[d["kind"]]
    if kind in (fmt.REG_WRITE, fmt.REG_READ):
        return np.array(d["words"], dtype=np.uint32).tobytes()
    if kind in (fmt.MEM_WRITE, fmt.MEM_READ):
        return bytes.fromhex(d["digest"]) if "digest" in d else base64.b64decode(d["data"])
    if kind == fmt.WAIT:
        return fmt.WAIT_BODY.pack(d["value"], d["word"], d["timeout"], d["waited"], int(d["reached"]))
    if kind in (fmt.LABEL, fmt.API_CALL):
        return d["text"].encode()
    return b""


def import_(src: str | os.PathLike, out: str | os.PathLike) -> int:
    """Write the stream a JSON Lines export describes; returns the number of records."""
    src = Path(src)
    with open(src) as f:
        try:
            head = json.loads(f.readline())
        except ValueError:
            raise StreamError(f"{src}: line 1 is not JSON") from None
        if not isinstance(head, dict) or head.get("type") != JSONL_ID:
            raise StreamError(f"{src}: not an rcstream JSON Lines export (line 1 has no "
                              f"\"type\": \"{JSONL_ID}\")")
        level = json.loads(head["header"]).get("level", fmt.LEVEL)
        o = fmt.StreamWriter(out, head["header"].encode(), head["format"], level)
        try:
            n = _records(f, o, src)
        finally:
            o.close()
    return n


def _records(f, o: "fmt.StreamWriter", src: Path) -> int:
    """Add every record line after line 1 to ``o``; returns how many."""
    n = 0
    for lineno, line in enumerate(f, 2):
        where = f"{src}:{lineno}"
        try:
            d = json.loads(line)
            if "chunk" in d:
                o.end_chunk()
                if d["chunk"] != o.seq:
                    raise StreamError(f"{where}: chunk {d['chunk']}, expected {o.seq}")
                continue
            o.add(fmt.KIND_BY_NAME[d["kind"]], d["flags"], d["label"], d["t"], d["addr"], d["n"],
                  _payload(d))
        except StreamError:
            raise
        except (KeyError, ValueError, TypeError) as e:
            raise StreamError(f"{where}: not a stream record ({type(e).__name__}: {e})") from None
        n += 1
    return n
