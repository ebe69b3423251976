"""The model as a board of a clock and thread count (rcdevice_sim/boardclock.py): the ranges,
numba's thread count set and restored, the ticks of a measured time, the pace of a slower
clock, and a device given neither keeping the deterministic cost model."""
from __future__ import annotations

import time

import numba
import pytest

from rcdevice_sim.boardclock import BoardTiming, kernel_threads, max_threads
from rcdevice_sim.device import Device
from rcdevice_sim.factory import create_device

from ..rcddk.test_boards_driver import boards, frames


@pytest.mark.parametrize("kw, message", [
    ({"threads": 0}, "threads=0: expected 1.."), ({"threads": 10_000}, "NUMBA_NUM_THREADS"),
    ({"clock_mhz": 0}, "clock_mhz=0: expected whole MHz, 1..1000"), ({"clock_mhz": 5000}, "1..1000"),
])
def test_out_of_range_clocks_and_thread_counts_are_refused(kw, message) -> None:
    with pytest.raises(ValueError, match=message):
        Device(memory_bytes=1 << 20, **kw)


def test_the_factory_takes_the_url_strings() -> None:
    dev = create_device(memory_mib="8", clock_mhz="84", threads="1")
    assert dev.clock_mhz == 84 and dev.timing.threads == 1 and dev.timing.timed
    with pytest.raises(ValueError, match="clock_mhz='fast': expected a whole number"):
        create_device(clock_mhz="fast")


def test_kernel_threads_sets_numbas_count_for_the_block_and_restores_it() -> None:
    before = numba.get_num_threads()
    with kernel_threads(1):
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == before
    with kernel_threads(None):
        assert numba.get_num_threads() == before
    assert 1 <= before <= max_threads()


def test_ticks_count_units_of_4096_cycles_of_the_clock() -> None:
    assert BoardTiming(100).ticks(4096e-6) == 100           # 4096 us at 100 MHz: 100 units
    assert BoardTiming(42).ticks(1.0) == round(1e6 * 42 / 4096)
    assert BoardTiming().clock_mhz == 100 and not BoardTiming().timed


def test_a_slower_clock_stretches_the_frame_by_100_over_the_clock() -> None:
    started = time.perf_counter() - 0.01                     # a frame that took 10 ms or more
    paced = BoardTiming(50).pace(started)
    assert paced >= 0.02 and time.perf_counter() - started >= paced
    started = time.perf_counter() - 0.01
    paced = BoardTiming(200).pace(started)                   # a faster clock cannot speed up:
    assert 0.01 <= paced <= time.perf_counter() - started    # no sleep, the native time


def test_a_device_given_neither_reports_the_cost_model_the_same_every_time() -> None:
    runs = [frames(boards(1), 48, 32)[0].report() for _ in range(2)]
    assert runs[0]["tick_count"] == runs[1]["tick_count"] > 0
    assert runs[0]["clock_mhz"] == 100
