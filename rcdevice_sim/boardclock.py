"""The model as a board of a given clock and thread count: its kernel threads, its pace and
the ticks it reports when it is given either (several boards, HARDWARE.md 8).

The vendor's driver shares the screen out between boards by their elapsed time,
``tick_count * 4096 / clock_MHz`` microseconds (HARDWARE.md 3 step 8, 8). The model's
``REPORT.tick_count`` is a deterministic cost model of a frame's work (counters.py),
independent of the host's threads and of any clock; golden streams and snapshots compare
it, so a device made without a clock or a thread count keeps it, and reports the
emulator's 100 MHz (SIMX.clock_mhz). A device given ``clock_mhz`` or ``threads`` (inproc
``?clock_mhz=&threads=``, ``serve --clock-mhz --threads``) stands for a board of that speed:

- ``threads``: the numba threads of its kernels, set in the thread that runs its frame and
  restored after (``numba.set_num_threads`` is per calling thread, so boards rendering at
  once in several host threads each keep their own);
- ``clock_mhz``: the model at its native speed counts as a 100 MHz board; a lower clock
  stretches every frame to ``native * 100 / clock_mhz`` by sleeping after the render (a
  higher one cannot make the host faster and takes the native time);
- ``tick_count`` is the frame's measured (paced) time in the clock's units of 4096 cycles,
  ``round(seconds * 1e6 * clock_mhz / 4096)``, so the driver's estimate is the time the
  frame took and the vendor's rebalancing follows the boards' real speeds.
"""
from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

import numba

from rchal.spec.registers import DEFAULT_CLOCK_MHZ, MAX_CLOCK_MHZ

TICK_CYCLES = 4096
"""Clock cycles per unit of REPORT.tick_count (the vendor's 4096 / clock_MHz scale)."""


def max_threads() -> int:
    """The most kernel threads a device may use: numba's pool (NUMBA_NUM_THREADS)."""
    return int(numba.config.NUMBA_NUM_THREADS)


@contextlib.contextmanager
def kernel_threads(n: int | None) -> Iterator[None]:
    """numba's thread count ``n`` for the calling thread inside the block (None: unchanged)."""
    if n is None:
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(before)


class BoardTiming:
    """A device's clock and kernel threads; ``timed`` when it was given either."""

    def __init__(self, clock_mhz: int | None = None, threads: int | None = None) -> None:
        if clock_mhz is not None and not 1 <= clock_mhz <= MAX_CLOCK_MHZ:
            raise ValueError(f"clock_mhz={clock_mhz!r}: expected whole MHz, 1..{MAX_CLOCK_MHZ}")
        if threads is not None and not 1 <= threads <= max_threads():
            raise ValueError(f"threads={threads!r}: expected 1..{max_threads()} (numba's thread pool, "
                             f"NUMBA_NUM_THREADS)")
        self.timed = clock_mhz is not None or threads is not None
        self.clock_mhz = int(clock_mhz) if clock_mhz is not None else DEFAULT_CLOCK_MHZ
        self.threads = threads

    def pace(self, started: float) -> float:
        """Sleep until a frame that began at ``started`` (perf_counter) has taken what a board
        of this clock would; returns the frame's paced seconds."""
        native = time.perf_counter() - started
        paced = native * max(1.0, DEFAULT_CLOCK_MHZ / self.clock_mhz)
        if paced > native:
            time.sleep(paced - native)
        return paced

    def ticks(self, seconds: float) -> int:
        """tick_count of a frame of ``seconds`` at this clock."""
        return round(seconds * 1e6 * self.clock_mhz / TICK_CYCLES)
