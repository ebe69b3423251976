"""What a second kernel thread gives a compute-bound numba loop on this machine, now.

The boards' speed-ups (bench/boards.py) are bounded by it: two boards of one thread each
can gain no more than the two vCPUs give together at that moment. ``scaling()`` times the
same loop of independent floating-point work (no memory traffic, no shared data) on 1 and on
``n`` threads, best of ``repeat`` runs each, and returns their ratio; bench/boards.py prints
it with every round.

``--drift N`` shows the other way this machine moves: N contexts of the Cornell box on one
board of 1 thread, each frame's render time, and between contexts the loop's time on one
thread. The loop touches no memory and stays within a few per cent while the frames of one
context move between two levels tens of per cent apart for seconds at a time (the host's
shared cache and memory, which other guests use too: docs/performance.md).

    .venv/bin/python -m bench.cores [--threads 2] [--repeat 5] [--drift N]
"""
from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from numba import njit, prange

WORK = 1 << 22
"""Iterations of the loop: about 0.1 s on one thread of this machine."""


@njit(cache=True, parallel=True, nogil=True)
def _spin(n: int) -> float:
    """A sum of n independent terms, each a few dozen dependent float operations."""
    total = 0.0
    for i in prange(n):
        x = i * 1e-7
        for _ in range(16):
            x = x * 0.999 + 0.5 / (1.0 + x * x)
        total += x
    return total


def _best(threads: int, repeat: int) -> float:
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        best = np.inf
        for _ in range(repeat):
            t = time.perf_counter()
            _spin(WORK)
            best = min(best, time.perf_counter() - t)
        return best
    finally:
        numba.set_num_threads(before)


def scaling(threads: int = 2, repeat: int = 3) -> float:
    """The loop's time on 1 thread over its time on ``threads`` (best of ``repeat`` each)."""
    threads = min(threads, numba.config.NUMBA_NUM_THREADS)
    _spin(1000)  # compiled (or loaded from the cache) before anything is timed
    return _best(1, repeat) / _best(threads, repeat)


def drift(contexts: int, frames: int = 12) -> None:
    """Print each frame's render time of ``contexts`` Cornell-box contexts (one board of 1
    thread, 800x480), with the ALU loop's single-thread time before each."""
    from examples.guide_9_4_cornell_box import Tutorial

    _spin(1000)
    for k in range(contexts):
        loop = _best(1, 2)
        print(f"context {k + 1}: loop {loop * 1e3:.0f} ms; frames' render (ms): "
              + " ".join(f"{r * 1e3:.0f}" for r in _renders(Tutorial(), frames)[2:]), flush=True)


def _renders(app, frames: int) -> list[float]:
    """Each frame's render seconds of ``app`` (an RCFramework) on one board of 1 thread."""
    out: list[float] = []
    app.run(frames=frames, out_dir=None, keep_images=False, device="inproc://?threads=1",
            progress=lambda f: out.append(app.context.driver.times.render), compile_line=False)
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.cores", description=__doc__.splitlines()[0])
    p.add_argument("--threads", type=int, default=2, help="threads against one (default 2)")
    p.add_argument("--repeat", type=int, default=5, help="runs of each, the best taken (default 5)")
    p.add_argument("--drift", type=int, default=0, metavar="N",
                   help="then N Cornell-box contexts of 1 thread, each frame's render time")
    args = p.parse_args(argv)
    print(f"{args.threads} threads against 1: {scaling(args.threads, args.repeat):.2f}x")
    if args.drift:
        drift(args.drift)


if __name__ == "__main__":
    main()
