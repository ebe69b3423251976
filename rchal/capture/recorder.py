"""The recorder: a Transport that forwards every call to another and writes it to a stream.

Every register write and read, memory write and read, and device-side wait goes into the
stream with a monotonic timestamp and the provenance label in force (``rchal.provenance``).
The recorder notices the frame handshake itself: a register write that sets CONTROL.start
adds a FRAME_START marker; the first read or wait after it that sees CONTROL.end adds
FRAME_END, reads the REPORT counters into the stream (labelled ``rchal.capture``: the one
transaction the recorder adds, so that a replay can show the counters beside the recorded
ones) and ends the chunk. The chunk is also ended at the first memory read after the
end (the framebuffer read-back) and at the first write of the next frame, so a killed
process leaves every completed frame readable, read-back included.
"""
from __future__ import annotations

import atexit
import json
import os
import threading
import time
import weakref
import zlib
from pathlib import Path

import numpy as np

from .. import provenance
from ..spec.registers import CONTROL, INFO, REPORT
from ..transport import ProgressCallback, Transport
from . import format as fmt

COUNTERS_LABEL = "rchal.capture"
"""The label of the REPORT read the recorder itself makes after every frame end."""
_START = CONTROL.field("start")
_END = CONTROL.field("end")
_CONTROL_WORD = CONTROL.addr("start")
assert CONTROL.addr("end") == _CONTROL_WORD


