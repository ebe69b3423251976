"""``rcstream bisect``: one stream replayed on two devices, frame by frame, to the first frame
whose framebuffers differ beyond a PSNR threshold (or, with ``counters``, whose REPORT or
SIMX counters differ), and where: the box of the differing pixels and the counters apart.

The two devices are two URLs: two precision variants (``inproc://?precision=f24`` and
``inproc://?precision=f64``), two versions of the device model behind two servers, a board
and the model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rchal.capture.reader import StreamReader
from .decode import frame_count, frame_groups
from .replay import Replayer
from .select import ALL, Selection


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """Peak signal-to-noise ratio of two uint8 images in dB (inf when identical)."""
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


@dataclass
class FrameVerdict:
    number: int
    psnr: float
    box: tuple[int, int, int, int] | None      # x0, y0, x1, y1 of differing pixels
    pixels: int
    counters: dict[str, tuple[int, int]] = field(default_factory=dict)
    diverged: bool = False

    def text(self) -> str:
        where = f"; {self.pixels} pixels differ in x {self.box[0]}..{self.box[2]}, y {self.box[1]}.." \
                f"{self.box[3]}" if self.box else ""
        cnt = "; counters " + ", ".join(f"{k} {a} vs {b}" for k, (a, b) in self.counters.items()) \
            if self.counters else ""
        return f"frame {self.number}: PSNR {self.psnr:.2f} dB{where}{cnt}"


def bisect(reader: StreamReader, url_a: str, url_b: str, threshold: float = 40.0,
           counters: bool = False, selection: Selection = ALL) -> tuple[list[FrameVerdict], int | None]:
    """Verdicts of the frames replayed and the first diverging frame (None: none diverged)."""
    wanted = set(selection.frames(frame_count(reader)))
    mem = reader.header["mem_size"]
    a, b = Replayer(url_a, mem), Replayer(url_b, mem)
    verdicts: list[FrameVerdict] = []
    try:
        for txs in frame_groups(reader):
            ra, rb = a.frame(txs, compare=False), b.frame(txs, compare=False)
            if txs[0].frame not in wanted or ra.framebuffer is None or rb.framebuffer is None:
                continue
            diff = np.any(ra.framebuffer != rb.framebuffer, axis=-1)
            ys, xs = np.nonzero(diff)
            box = (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())) if xs.size else None
            apart = {k: (ra.counters[k], rb.counters.get(k)) for k in ra.counters
                     if ra.counters[k] != rb.counters.get(k)}
            v = FrameVerdict(txs[0].frame, psnr(ra.framebuffer, rb.framebuffer), box, int(xs.size), apart)
            v.diverged = v.psnr < threshold or (counters and bool(apart))
            verdicts.append(v)
            if v.diverged:
                return verdicts, v.number
    finally:
        a.close()
        b.close()
    return verdicts, None
