"""Random device programs: random memory images and register values through the HAL, every
frame must end, in bounded time, with an error code of the table (or none).

``python -m fuzz.programs --frames N [--workers W] [--seed S]`` runs N programs split over W
processes (worker k runs the sequence of seed S + k) and prints the error codes met, the
slowest frame and the rate; it exits 1 at the first broken guarantee, naming the seed and
the frame. ``make soak`` runs it at scale (SOAK_PROGRAMS); ``make test`` runs the first
frames of one sequence (tests/rcdevice_sim/test_fuzz.py).

Small memories (256 KiB) and 16x16 frames keep it fast. Images are random words with a
bias towards small values, so that node, list and primitive indices often land inside
memory and the walk goes deep before it meets something malformed; registers are random
words over every block the frame latches. A frame over FRAME_LIMIT_S is timed once more:
numba compiles a variant's kernels in the first frame that needs them.
"""
from __future__ import annotations

import argparse
import multiprocessing
import sys
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from rchal.hal import Hal
from rchal.spec.registers import AST, CONFIG, CONTROL, LIGHT, MATERIAL, OPTION, SIMX, SIMX_ERRORS
from rchal.transports.inproc import InprocTransport
from rcdevice_sim.device import Device

MEM = 256 << 10
SEED = 20261214
FRAME_LIMIT_S = 2.0
FIRST_ROWS = (0, 0, 0, 0, 1, 16, 0, 0xFFFF)
"""SIMX.first_row values the programs cycle through (0: one board)."""


@dataclass
class Outcome:
    """What a run of programs met."""

    frames: int = 0
    codes: Counter = field(default_factory=Counter)
    worst_s: float = 0.0
    seconds: float = 0.0

    def merge(self, other: "Outcome") -> None:
        self.frames += other.frames
        self.codes.update(other.codes)
        self.worst_s = max(self.worst_s, other.worst_s)


def _words(rng, n, small):
    w = rng.integers(0, 2 ** 32, size=n, dtype=np.uint64).astype(np.uint32)
    mask = rng.random(n) < small
    w[mask] = rng.integers(0, 64, size=int(mask.sum())).astype(np.uint32)
    return w