class CaptureTransport(Transport):
    """Records every transaction of ``inner`` into the stream file ``path``."""

    def __init__(self, inner: Transport, path: str | os.PathLike) -> None:
        self.inner = inner
        self.url = inner.url
        # the URL's host options: Transport declares them on the class, so __getattr__ would
        # never forward them
        self.precision, self.compat = inner.precision, inner.compat
        self.path = Path(path)
        self._lock = threading.Lock()
        self._labels: dict[tuple[str, ...], int] = {(): 0}
        self._frames = 0
        self._in_frame = False
        self._ended = False
        self._t0 = time.monotonic_ns()
        info = [int(w) for w in inner.read_regs(INFO.offset(), INFO.dwords)]
        header = {
            "format": fmt.FORMAT_VERSION, "revision": fmt.map_revision(), "url": inner.url,
            "info": info, "mem_size": int(inner.mem_size()),
            "precision": getattr(inner, "precision", None),
            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "hash_limit": fmt.HASH_LIMIT, "level": fmt.LEVEL,
        }
        self._out = fmt.StreamWriter(self.path, json.dumps(header, sort_keys=True).encode())
        if hasattr(inner, "wait_reg"):
            self.wait_reg = self._wait_reg
        self._observer = _CallObserver(weakref.ref(self))
        provenance.observe_calls(self._observer)
        atexit.register(_close_at_exit, weakref.ref(self))

    def __getattr__(self, name: str):
        # ``precision``, ``device`` and the like of the wrapped transport
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    @property
    def frames(self) -> int:
        """Frames started so far."""
        return self._frames

    # the stream
    def _label(self) -> int:
        label = provenance.current()
        lid = self._labels.get(label)
        if lid is None:
            lid = len(self._labels)
            if lid > 0xFFFF:
                raise OverflowError(f"more than 65535 provenance labels in {self.path}")
            self._labels[label] = lid
            text = provenance.label_text(label).encode()
            self._out.add(fmt.LABEL, 0, 0, self._now(), lid, len(text), text)
        return lid

    def _now(self) -> int:
        return time.monotonic_ns() - self._t0

    def _add(self, kind: int, addr: int, n: int, payload, flags: int = 0) -> None:
        self._out.add(kind, flags, self._label(), self._now(), addr, n, payload)

    def _marker(self, kind: int) -> None:
        self._out.add(kind, 0, 0, self._now(), self._frames - 1, 0)

    def _flush(self) -> None:
        self._out.end_chunk()

    def _before_write(self) -> None:
        if self._ended:
            self._flush()
            self._ended = False

    def _saw_control(self, addr: int, words: np.ndarray) -> None:
        """Mark the frame end when a read covering the CONTROL word shows ``end``."""
        i = (_CONTROL_WORD - addr) // 4
        if self._in_frame and 0 <= i < len(words) and int(words[i]) & _END.mask:
            self._in_frame = False
            self._ended = True
            self._marker(fmt.FRAME_END)
            with provenance.provenance(COUNTERS_LABEL):
                counters = self.inner.read_regs(REPORT.offset(), REPORT.dwords)
                self._add(fmt.REG_READ, REPORT.offset(), REPORT.dwords,
                          np.ascontiguousarray(counters, dtype=np.uint32).data)
            self._flush()

    # Transport
    def write_regs(self, addr: int, words: np.ndarray) -> None:
        words = np.ascontiguousarray(words, dtype=np.uint32)
        self.inner.write_regs(addr, words)
        with self._lock:
            self._before_write()
            self._add(fmt.REG_WRITE, addr, words.size, words.data)
            i = (_CONTROL_WORD - addr) // 4
            if 0 <= i < words.size and int(words[i]) & _START.mask:
                self._frames += 1
                self._in_frame = True
                self._marker(fmt.FRAME_START)

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        words = self.inner.read_regs(addr, count)
        with self._lock:
            self._add(fmt.REG_READ, addr, count, np.ascontiguousarray(words, dtype=np.uint32).data)
            self._saw_control(addr, words)
        return words

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        self.inner.write_mem(addr, data, progress)
        buf = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        with self._lock:
            self._before_write()
            self._add(fmt.MEM_WRITE, addr, buf.size, buf.data)

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        out = self.inner.read_mem(addr, nbytes, progress)
        view = np.ascontiguousarray(out).view(np.uint8).reshape(-1).data
        with self._lock:
            if nbytes > fmt.HASH_LIMIT:
                self._add(fmt.MEM_READ, addr, nbytes, fmt.digest(view), fmt.FLAG_HASHED)
            else:
                self._add(fmt.MEM_READ, addr, nbytes, view)
            if self._ended:
                self._flush()
        return out

    def _wait_reg(self, addr: int, mask: int, value: int, timeout: float):
        # an optional capability of a transport, looked up as Hal.wait_for looks it up
        wait_reg = getattr(self.inner, "wait_reg", None)
        if wait_reg is None:
            raise TypeError(f"{type(self.inner).__name__} cannot wait on the device side (no wait_reg)")
        result = wait_reg(addr, mask, value, timeout)
        with self._lock:
            self._add(fmt.WAIT, addr, mask, fmt.WAIT_BODY.pack(
                value, int(result.word), float(timeout), float(result.waited), int(bool(result.reached))))
            if result.reached and addr == _CONTROL_WORD:
                self._saw_control(addr, np.array([result.word], dtype=np.uint32))
        return result

    def mem_size(self) -> int:
        return self.inner.mem_size()

    def close(self) -> None:
        """Write what is buffered, close the file, then the wrapped transport."""
        self.finish()
        self.inner.close()

    def finish(self) -> None:
        """Write what is buffered and close the file, leaving the wrapped transport open."""
        provenance.unobserve_calls(self._observer)
        with self._lock:
            self._out.close()

    def _api_call(self, name: str, args: tuple, kwargs: dict) -> None:
        text = f"{name}({', '.join([*map(_arg, args), *(f'{k}={_arg(v)}' for k, v in kwargs.items())])})"
        raw = text.encode()
        with self._lock:
            self._before_write()
            self._add(fmt.API_CALL, 0, len(raw), raw)


class _CallObserver:
    """Forwards API calls to a recorder without keeping it alive."""

    def __init__(self, ref: "weakref.ref[CaptureTransport]") -> None:
        self.ref = ref

    def __call__(self, name: str, args: tuple, kwargs: dict) -> None:
        rec = self.ref()
        if rec is not None:
            rec._api_call(name, args, kwargs)


ARG_ITEMS = 16
"""Sequences up to this long are recorded value by value; longer ones and arrays by shape and
CRC-32, so that a diff still sees them change."""


def _arg(v) -> str:
    if isinstance(v, (bool, int, float, str, type(None))):
        return repr(v)
    if isinstance(v, (list, tuple)) and len(v) <= ARG_ITEMS and \
            all(isinstance(x, (bool, int, float)) for x in v):
        return repr(list(v))
    if isinstance(v, np.ndarray) and v.size <= ARG_ITEMS:
        return repr(v.tolist())
    try:
        a = np.ascontiguousarray(v)
        if a.dtype != object:
            return f"array{list(a.shape)} {a.dtype} crc {zlib.crc32(a.view(np.uint8).reshape(-1).data):08x}"
    except (TypeError, ValueError):
        pass
    return f"<{type(v).__name__}>"


def _close_at_exit(ref: "weakref.ref[CaptureTransport]") -> None:
    rec = ref()
    if rec is not None:
        rec.finish()
