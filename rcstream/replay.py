"""Replaying a stream on a device: every write sent, every recorded read compared.

The replayer opens the device URL's transport and sends the stream's writes as recorded.
Each recorded read is read again and compared field by field (registers) or byte by byte
(memory: a framebuffer as pixels); every mismatch is reported, decoded, and replay goes on.
Reads of CONTROL while a frame runs that saw ``end`` still 0 are the driver's polling, whose
count depends on timing: they are not compared, and the read that saw the end waits on the
replayed device (its ``wait_reg`` or polling, with a timeout) before comparing. After each
frame's end the replayer reads REPORT and (on the model) the SIMX counters for the report
and reads the framebuffer the registers describe.

``precision`` (or the URL's ``?precision=``) selects a variant of the device model:
SIMX.variant is set before the first write and kept in every recorded write of that word.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rchal import open_transport
from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader, Tx
from rchal.spec.records import framebuffer_rgb
from rchal.spec.registers import CONTROL, OPTION, REPORT, SIMX, SIMX_COUNTERS, SIMX_ID, VARIANTS
from rchal.transport import Transport
from .decode import apply, frame_groups
from .regs import fields_of
from .select import ALL, Selection
from .shadow import Shadow

_END = CONTROL.field("end")
_CONTROL_WORD = CONTROL.addr("end")
_VARIANT = SIMX.field("variant")
_VARIANT_WORD = SIMX.addr("variant")
POLL_TIMEOUT = 30.0
COUNTERS = tuple(f.name for f in REPORT.fields)


@dataclass
class Mismatch:
    """A read whose replayed answer differs from the recorded one."""

    frame: int
    seq: int
    what: str
    recorded: str
    replayed: str
    label: str

    def text(self) -> str:
        return (f"frame {self.frame} #{self.seq} {self.what}: recorded {self.recorded}, "
                f"replayed {self.replayed}" + (f"  [{self.label}]" if self.label else ""))


@dataclass
class FrameResult:
    number: int
    reads: int = 0
    mismatches: list[Mismatch] = field(default_factory=list)
    framebuffer: np.ndarray | None = None
    """(H, W, 3) uint8 of the replayed framebuffer_0 at the surface size, row 0 at the top."""
    counters: dict[str, int] = field(default_factory=dict)
    recorded_counters: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    recorded_seconds: float = 0.0
    complete: bool = False


class Replayer:
    """Sends a stream's frames to one device, checking what it reads back."""

    def __init__(self, url: str, mem_size: int, precision: str | None = None,
                 transport: Transport | None = None, timeout: float = POLL_TIMEOUT) -> None:
        self.url = url
        self.transport = transport if transport is not None else open_transport(url)
        self.timeout = timeout
        have = self.transport.mem_size()
        if have < mem_size:
            self.transport.close()
            raise ValueError(f"device {url!r} has {have} bytes of memory; the stream was captured "
                             f"on one with {mem_size}")
        self.shadow = Shadow(mem_size)
        self.is_model = int(self.transport.read_regs(SIMX.offset(), 1)[0]) == SIMX_ID
        self.variant: int | None = None
        precision = precision or getattr(self.transport, "precision", None)
        if precision is not None:
            if precision not in VARIANTS:
                raise ValueError(f"precision {precision!r}: expected one of {', '.join(VARIANTS)}")
            if not self.is_model:
                raise ValueError(f"precision {precision!r}: {url} is not the device model (SIMX.id "
                                 f"does not answer)")
            self.variant = VARIANTS.index(precision)
            word = int(self.transport.read_regs(_VARIANT_WORD, 1)[0])
            self.transport.write_regs(_VARIANT_WORD, np.array([self._patch(word)], dtype=np.uint32))
        self._running = False

    def close(self) -> None:
        self.transport.close()

    def _patch(self, word: int) -> int:
        return (word & ~_VARIANT.mask) | (self.variant << _VARIANT.lsb)

    def frame(self, txs: list[Tx], compare: bool = True) -> FrameResult:
        """Replay one frame's records; ``compare`` False only sends (frames not selected)."""
        res = FrameResult(txs[0].frame)
        t0 = time.perf_counter()
        for tx in txs:
            self._one(tx, res, compare)
        res.seconds = time.perf_counter() - t0
        res.recorded_seconds = (txs[-1].t_ns - txs[0].t_ns) / 1e9
        return res

    def _one(self, tx: Tx, res: FrameResult, compare: bool) -> None:
        t = self.transport
        k = tx.kind
        if k == fmt.REG_WRITE:
            words = tx.words()
            i = (_VARIANT_WORD - tx.addr) // 4
            if self.variant is not None and 0 <= i < words.size:
                words = words.copy()
                words[i] = self._patch(int(words[i]))
            t.write_regs(tx.addr, words)
            apply(self.shadow, tx)
        elif k == fmt.MEM_WRITE:
            t.write_mem(tx.addr, tx.bytes_())
            apply(self.shadow, tx)
        elif k == fmt.FRAME_START:
            self._running = True
        elif k == fmt.REG_READ:
            self._reg_read(tx, res, compare)
        elif k == fmt.MEM_READ:
            got = t.read_mem(tx.addr, tx.n)
            res.reads += 1
            if compare:
                self._compare_mem(tx, np.ascontiguousarray(got).view(np.uint8).reshape(-1), res)
        elif k == fmt.WAIT:
            value, word, timeout, _, reached = tx.wait()
            wait = getattr(t, "wait_reg", None)
            if wait is not None:
                r = wait(tx.addr, tx.n, value, timeout)
                now, got_reached = int(r.word), bool(r.reached)
            else:
                got_reached, now = self._poll(tx.addr, tx.n, value, timeout)
            res.reads += 1
            if compare and (got_reached != reached or (now & tx.n) != (word & tx.n)):
                res.mismatches.append(Mismatch(tx.frame, tx.seq, f"wait at {tx.addr:#x}",
                                               f"{'reached' if reached else 'timed out'} {word:#x}",
                                               f"{'reached' if got_reached else 'timed out'} {now:#x}",
                                               tx.label))
            if tx.addr == _CONTROL_WORD and got_reached:
                self._running = False
        elif k == fmt.FRAME_END:
            self._running = False
            res.complete = True
            self._after_end(res)

    def _poll(self, addr: int, mask: int, value: int, timeout: float) -> tuple[bool, int]:
        t0 = time.monotonic()
        delay = 0.0005
        while True:
            word = int(self.transport.read_regs(addr, 1)[0])
            if word & mask == value:
                return True, word
            if time.monotonic() - t0 > timeout:
                return False, word
            time.sleep(delay)
            delay = min(2 * delay, 0.01)

    def _reg_read(self, tx: Tx, res: FrameResult, compare: bool) -> None:
        rec = tx.words()
        i = (_CONTROL_WORD - tx.addr) // 4
        covers = 0 <= i < tx.n
        if covers and self._running:
            if not int(rec[i]) & _END.mask:
                return  # a poll before the end: timing, not compared
            reached, _ = self._poll(_CONTROL_WORD, _END.mask, _END.mask, self.timeout)
            if not reached:
                res.mismatches.append(Mismatch(tx.frame, tx.seq, "CONTROL.end", "1",
                                               f"0 after {self.timeout} s", tx.label))
            self._running = False
        got = np.asarray(self.transport.read_regs(tx.addr, tx.n), dtype=np.uint32)
        res.reads += 1
        if tx.addr == REPORT.offset():
            res.recorded_counters.update({f.field.name: f.raw for f in fields_of(tx.addr, rec)})
        if not compare or np.array_equal(got, rec):
            return
        mine = fields_of(tx.addr, rec)
        theirs = fields_of(tx.addr, got)
        for a, b in zip(mine, theirs):
            if a.raw != b.raw:
                res.mismatches.append(Mismatch(tx.frame, tx.seq, a.key, _val(a), _val(b), tx.label))
        for k in np.flatnonzero(got != rec).tolist():
            if not fields_of(tx.addr + 4 * k, rec[k:k + 1]):
                res.mismatches.append(Mismatch(tx.frame, tx.seq, f"register {tx.addr + 4 * k:#07x}",
                                               f"{int(rec[k]):#x}", f"{int(got[k]):#x}", tx.label))

    def _compare_mem(self, tx: Tx, got: np.ndarray, res: FrameResult) -> None:
        if tx.hashed:
            if fmt.digest(got.data) != tx.data:
                res.mismatches.append(Mismatch(tx.frame, tx.seq, f"memory {tx.addr:#x}+{tx.n}",
                                               f"digest {tx.data.hex()[:16]}", "another digest", tx.label))
            return
        rec = tx.bytes_()
        if np.array_equal(rec, got):
            return
        region = next((r for r in self.shadow.regions() if r.base <= tx.addr < r.end), None)
        if region is not None and region.name == "framebuffer" and tx.n % 4 == 0:
            a, b = rec.view(np.uint32), got.view(np.uint32)
            bad = np.flatnonzero(a != b)
            stride = self.shadow.field(CONTROL, "fb_stride") or self.shadow.field(CONTROL, "width")
            w0 = (tx.addr - region.base) // 4 + int(bad[0])
            res.mismatches.append(Mismatch(
                tx.frame, tx.seq, f"framebuffer: {bad.size} of {a.size} pixels differ, first "
                f"({w0 % stride}, {w0 // stride})", f"{int(a[bad[0]]):#010x}", f"{int(b[bad[0]]):#010x}",
                tx.label))
            return
        bad = np.flatnonzero(rec != got)
        where = f"{region.name} at {tx.addr:#x}" if region else f"memory {tx.addr:#x}"
        res.mismatches.append(Mismatch(tx.frame, tx.seq, f"{where}: {bad.size} of {tx.n} bytes differ, "
                                       f"first at +{int(bad[0])}", f"{int(rec[bad[0]]):#04x}",
                                       f"{int(got[bad[0]]):#04x}", tx.label))

    def _after_end(self, res: FrameResult) -> None:
        t = self.transport
        res.counters = {k: int(v) for k, v in REPORT.unpack(t.read_regs(REPORT.offset(), REPORT.dwords)).items()}
        if self.is_model:
            simx = SIMX.unpack(t.read_regs(SIMX.offset(), SIMX.dwords))
            res.counters.update({k: int(simx[k]) for k in (*SIMX_COUNTERS, "error_code", "frame_count")})
        res.framebuffer = self.framebuffer()

    def framebuffer(self) -> np.ndarray | None:
        """framebuffer_0 of the replayed device as the registers describe it, (H, W, 3) uint8."""
        s = self.shadow
        fb = next((r for r in s.regions() if r.name == "framebuffer"), None)
        if fb is None or fb.size == 0:
            return None
        stride = s.field(CONTROL, "fb_stride") or s.field(CONTROL, "width")
        h = s.field(CONTROL, "height")
        raw = np.ascontiguousarray(self.transport.read_mem(fb.base, fb.size)).view(np.uint32)
        raw = raw.reshape(h, stride)[:, :s.field(CONTROL, "width")]
        return framebuffer_rgb(raw, s.field(OPTION, "rgba_mode"))


def _val(f) -> str:
    v = f.value
    return f"{f.raw:#x} ({v:.7g})" if isinstance(v, float) else f"{f.raw:#x} ({v})"


def replay(reader: StreamReader, url: str, precision: str | None = None,
           selection: Selection = ALL, count: int | None = None, timeout: float = POLL_TIMEOUT):
    """Yield a FrameResult per selected frame; frames before them are sent, not compared.

    Replay stops after the last selected frame.
    """
    from .decode import frame_count
    count = frame_count(reader) if count is None else count
    wanted = selection.frames(count)
    if not wanted:
        return
    last = max(wanted)
    rp = Replayer(url, reader.header["mem_size"], precision, timeout=timeout)
    try:
        for txs in frame_groups(reader):
            n = txs[0].frame
            res = rp.frame(txs, compare=n in wanted)
            if n in wanted:
                yield res
            if n >= last:
                break
    finally:
        rp.close()
