"""``rcstream info``: what a stream holds, in one pass over it."""
from __future__ import annotations

from collections import Counter

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rchal.spec.registers import INFO
import numpy as np


def summary(reader: StreamReader) -> dict:
    """Version, device INFO, URL, frames, transactions by kind, bytes and duration."""
    kinds: Counter = Counter()
    payload = 0
    frames, last_t, complete = 0, 0, 0
    for tx in reader.records():
        kinds[tx.name] += 1
        payload += len(tx.data)
        frames = tx.frame + 1
        last_t = tx.t_ns
        complete += tx.kind == fmt.FRAME_END
    h = reader.header
    markers = {"frame_start", "frame_end"}
    return {
        "path": str(reader.path), "format": h.version, "revision": h["revision"], "url": h["url"],
        "created": h.get("created"), "precision": h.get("precision"), "mem_size": h["mem_size"],
        "info": {k: int(v) for k, v in INFO.unpack(np.array(h["info"], dtype=np.uint32)).items()},
        "frames": frames, "frames_complete": complete,
        "transactions": sum(v for k, v in kinds.items() if k not in markers),
        "by_kind": dict(sorted(kinds.items())), "payload_bytes": payload, "file_bytes": reader.size,
        "chunks": reader.chunks_read, "duration_s": last_t / 1e9, "stopped": reader.stopped,
    }


def text(s: dict) -> str:
    info = ", ".join(f"{k} {v:#x}" if k == "magic_code" else f"{k} {v}" for k, v in s["info"].items())
    kinds = ", ".join(f"{k} {v}" for k, v in s["by_kind"].items())
    lines = [
        f"{s['path']}: stream format {s['format']}, register map {s['revision']}",
        f"  device  {s['url']}  ({info}; {s['mem_size'] >> 20} MiB)",
        f"  frames  {s['frames']} ({s['frames_complete']} complete)",
        f"  records {s['transactions']} transactions: {kinds}",
        f"  bytes   {s['payload_bytes']} of payload in {s['file_bytes']} bytes of file, {s['chunks']} chunks",
        f"  time    {s['duration_s']:.3f} s, captured {s['created']}",
    ]
    if s["stopped"]:
        lines.append(f"  stopped {s['stopped']}")
    return "\n".join(lines)
