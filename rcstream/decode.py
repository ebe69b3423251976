"""Decoding a stream frame by frame into typed items: register fields and memory records.

A frame's memory writes are attributed to regions with the registers in force when the
frame starts (CONFIG is written after the buffers it points at, so the layout at the START
write is the one the device reads); reads and writes after the start use the layout then.

    for frame in frames(reader, selection):        # Frame(number, items)
        for item in frame.items:                   # RegItem / MemItem / Item (markers, waits)
            print(item.text(records=True))
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader, Tx
from rchal.spec.numformats import f24_decode
from rchal.spec.records import AXIS_LEAF, FRAMEBUFFER_PACKING, GROUP_BOX, GROUP_BOX_F32, KD_NODE, \
    PRIM_TYPE_GROUP, TRIANGLE, TRIANGLE_F32, Record
from rchal.spec.registers import OPTION
from .regs import FieldValue, block_span, fields_of
from .select import ALL, Selection
from .shadow import Region, Shadow, locate
from .texture import texture_lines


@dataclass
class Piece:
    """The part of one memory transaction that falls in one region (or in none)."""

    region: Region | None
    addr: int
    data: np.ndarray   # the bytes (uint8)

    @property
    def name(self) -> str:
        return self.region.name if self.region is not None else "unmapped"

    @property
    def first(self) -> int:
        """Index of the first record (or word) the piece touches."""
        return (self.addr - self.region.base) // self.unit if self.region else 0

    @property
    def unit(self) -> int:
        return self.region.record.size if self.region and self.region.record else 4

    @property
    def count(self) -> int:
        return -(-(self.addr + self.data.size - self.region.base) // self.unit) - self.first \
            if self.region else self.data.size

    def records(self) -> list[tuple[Record, int, dict[str, np.ndarray]]]:
        """(record type, first index, field arrays) of every whole record in the piece."""
        rec = self.region.record if self.region else None
        if rec is None:
            return []
        skip = (-(self.addr - self.region.base)) % rec.size
        first = (self.addr + skip - self.region.base) // rec.size
        n = (self.data.size - skip) // rec.size
        if n <= 0:
            return []
        words = self.data[skip:skip + n * rec.size].view(np.uint32).reshape(n, rec.dwords)
        if rec in (TRIANGLE, TRIANGLE_F32):
            box = GROUP_BOX if rec is TRIANGLE else GROUP_BOX_F32
            kind = rec.raw(words, "type")
            groups = kind == PRIM_TYPE_GROUP
            if groups.any():
                out = []
                for is_group, lo, hi in _runs(groups):
                    out.append((box if is_group else rec, first + lo, (box if is_group else rec).unpack(words[lo:hi])))
                return out
        return [(rec, first, rec.unpack(words))]


def _runs(flags: np.ndarray):
    edges = np.flatnonzero(np.diff(flags.astype(np.int8))) + 1
    bounds = [0, *edges.tolist(), flags.size]
    return [(bool(flags[a]), a, b) for a, b in zip(bounds, bounds[1:])]


@dataclass
class Item:
    """One record of the stream, decoded."""

    tx: Tx

    def head(self) -> str:
        t = self.tx
        label = f"  [{t.label}]" if t.label else ""
        if t.kind == fmt.WAIT:
            v, w, timeout, waited, reached = t.wait()
            return (f"#{t.seq} wait {block_span(t.addr, 1)} & {t.n:#x} == {v:#x}: "
                    f"{'reached' if reached else 'timed out'} after {waited:.4g} s (word {w:#x}){label}")
        if t.kind == fmt.API_CALL:
            return f"#{t.seq} {t.data.decode()}{label}"
        return f"#{t.seq} {t.name} {t.addr}{label}"

    def lines(self, records: bool = False, show=lambda name: True) -> list[str]:
        return [self.head()]


@dataclass
class RegItem(Item):
    fields: list[FieldValue] = field(default_factory=list)

    def head(self) -> str:
        t = self.tx
        label = f"  [{t.label}]" if t.label else ""
        return f"#{t.seq} {t.name} {block_span(t.addr, t.n)} ({t.n} words at {t.addr:#07x}){label}"

    def lines(self, records: bool = False, show=lambda name: True) -> list[str]:
        return [self.head(), *("    " + f.text() for f in self.fields)]


@dataclass
class MemItem(Item):
    pieces: list[Piece] = field(default_factory=list)
    rgba_mode: int = 0

    def head(self) -> str:
        t = self.tx
        label = f"  [{t.label}]" if t.label else ""
        where = ", ".join(_piece_span(p) for p in self.pieces) or ("hashed" if t.hashed else "")
        return f"#{t.seq} {t.name} {t.addr:#010x} +{t.n} B {where}{label}"

    def lines(self, records: bool = False, show=lambda name: True) -> list[str]:
        out = [self.head()]
        if records:
            for p in self.pieces:
                if show(p.name) or (p.region and show(p.region.record.name if p.region.record else p.name)):
                    out.extend("    " + line for line in piece_lines(p, self.rgba_mode))
        return out


def _piece_span(p: Piece) -> str:
    if p.region is None:
        return f"unmapped {p.addr:#x}+{p.data.size}"
    unit = "" if p.region.record else " words"
    return f"{p.name}[{p.first}..{p.first + p.count - 1}]{unit}"


def piece_lines(p: Piece, rgba_mode: int = 0) -> list[str]:
    """One line per record (or word) of a piece."""
    if p.region is None:
        return []
    if p.region.record is not None:
        out = []
        for rec, first, vals in p.records():
            names = list(vals)
            cols = [vals[n] for n in names]
            for k in range(len(cols[0])):
                text = " ".join(f"{n}={_num(c[k])}" for n, c in zip(names, cols))
                out.append(f"{rec.name}[{first + k}] {text}{_meaning(rec, vals, k)}")
        return out
    skip = (-(p.addr - p.region.base)) % 4
    words = p.data[skip:skip + (p.data.size - skip) // 4 * 4].view(np.uint32)
    first = (p.addr + skip - p.region.base) // 4
    if p.name == "framebuffer":
        shifts = FRAMEBUFFER_PACKING[rgba_mode]
        return [f"framebuffer word {first + k} = {int(w):#010x} (r {(w >> shifts[0]) & 255}, "
                f"g {(w >> shifts[1]) & 255}, b {(w >> shifts[2]) & 255})" for k, w in enumerate(words)]
    if p.name == "texture" and p.region.texture is not None:
        return texture_lines(words, first, *p.region.texture)
    return [f"{p.name} word {first + k} = {int(w):#010x} ({float(np.uint32(w).view(np.float32)):.7g})"
            for k, w in enumerate(words)]


def _num(v) -> str:
    return f"{float(v):.6g}" if isinstance(v, (float, np.floating)) else str(int(v))


def _meaning(rec: Record, vals: dict, k: int) -> str:
    if rec is KD_NODE:
        axis = int(vals["axis"][k])
        if axis == AXIS_LEAF:
            return f"  (leaf: {int(vals['number'][k])} primitives from list {int(vals['index'][k])})"
        if axis > AXIS_LEAF:
            return f"  (axis {axis}: not a node, expected 0..{AXIS_LEAF})"
        return (f"  (split {'xyz'[axis]} at {f24_decode(int(vals['number'][k])):.6g}, "
                f"right child {int(vals['index'][k])})")
    return ""


@dataclass
class Frame:
    number: int
    items: list[Item]
    regions: list[Region]
    complete: bool


def decode_tx(tx: Tx, regions: list[Region], rgba_mode: int = 0) -> Item:
    if tx.kind in (fmt.REG_WRITE, fmt.REG_READ):
        return RegItem(tx, fields_of(tx.addr, tx.words()))
    if tx.kind in (fmt.MEM_WRITE, fmt.MEM_READ):
        if tx.hashed:
            return MemItem(tx, [], rgba_mode)
        data = tx.bytes_()
        return MemItem(tx, [Piece(r, a, data[a - tx.addr:a - tx.addr + n]) for r, a, n in
                            locate(regions, tx.addr, tx.n)], rgba_mode)
    return Item(tx)


def frame_groups(reader: StreamReader) -> Iterator[list[Tx]]:
    """The stream's transactions grouped by frame, one frame in memory at a time."""
    current: list[Tx] = []
    for tx in reader.records():
        if current and tx.frame != current[0].frame:
            yield current
            current = []
        current.append(tx)
    if current:
        yield current


