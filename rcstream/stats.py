"""``rcstream stats``: bytes per frame by memory region and register block, transactions per
frame, and the time each frame would take on a serial line or a USB link.

The wire time counts the link protocol's framing (``rchal.wire``): each transaction is
a request and its answer, its data cut into frames of at most the payload both ends allow,
each frame carrying ``OVERHEAD`` bytes; a serial byte takes 10 bits (8N1). It leaves out
retransmissions, keepalives and the turn-around latency: it is the floor a link can reach.
"""
from __future__ import annotations

from collections import Counter

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rchal.wire.codec import OVERHEAD
from rchal.wire.protocol import DEVICE_MAX_PAYLOAD
from .decode import MemItem, RegItem, frames
from .select import ALL, Selection

SERIAL_BAUD = 3_000_000
USB_BYTES_PER_S = 40e6
"""A USB 2.0 bulk pipe's practical rate."""


def wire_bytes(tx, payload: int = DEVICE_MAX_PAYLOAD) -> int:
    """Bytes on the link for one transaction: request and answer frames with their data."""
    def framed(n: int) -> int:
        return max(1, -(-n // payload)) * OVERHEAD + n
    if tx.kind in (fmt.REG_WRITE, fmt.MEM_WRITE):
        data = len(tx.data)
        return framed(data) + max(1, -(-data // payload)) * OVERHEAD
    if tx.kind in (fmt.REG_READ, fmt.MEM_READ):
        return OVERHEAD + framed(4 * tx.n if tx.kind == fmt.REG_READ else tx.n)
    if tx.kind == fmt.WAIT:
        return 2 * OVERHEAD + 20
    return 0


def stats(reader: StreamReader, selection: Selection = ALL, baud: int = SERIAL_BAUD,
          usb: float = USB_BYTES_PER_S) -> list[dict]:
    out = []
    for frame in frames(reader, selection):
        written: Counter = Counter()
        read: Counter = Counter()
        kinds: Counter = Counter()
        wire = 0
        for item in frame.items:
            t = item.tx
            if t.kind in (fmt.LABEL, fmt.FRAME_START, fmt.FRAME_END):
                continue
            kinds[t.name] += 1
            wire += wire_bytes(t)
            into = written if t.kind in (fmt.REG_WRITE, fmt.MEM_WRITE) else read
            if isinstance(item, RegItem):
                blocks = Counter(f.block.name for f in item.fields)
                name = blocks.most_common(1)[0][0] if blocks else "unmapped registers"
                into[name] += 4 * t.n
            elif isinstance(item, MemItem):
                for p in item.pieces:
                    into[p.name] += p.data.size
                if t.hashed:
                    into["hashed"] += t.n
        out.append({"frame": frame.number, "transactions": dict(kinds), "written": dict(written),
                    "read": dict(read), "wire_bytes": wire, "serial_s": wire * 10 / baud,
                    "usb_s": wire / usb})
    return out


def text(rows: list[dict], baud: int, usb: float) -> str:
    lines = []
    for r in rows:
        lines.append(f"frame {r['frame']}: {sum(r['transactions'].values())} transactions "
                     f"({', '.join(f'{k} {v}' for k, v in sorted(r['transactions'].items()))}); "
                     f"{r['wire_bytes']} bytes on a link: {r['serial_s']:.3f} s at {baud} baud, "
                     f"{r['usb_s'] * 1000:.2f} ms at {usb / 1e6:g} MB/s USB")
        for what in ("written", "read"):
            if r[what]:
                parts = ", ".join(f"{k} {v}" for k, v in sorted(r[what].items(), key=lambda kv: -kv[1]))
                lines.append(f"  {what:<8} {parts}")
    return "\n".join(lines)
