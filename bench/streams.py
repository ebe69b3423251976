"""What command streams cost: capture overhead, decode rate, replay time, over the guide.

For each example of the Programming Guide (``--only`` to choose), at ``--size`` (800x480):
* capture: the framework's test run (3 frames) with and without ``RC_CAPTURE``, alternated
  ``--repeats`` times; ``frame`` is the median over the runs of the mean of frames 1 and 2
  (frame 0 carries the static scene and the kernel load), and the overhead is the ratio;
* decode: every frame of the captured stream decoded to register fields and typed records
  (every record's fields unpacked: ``Piece.records``), in MB/s of the stream's raw
  (uncompressed) bytes and of its file bytes; ``inflate`` is the rate of only reading the
  chunks (checksum and zstandard decompression), the floor of any decode;
* replay: the whole stream replayed on ``inproc://`` with every read compared, seconds per
  frame (frames 1 and 2) against the original run's frame time: the ratio.

    NUMBA_CACHE_DIR=... .venv/bin/python -m bench.streams [--size 800x480] [--repeats 3] [--only NAME ...]
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

from examples import EXAMPLES, example_class
from rchal.capture.reader import StreamReader
from rcstream.decode import MemItem, frame_groups, frames
from rcstream.replay import Replayer

MEASURED = (1, 2)
"""Frames whose times are compared (frame 0 also loads the kernels and the static scene)."""


def run_frames(name: str, size: tuple[int, int], capture: str | None) -> float:
    """Mean seconds of the measured frames of one test-mode run."""
    if capture:
        os.environ["RC_CAPTURE"] = capture
    try:
        run = example_class(name)(width=size[0], height=size[1]).run(out_dir=None, keep_images=False,
                                                                     log=lambda msg: None)
    finally:
        os.environ.pop("RC_CAPTURE", None)
    return statistics.mean(run.frames[i].total for i in MEASURED)


def decode_rate(path: str) -> tuple[float, float, int, int]:
    """(seconds to decode everything, seconds to only read the chunks, raw bytes, file bytes)."""
    reader = StreamReader(path)
    t0 = time.perf_counter()
    raw = sum(len(c.raw) for c in reader.chunks())
    inflate = time.perf_counter() - t0
    t0 = time.perf_counter()
    records = 0
    for frame in frames(reader):
        for item in frame.items:
            if isinstance(item, MemItem):
                for p in item.pieces:
                    records += len(p.records())
    return time.perf_counter() - t0, inflate, raw, reader.size


def replay_time(path: str) -> float:
    """Mean seconds per measured frame of a replay on inproc:// (reads compared)."""
    reader = StreamReader(path)
    rp = Replayer("inproc://", reader.header["mem_size"])
    times = {}
    try:
        for txs in frame_groups(reader):
            res = rp.frame(txs)
            if res.mismatches:
                raise AssertionError(f"{path}: replay mismatch: {res.mismatches[0].text()}")
            times[res.number] = res.seconds
    finally:
        rp.close()
    return statistics.mean(times[i] for i in MEASURED)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", default="800x480")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=None)
    a = ap.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    names = a.only or list(EXAMPLES)
    print(f"command streams at {size[0]}x{size[1]}, {a.repeats} alternated runs per example; ms per "
          f"frame = mean of frames {MEASURED}, median over runs")
    print(f"{'example':<34} {'frame':>8} {'captured':>9} {'overhead':>9} {'stream MB':>10} "
          f"{'file MB':>8} {'decode MB/s':>12} {'(file)':>7} {'inflate':>8} {'replay':>8} {'ratio':>6}")
    tot = {"plain": 0.0, "cap": 0.0, "raw": 0, "file": 0, "dec": 0.0, "inf": 0.0, "rep": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            path = os.path.join(tmp, f"{name}.rcs")
            run_frames(name, size, None)          # warm: kernels loaded for this example
            plain, cap = [], []
            for _ in range(a.repeats):
                plain.append(run_frames(name, size, None))
                cap.append(run_frames(name, size, path))
            p, c = statistics.median(plain), statistics.median(cap)
            dec, inf, raw, fbytes = decode_rate(path)
            rep = replay_time(path)
            print(f"{name:<34} {p * 1e3:8.1f} {c * 1e3:9.1f} {100 * (c / p - 1):8.1f}% {raw / 1e6:10.2f} "
                  f"{fbytes / 1e6:8.3f} {raw / 1e6 / dec:12.0f} {fbytes / 1e6 / dec:7.1f} {raw / 1e6 / inf:8.0f} "
                  f"{rep * 1e3:8.1f} {rep / p:6.2f}", flush=True)
            for k, v in zip(tot, (p, c, raw, fbytes, dec, inf, rep)):
                tot[k] += v
    print(f"{'all':<34} {tot['plain'] * 1e3:8.1f} {tot['cap'] * 1e3:9.1f} "
          f"{100 * (tot['cap'] / tot['plain'] - 1):8.1f}% {tot['raw'] / 1e6:10.2f} {tot['file'] / 1e6:8.3f} "
          f"{tot['raw'] / 1e6 / tot['dec']:12.0f} {tot['file'] / 1e6 / tot['dec']:7.1f} "
          f"{tot['raw'] / 1e6 / tot['inf']:8.0f} "
          f"{tot['rep'] * 1e3:8.1f} {tot['rep'] / tot['plain']:6.2f}")


if __name__ == "__main__":
    main()