def frames(reader: StreamReader, selection: Selection = ALL, shadow: Shadow | None = None,
           count: int | None = None) -> Iterator[Frame]:
    """The selected frames, decoded; the shadow follows every frame, selected or not."""
    shadow = shadow if shadow is not None else Shadow(reader.header["mem_size"])
    if count is None and selection.needs_count:
        count = frame_count(reader)   # a pass over the stream only for 'last'
    for txs in frame_groups(reader):
        number = txs[0].frame
        if not selection.wants(number, count):
            apply_all(shadow, txs)
            continue
        at_start = None
        for tx in txs:
            apply(shadow, tx)
            if tx.kind == fmt.FRAME_START and at_start is None:
                at_start = (shadow.regions(), shadow.field(OPTION, "rgba_mode"))
        after = (shadow.regions(), shadow.field(OPTION, "rgba_mode"))
        started = False
        items = []
        for tx in txs:
            started = started or tx.kind == fmt.FRAME_START
            regions, mode = at_start if at_start is not None and not started else after
            items.append(decode_tx(tx, regions, mode))
        yield Frame(number, items, (at_start or after)[0], any(t.kind == fmt.FRAME_END for t in txs))


def apply(shadow: Shadow, tx: Tx) -> None:
    if tx.kind == fmt.REG_WRITE:
        shadow.write_regs(tx.addr, tx.words())
    elif tx.kind == fmt.MEM_WRITE:
        shadow.write_mem(tx.addr, tx.bytes_())


def apply_all(shadow: Shadow, txs: list[Tx]) -> None:
    for tx in txs:
        apply(shadow, tx)


def frame_count(reader: StreamReader) -> int:
    """Frames in the stream (the last one possibly without its end)."""
    last = -1
    for tx in reader.records():
        last = tx.frame
    return last + 1
