"""``rcstream trim``: a self-contained stream of some frames of another.

The new stream opens with the device state those frames need, synthesised from the shadow
model (labelled ``rcstream.trim``): every register block instance the stream wrote before
them, CONTROL excepted, with the words last written (SIMX first, so the precision variant
and the f32 pointers are in place), and every 64-byte burst of memory written, coalesced
into runs. The selected frames follow as recorded. Between two selected frames that are not
neighbours, the writes of the frames skipped are kept, without their reads, markers and
CONTROL writes, so that the state stays the recorded one.
"""
from __future__ import annotations

import json
import os

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader, Tx
from rchal.spec.records import MEMORY_BURST
from rchal.spec.registers import BLOCKS, CONTROL, SIMX
from .decode import apply, frame_count, frame_groups
from .select import Selection
from .shadow import Shadow

TRIM_LABEL = "rcstream.trim"
_ORDER = [SIMX] + [b for b in BLOCKS if b not in (SIMX, CONTROL)]


class _Out:
    """The new stream: its labels re-numbered as they are first used."""

    def __init__(self, path, header: bytes) -> None:
        self.w = fmt.StreamWriter(path, header)
        self.labels: dict[str, int] = {"": 0}
        self.frame = 0

    def label(self, text: str, t_ns: int) -> int:
        lid = self.labels.get(text)
        if lid is None:
            lid = self.labels[text] = len(self.labels)
            raw = text.encode()
            self.w.add(fmt.LABEL, 0, 0, t_ns, lid, len(raw), raw)
        return lid

    def tx(self, tx: Tx) -> None:
        addr = tx.addr
        if tx.kind in (fmt.FRAME_START, fmt.FRAME_END):
            addr = self.frame
            if tx.kind == fmt.FRAME_END:
                self.frame += 1
        self.w.add(tx.kind, tx.flags, self.label(tx.label, tx.t_ns), tx.t_ns, addr, tx.n, tx.data)
        if tx.kind == fmt.FRAME_END:
            self.w.end_chunk()


def state_records(shadow: Shadow, out: _Out, t_ns: int) -> int:
    """Write the registers and memory of ``shadow``; returns the bytes of memory written."""
    lid = out.label(TRIM_LABEL, t_ns)
    for b in _ORDER:
        for i in range(b.count):
            o = b.offset(i) // 4
            if shadow.reg_written[o:o + b.dwords].any():
                words = shadow.regs[o:o + b.dwords]
                out.w.add(fmt.REG_WRITE, 0, lid, t_ns, b.offset(i), b.dwords, words.tobytes())
    written = shadow.mem_written.astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], written, [0]))))
    total = 0
    for lo, hi in zip(edges[::2].tolist(), edges[1::2].tolist()):
        a, e = lo * MEMORY_BURST, min(hi * MEMORY_BURST, shadow.mem_size)
        out.w.add(fmt.MEM_WRITE, 0, lid, t_ns, a, e - a, shadow.mem[a:e].data)
        total += e - a
    return total


def trim(reader: StreamReader, selection: Selection, output: str | os.PathLike) -> dict:
    """Write the selected frames of ``reader`` as a self-contained stream; returns a summary."""
    wanted = selection.frames(frame_count(reader))
    if not wanted:
        raise ValueError(f"frame selection {selection.text!r} selects no frame of {reader.path}")
    header = dict(reader.header.values, trimmed_from=str(reader.path), trimmed_frames=wanted)
    out = _Out(output, json.dumps(header, sort_keys=True).encode())
    shadow = Shadow(reader.header["mem_size"])
    started, state_bytes, last = False, 0, max(wanted)
    control = range(CONTROL.offset(), CONTROL.offset() + 4 * CONTROL.dwords)
    for txs in frame_groups(reader):
        n = txs[0].frame
        if n > last:
            break
        if n in wanted:
            if not started:
                state_bytes = state_records(shadow, out, txs[0].t_ns)
                started = True
            for tx in txs:
                apply(shadow, tx)
                out.tx(tx)
            continue
        for tx in txs:
            apply(shadow, tx)
            if started and tx.kind == fmt.MEM_WRITE or (started and tx.kind == fmt.REG_WRITE
                                                         and tx.addr not in control):
                out.tx(tx)
    out.w.close()
    return {"frames": wanted, "state_bytes": state_bytes, "output": str(output)}
