"""``rcstream check``: static checks of a stream with its decoded context.

Rules (each finding names its rule, frame, record number and the values):

- ``read-only``: a read-only field written with a value other than its reset value (the
  device ignores it; the DDK writes whole blocks, so the reset value is expected there);
- ``reserved``: a written word has bits set that no field covers, or no block covers it;
- ``range``: a field out of the range HARDWARE.md gives (``RANGES``);
- ``unwritten``: a frame started while a register it reads was never written;
- ``unmapped``: a memory write outside every region the registers in force describe;
- ``overlap``: two regions overlap;
- ``reference``: a record refers past what was written (kd child or leaf list range, list
  entry primitive, AST or group-box root, material index);
- ``read-unwritten``: a memory read of bytes never written (the framebuffer excepted);
- ``sparse``: the node, list or primitive records up to the last one written span more than
  SPARSE_FACTOR times the bytes written there (plus SPARSE_SLACK): the ``reference`` rule is
  not applied to that frame, so the work and memory of a check stay proportional to the
  bytes the stream holds (a 300-byte stream writing one burst at 3 GiB once asked for 7 GiB).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rchal.spec.records import (AXIS_LEAF, KD_NODE, LIST_ENTRY, MATERIAL_COUNT, MEMORY_BURST,
                                PRIM_TYPE_GROUP, TRIANGLE)
from rchal.spec.registers import AST, CONFIG, CONTROL, LIGHT, OPTION, RO, VARIANTS
from .decode import MemItem, RegItem, frames
from .regs import reserved_bits
from .select import ALL, Selection
from .shadow import Region, Shadow

RANGES = {
    ("CONTROL", "width"): (1, 2048), ("CONTROL", "height"): (1, 2048),
    ("OPTION", "light_number"): (1, 8), ("OPTION", "ray_bounce"): (0, 14),
    ("AST", "def_list_num"): (1, 2), ("LIGHT", "type"): (0, 2),
    ("SIMX", "variant"): (0, len(VARIANTS) - 1),
}
"""Field ranges from HARDWARE.md sections 2.3-2.7 (and the SIMX variants)."""
SPARSE_FACTOR = 4
SPARSE_SLACK = 1 << 20
"""A region's records are decoded for the ``reference`` rule while their span is at most
SPARSE_FACTOR x the bytes written in it + SPARSE_SLACK bytes."""

REQUIRED = {CONFIG: ("node", "primitive", "list", "transmit", "primitive_info", "framebuffer_0"),
            CONTROL: ("width", "height", "fb_stride"), OPTION: ("light_number", "eye_x"),
            AST: ("def_list_num", "root_index", "min_dist")}
"""Registers every frame reads."""


@dataclass
class Finding:
    rule: str
    frame: int
    seq: int
    message: str

    def text(self) -> str:
        return f"frame {self.frame} #{self.seq} {self.rule}: {self.message}"


def check(reader: StreamReader, selection: Selection = ALL) -> Iterator[Finding]:
    shadow = Shadow(reader.header["mem_size"])
    for frame in frames(reader, selection, shadow=shadow):
        yield from _frame(frame, shadow)


def _frame(frame, shadow: Shadow) -> Iterator[Finding]:
    n = frame.number
    for item in frame.items:
        t = item.tx
        if isinstance(item, RegItem) and t.kind == fmt.REG_WRITE:
            for f in item.fields:
                if f.field.access == RO and f.raw != f.field.reset:
                    yield Finding("read-only", n, t.seq, f"{f.text()} (read-only, reset {f.field.reset:#x})")
                lo_hi = RANGES.get((f.block.name, f.field.name))
                if lo_hi and not lo_hi[0] <= f.raw <= lo_hi[1]:
                    yield Finding("range", n, t.seq, f"{f.text()}: expected {lo_hi[0]}..{lo_hi[1]}")
            for k, w in enumerate(t.words().tolist()):
                bad = reserved_bits(t.addr + 4 * k, w)
                if bad:
                    yield Finding("reserved", n, t.seq, f"word {t.addr + 4 * k:#07x} = {w:#x} sets "
                                  f"reserved bits {bad:#x}")
        elif isinstance(item, MemItem):
            if t.kind == fmt.MEM_WRITE:
                for p in item.pieces:
                    if p.region is None:
                        yield Finding("unmapped", n, t.seq, f"memory write {p.addr:#x}+{p.data.size} "
                                      f"outside every region  [{t.label}]")
            elif not t.hashed:
                for p in item.pieces:
                    if p.name != "framebuffer" and not _all_written(shadow, p.addr, p.data.size):
                        yield Finding("read-unwritten", n, t.seq, f"memory read {p.addr:#x}+{p.data.size} "
                                      f"({p.name}) covers bytes never written")
        elif t.kind == fmt.FRAME_START:
            yield from _at_start(n, t.seq, shadow, frame.regions)


def _all_written(shadow: Shadow, addr: int, n: int) -> bool:
    return bool(shadow.mem_written[addr // MEMORY_BURST:-(-(addr + n) // MEMORY_BURST)].all())


def _written_records(shadow: Shadow, r: Region) -> tuple[int, int]:
    """(records of ``r`` up to the last written 64-byte burst inside it, bytes written in it)."""
    g = shadow.mem_written[r.base // MEMORY_BURST:-(-r.end // MEMORY_BURST)]
    hit = np.flatnonzero(g)
    if hit.size == 0:
        return 0, 0
    end = min(r.end, (r.base // MEMORY_BURST + int(hit[-1]) + 1) * MEMORY_BURST)
    return (end - r.base) // r.record.size, MEMORY_BURST * hit.size


def _at_start(n: int, seq: int, shadow: Shadow, regions: list[Region]) -> Iterator[Finding]:
    for block, names in REQUIRED.items():
        for name in names:
            if not shadow.written(block, name):
                yield Finding("unwritten", n, seq, f"frame started with {block.name}.{name} never written")
    for i in range(min(shadow.field(OPTION, "light_number"), LIGHT.count)):
        if not shadow.written(LIGHT, "type", i):
            yield Finding("unwritten", n, seq, f"frame started with LIGHT[{i}] never written "
                          f"(OPTION.light_number = {shadow.field(OPTION, 'light_number')})")
    for a, b in zip(regions, regions[1:]):
        if b.base < a.end and a.size and b.size:
            yield Finding("overlap", n, seq, f"{a.name} at {a.base:#x}+{a.size:#x} ({a.owner}) overlaps "
                          f"{b.name} at {b.base:#x} ({b.owner})")
    by = {r.name: r for r in regions}
    written = {k: _written_records(shadow, by[k]) for k in ("node", "list", "primitive") if k in by}
    if not all(k in written for k in ("node", "list", "primitive")):
        return
    for k, (count, nbytes) in written.items():
        span = count * by[k].record.size
        if span > SPARSE_FACTOR * nbytes + SPARSE_SLACK:
            yield Finding("sparse", n, seq, f"{k} records up to {by[k].base + span:#x} span {span} bytes "
                          f"of which {nbytes} were written: the reference rule is skipped for this frame")
            return
    nn, nl, np_ = (written[k][0] for k in ("node", "list", "primitive"))
    nodes = KD_NODE.unpack(shadow.mem[by["node"].base:by["node"].base + 8 * nn].view(np.uint32))
    leaf = nodes["axis"] == AXIS_LEAF
    for idx in np.flatnonzero(~leaf & (nodes["index"] >= nn))[:10].tolist():
        yield Finding("reference", n, seq, f"kd_node[{idx}] right child {int(nodes['index'][idx])} "
                      f"past the {nn} nodes written")
    over = leaf & (nodes["index"].astype(np.int64) + nodes["number"] > nl)
    for idx in np.flatnonzero(over)[:10].tolist():
        yield Finding("reference", n, seq, f"kd_node[{idx}] leaf list {int(nodes['index'][idx])}+"
                      f"{int(nodes['number'][idx])} past the {nl} list entries written")
    lst = LIST_ENTRY.unpack(shadow.mem[by["list"].base:by["list"].base + 4 * nl].view(np.uint32))["primitive"]
    used = _referenced_list(nodes, leaf, nl)
    for idx in np.flatnonzero(used & (lst >= np_))[:10].tolist():
        yield Finding("reference", n, seq, f"list_entry[{idx}] primitive {int(lst[idx])} past the "
                      f"{np_} primitives written")
    root = shadow.field(AST, "root_index")
    if root >= nn:
        yield Finding("reference", n, seq, f"AST.root_index {root} past the {nn} nodes written")
    prims = shadow.mem[by["primitive"].base:by["primitive"].base + 32 * np_].view(np.uint32)
    kind = TRIANGLE.raw(prims, "type")
    mats = TRIANGLE.raw(prims, "mat_index")
    for idx in np.flatnonzero((kind != PRIM_TYPE_GROUP) & (mats >= MATERIAL_COUNT))[:10].tolist():
        yield Finding("reference", n, seq, f"triangle[{idx}] material {int(mats[idx])}: expected < {MATERIAL_COUNT}")


def _referenced_list(nodes: dict, leaf: np.ndarray, nl: int) -> np.ndarray:
    """Which list entries some leaf refers to (a count of the leaves' ranges open at each
    entry: +1 at a range's first entry, -1 past its last, summed)."""
    first = np.minimum(nodes["index"][leaf].astype(np.int64), nl)
    stop = np.minimum(first + nodes["number"][leaf].astype(np.int64), nl)
    edges = np.zeros(nl + 1, dtype=np.int64)
    np.add.at(edges, first, 1)
    np.add.at(edges, stop, -1)
    return np.cumsum(edges[:nl]) > 0