def _structured(rng):
    """An image that is mostly a valid small scene: leaves and inner nodes with small indices."""
    words = _words(rng, MEM // 4, 0.6)
    n_nodes = int(rng.integers(1, 64))
    axis = rng.integers(0, 5, size=n_nodes)
    number = rng.integers(0, 6, size=n_nodes)
    index = rng.integers(0, 80, size=n_nodes)
    w0 = (number | (index & 0xFF) << 24).astype(np.uint32)
    w1 = ((index >> 8) | (axis << 16)).astype(np.uint32)
    words[0:2 * n_nodes:2] = w0
    words[1:2 * n_nodes:2] = w1
    words[0x1000 // 4:0x1000 // 4 + 256] = rng.integers(0, 40, size=256)  # list entries
    return words


def _program(rng, hal: Hal, i: int) -> np.ndarray:
    """Write frame ``i``'s random image and registers; returns its CONTROL words (start set)."""
    image = _structured(rng) if i % 2 else _words(rng, MEM // 4, 0.3)
    hal.write_mem(0, image)
    cfg = dict(node=0, primitive=int(rng.integers(0, 8)) * 0x2000, list=0x1000,
               transmit=int(rng.choice([0x3000] * 8 + [MEM - 8, MEM + 64])), primitive_info=0x8000,
               texture=int(rng.integers(0, 4)) * 0x1000, framebuffer_0=0x30000,
               framebuffer_1=0x30000)
    if i % 7 == 0:
        cfg = {k: int(v) for k, v in zip(cfg, _words(rng, len(cfg), 0.5))}
    hal.write_block(CONFIG, cfg)
    hal.write_block(AST, _words(rng, AST.dwords, 0.5) if i % 5 == 0 else
                    AST.pack(dict(def_list_num=int(rng.integers(1, 3)), root_index=0,
                                  min_x=-1e3, min_y=-1e3, min_z=-1e3, max_x=1e3, max_y=1e3, max_z=1e3)))
    hal.write_block(OPTION, _words(rng, OPTION.dwords, 0.3))
    for k in range(int(rng.integers(1, 3))):
        hal.write_block(LIGHT, _words(rng, LIGHT.dwords, 0.3), k)
    for m in list(rng.integers(0, 512, size=3)) + list(rng.integers(0, 64, size=3)):
        mw = _words(rng, MATERIAL.dwords, 0.4)
        if rng.random() > 0.1:
            mw[14:16] &= 0x7FFFFFFF   # most texture words disabled
        hal.write_block(MATERIAL, mw, int(m))
    hal.write32(SIMX.addr("variant"), int(rng.choice([0] * 16 + [1, 1, 2, 3])))
    hal.write32(SIMX.addr("watchdog"), int(rng.choice([0, 1, 100, 5000])))
    hal.write32(SIMX.addr("error_code"), 0xFF)
    # the band's first row of several boards, from the frame number: the random sequence
    # stays the one the tests' counts were taken from
    hal.write32(SIMX.addr("first_row"), FIRST_ROWS[(i // 3) % len(FIRST_ROWS)])
    ctl = _words(rng, CONTROL.dwords, 0.2)
    if i % 4:
        ctl = CONTROL.pack(dict(width=int(rng.integers(1, 17)), height=int(rng.integers(1, 17)),
                                fb_stride=16, pixel_size_x=float(rng.normal()) * 0.1,
                                pixel_size_y=float(rng.normal()) * 0.1), base=ctl)
    ctl[CONTROL.field("start").word] |= 1 << CONTROL.field("start").lsb
    return ctl


def run(frames: int, seed: int = SEED) -> Outcome:
    """The first ``frames`` programs of ``seed``'s sequence; AssertionError names a broken one."""
    rng = np.random.default_rng(seed)
    hal = Hal(InprocTransport(Device(memory_bytes=MEM)))
    out = Outcome()
    t_start = time.perf_counter()
    for i in range(frames):
        ctl = _program(rng, hal, i)
        t = time.perf_counter()
        hal.write_block(CONTROL, ctl)
        dt = time.perf_counter() - t
        if dt > FRAME_LIMIT_S:
            t = time.perf_counter()
            hal.write_block(CONTROL, ctl)
            dt = time.perf_counter() - t
        assert dt < FRAME_LIMIT_S, f"seed {seed} frame {i}: {dt:.2f} s (limit {FRAME_LIMIT_S} s)"
        assert hal.read_field(CONTROL, "end") == 1, f"seed {seed} frame {i}: CONTROL.end not set"
        code = int(hal.read_field(SIMX, "error_code"))
        assert code in SIMX_ERRORS, f"seed {seed} frame {i}: error code {code} not in the table"
        out.codes[code] += 1
        out.worst_s = max(out.worst_s, dt)
        out.frames += 1
    out.seconds = time.perf_counter() - t_start
    return out


def _worker(args: tuple[int, int]) -> Outcome:
    return run(*args)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m fuzz.programs", description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=20_000, help="programs in all (default 20000)")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument("--seed", type=int, default=SEED, help=f"seed of worker 0 (default {SEED})")
    a = p.parse_args(argv)
    shares = [a.frames // a.workers + (k < a.frames % a.workers) for k in range(a.workers)]
    t0 = time.perf_counter()
    total = Outcome()
    try:
        with multiprocessing.get_context("spawn").Pool(a.workers) as pool:
            for outcome in pool.imap_unordered(_worker, [(n, a.seed + k) for k, n in enumerate(shares)]):
                total.merge(outcome)
    except AssertionError as e:
        print(f"python -m fuzz.programs: {e}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    codes = "; ".join(f"{c} ({SIMX_ERRORS[c]}) {n}" for c, n in sorted(total.codes.items()))
    print(f"{total.frames} programs over {a.workers} workers (seeds {a.seed}..{a.seed + a.workers - 1}) "
          f"in {wall:.0f} s ({total.frames / wall:.0f}/s): every frame ended; slowest frame "
          f"{total.worst_s * 1e3:.0f} ms; error codes: {codes}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
