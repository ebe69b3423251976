"""Comparing two streams: frame by frame, by register field and by record type and index.

Timing is ignored: two streams are the same when every frame writes the same values to the
same fields and records and reads the same answers. Memory is aligned by region and record
index (``triangle[12]``), not by address, so a scene placed elsewhere still lines up; the
addresses themselves show up as CONFIG fields. API calls (``call N``, the N-th of the frame)
are compared by their text: the call and its arguments. Within a frame a key's last value counts;
CONTROL reads that saw ``end`` still 0 (the driver's polling) are left out.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Iterator

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rchal.spec.registers import CONTROL
from .decode import Frame, MemItem, RegItem, frames
from .select import ALL, Selection

_END = CONTROL.field("end")
_CONTROL_WORD = CONTROL.addr("end")


@dataclass
class Entry:
    """One field or record of a frame: its raw value, how to show it, who wrote it."""

    key: str
    group: str          # register block or memory region, for the summary
    raw: object
    shown: str
    label: str
    seq: int
    record: object = None
    order: int = 0
    """Position in the frame (the record, then the field or record within it)."""


def entries(frame: Frame, selection: Selection = ALL) -> dict[str, Entry]:
    out: dict[str, Entry] = {}

    def put(e: Entry) -> None:
        e.order = len(out)
        out.pop(e.key, None)
        out[e.key] = e

    calls = 0
    for item in frame.items:
        t = item.tx
        if t.kind == fmt.API_CALL:
            if selection.shows("api"):
                put(Entry(f"call {calls}", "api", t.data, t.data.decode(), t.label, t.seq))
            calls += 1
            continue
        read = t.kind in (fmt.REG_READ, fmt.MEM_READ)
        prefix = "read " if read else ""
        if isinstance(item, RegItem):
            if read and 0 <= (_CONTROL_WORD - t.addr) // 4 < t.n and \
                    not int(t.words()[(_CONTROL_WORD - t.addr) // 4]) & _END.mask:
                continue
            for f in item.fields:
                if selection.shows(f.block.name):
                    put(Entry(prefix + f.key, f.block.name, f.raw, f.text(), t.label, t.seq))
        elif isinstance(item, MemItem):
            if t.hashed:
                key = f"read {t.addr:#x}+{t.n}"
                put(Entry(key, "memory", t.data, f"digest {t.data.hex()[:16]}", t.label, t.seq))
            for p in item.pieces:
                if not selection.shows(p.name):
                    continue
                if read or p.region is None or p.region.record is None:
                    key = f"{prefix}{p.name} at +{p.addr - (p.region.base if p.region else 0):#x}"
                    put(Entry(key, p.name, p.data.tobytes(), f"{p.data.size} bytes", t.label, t.seq))
                    continue
                for rec, first, vals in p.records():
                    skip = (first * rec.size + p.region.base) - p.addr
                    n = len(next(iter(vals.values())))
                    rows = p.data[skip:skip + n * rec.size].reshape(n, rec.size)
                    for k in range(n):
                        key = f"{p.name}[{first + k}]"
                        put(Entry(key, p.name, rows[k].tobytes(), rec.name, t.label, t.seq, rec))
    return out


@dataclass
class Difference:
    key: str
    group: str
    a: Entry | None
    b: Entry | None

    def text(self) -> str:
        def side(e: Entry | None) -> str:
            return "absent" if e is None else f"{_show(e)}  [{e.label}]"
        a, b = self.a, self.b
        if a and b and a.record is None and isinstance(a.raw, bytes) and isinstance(b.raw, bytes) \
                and len(a.raw) == len(b.raw) and len(a.raw) % 4 == 0:
            wa, wb = np.frombuffer(a.raw, np.uint32), np.frombuffer(b.raw, np.uint32)
            bad = np.flatnonzero(wa != wb)
            return (f"{self.key}: {bad.size} of {wa.size} words differ, first word {int(bad[0])}: "
                    f"A {int(wa[bad[0]]):#010x} B {int(wb[bad[0]]):#010x}  [{a.label}] [{b.label}]")
        return f"{self.key}: A {side(a)}; B {side(b)}"

    def fields(self) -> list[str]:
        """The differing fields of two records (empty for registers)."""
        a, b = self.a, self.b
        if a is None or b is None or a.record is None or a.record is not b.record:
            return []
        rec = a.record
        va = rec.unpack(np.frombuffer(a.raw, np.uint32))
        vb = rec.unpack(np.frombuffer(b.raw, np.uint32))
        return [f"{self.key}.{n}: A {float(va[n][0]):.7g} B {float(vb[n][0]):.7g}"
                for n in va if rec.raw(np.frombuffer(a.raw, np.uint32), n)[0] !=
                rec.raw(np.frombuffer(b.raw, np.uint32), n)[0]]


def _show(e: Entry) -> str:
    if e.record is not None:
        return f"{e.shown} {e.raw.hex()}"
    return e.shown.split(" = ", 1)[-1] if " = " in e.shown else e.shown


@dataclass
class FrameDiff:
    number: int
    differences: list[Difference] = field(default_factory=list)
    only: str | None = None     # "A" or "B" when the frame exists in one stream only

    @property
    def same(self) -> bool:
        return not self.differences and self.only is None

    def summary(self) -> dict[str, int]:
        return dict(Counter(d.group for d in self.differences))


def compare(a: dict[str, Entry], b: dict[str, Entry], number: int) -> FrameDiff:
    out = FrameDiff(number)
    for key in a.keys() | b.keys():
        ea, eb = a.get(key), b.get(key)
        if ea is None or eb is None or ea.raw != eb.raw:
            out.differences.append(Difference(key, (ea or eb).group, ea, eb))
    out.differences.sort(key=lambda d: (d.a.order if d.a else 1 << 62, d.b.order if d.b else 1 << 62))
    return out


def diff(ra: StreamReader, rb: StreamReader, selection: Selection = ALL) -> Iterator[FrameDiff]:
    """A FrameDiff per frame of either stream (selection applied to both)."""
    fa, fb = frames(ra, selection), frames(rb, selection)
    while True:
        a, b = next(fa, None), next(fb, None)
        if a is None and b is None:
            return
        if a is None or b is None:
            yield FrameDiff((a or b).number, only="A" if b is None else "B")
            continue
        yield compare(entries(a, selection), entries(b, selection), a.number)
