"""``dask://``: the URL's forms and options, then device models on a LocalCluster's workers:
loopback only, frames bit-identical with ``inproc://`` (one board, and two behind one
driver), one round trip a frame whatever the number of writes (its answer brings the
framebuffer the frame wrote), a read that brings back only its bytes, writes in order, a
scheduler named by address, a start that fails naming the worker, a stopped worker failing
on the call timeout, and a worker killed in the middle of a session failing its frame
within 2 s with an error that names it.

The cluster tests start worker processes (marked e2e) and share one LocalCluster of two
workers per module (the killed-worker test starts its own); they skip when Dask's
``distributed`` is not installed (``pip install rcsdk[cluster]``; the test extra has it).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from rcddk.boards import BoardLost
from rcddk.driver import Driver
from rchal.hal import Hal
from rchal.options import UrlError
from rchal.spec.registers import CONFIG, CONTROL, OPTION
from rchal.transport import LinkTimeout, ProgressCallback, Transport, TransportError
from rchal.transports.dask import ANSWER_BLOCKS, DaskTransport
from rchal.transports.inproc import InprocTransport
from rchal.url import open_transport, open_transports

from ..test_transports_e2e import dynamic, setup_scene

KILL_DEADLINE = 2.0
"""Seconds within which a frame on a killed worker must fail (the issue's bound)."""
ANSWER_BYTES = 4 * sum(b.dwords for b in ANSWER_BLOCKS)
"""What every answer carries besides its read: the register blocks of ANSWER_BLOCKS."""


# the URL (no cluster) -------------------------------------------------------------------------
@pytest.mark.parametrize("url, says", [
    ("dask://", "expected dask://HOST:PORT"),
    ("dask://scheduler", "expected dask://HOST:PORT"),
    ("dask://scheduler:port", "expected dask://HOST:PORT"),
    ("dask://local/extra", "expected dask://HOST:PORT"),
    ("dask://local?workers=0", "workers='0' must be >= 1"),
    ("dask://local?threads=0", "threads='0' must be >= 1"),
    ("dask://local?timeout=0", "timeout='0' must be positive"),
    ("dask://local?nodes=2", "unknown option 'nodes' for dask://"),
])
def test_bad_urls_are_url_errors_listing_the_forms(url: str, says: str) -> None:
    with pytest.raises(UrlError) as e:
        open_transports(url)
    assert says in str(e.value)
    assert "accepted forms: " in str(e.value) and "dask://HOST:PORT[?workers=N" in str(e.value)


def test_open_transport_refuses_a_pool() -> None:
    with pytest.raises(UrlError, match="open_transports"):
        open_transport("dask://local")


def test_the_scheme_module_does_not_import_distributed() -> None:
    # every URL error lists every scheme's form, loading its module: without the extra too
    code = "import sys, rchal.transports.dask; assert 'distributed' not in sys.modules, 'imported'"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_without_distributed_the_error_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed: ImportError
    with pytest.raises(TransportError, match=r"pip install 'rcsdk\[cluster\]'"):
        open_transports("dask://local?workers=1")


# the cluster ----------------------------------------------------------------------------------
def _boards(url: str) -> list[DaskTransport]:
    pytest.importorskip("distributed", reason="dask:// needs Dask's distributed: pip install rcsdk[cluster]")
    boards = open_transports(url)
    assert all(isinstance(b, DaskTransport) for b in boards)
    return boards  # type: ignore[return-value]


def _listening(pid: int) -> set[tuple[str, int]]:
    """The (address, port) of every socket process ``pid`` listens on."""
    import psutil  # a dependency of distributed

    return {tuple(c.laddr) for c in psutil.Process(pid).net_connections("inet") if c.status == psutil.CONN_LISTEN}


LISTENING_BEFORE: set[tuple[str, int]] = set()
"""This process's listening sockets before the module's cluster started (other tests' servers)."""


@pytest.fixture(scope="module")
def pool():
    pytest.importorskip("distributed", reason="dask:// needs Dask's distributed: pip install rcsdk[cluster]")
    LISTENING_BEFORE.update(_listening(os.getpid()))
    boards = _boards("dask://local?workers=2&threads=1&timeout=60")
    cluster = boards[0].pool.cluster
    yield boards
    for board in boards:
        board.close()
    assert cluster.status.name == "closed", "the last board closes the local cluster"


class Counting(Transport):
    """inproc:// with every transaction counted: what a link would pay one round trip each for."""

    def __init__(self) -> None:
        self.inner = InprocTransport()
        self.counts = dict.fromkeys(("write_regs", "write_mem", "read_regs", "read_mem", "starts"), 0)
        self.reg_reads: list[tuple[int, int]] = []

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        self.counts["read_regs"] += 1
        self.reg_reads.append((addr, count))
        return self.inner.read_regs(addr, count)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        self.counts["write_regs"] += 1
        self.counts["starts"] += (addr == CONTROL.offset() and len(words) == CONTROL.dwords
                                  and bool(CONTROL.unpack(words)["start"]))
        self.inner.write_regs(addr, words)

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        self.counts["read_mem"] += 1
        return self.inner.read_mem(addr, nbytes, progress)

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        self.counts["write_mem"] += 1
        self.inner.write_mem(addr, data, progress)

    def mem_size(self) -> int:
        return self.inner.mem_size()


def _in_answer_blocks(addr: int, count: int) -> bool:
    return any(b.offset() <= addr and addr + 4 * count <= b.offset() + 4 * b.dwords for b in ANSWER_BLOCKS)


@pytest.mark.e2e
def test_local_cluster_listens_on_loopback_only(pool: list[DaskTransport]) -> None:
    client = pool[0].pool.client
    info = client.scheduler_info()
    addresses = [info["address"]] + [a for w, v in info["workers"].items() for a in (w, v["nanny"])]
    assert all(a.startswith("tcp://127.0.0.1:") for a in addresses), addresses
    # the scheduler (its HTTP routes too) and the nannies live in this process, the workers in theirs
    opened = [_listening(os.getpid()) - LISTENING_BEFORE] + [_listening(b.pid) for b in pool]
    for listening in opened:
        assert listening and all(ip == "127.0.0.1" for ip, _ in listening), opened


@pytest.mark.e2e
def test_the_local_workers_run_without_the_profiler(pool: list[DaskTransport]) -> None:
    def profiling() -> bool:
        import dask

        return bool(dask.config.get("distributed.worker.profile.enabled"))
    assert pool[0].pool.client.run(profiling) == {b.worker: False for b in pool}


@pytest.mark.e2e
def test_frames_equal_inproc_bit_for_bit(pool: list[DaskTransport]) -> None:
    drivers = [Driver(Hal(t), 64, 48) for t in (InprocTransport(), pool[0])]
    for d in drivers:
        setup_scene(d, rings=10)
    for f in range(2):
        want, got = (d.render(dynamic(f)) for d in drivers)
        assert np.array_equal(got, want), f"frame {f}: {np.count_nonzero((got != want).any(-1))} pixels differ"
        # tick_count: the pool's devices have threads=1, so they report their measured time
        reports = [{k: v for k, v in d.report().items() if k not in ("frame_count", "tick_count")}
                   for d in drivers]
        assert reports[1] == reports[0]


@pytest.mark.e2e
def test_a_frame_costs_one_round_trip(pool: list[DaskTransport]) -> None:
    counting = Counting()
    drivers = [Driver(Hal(t), 48, 32) for t in (counting, pool[1])]
    for d in drivers:
        setup_scene(d, rings=6)
        d.render(dynamic(0))
    before = dict(counting.counts), dict(pool[1].stats)
    counting.reg_reads.clear()
    frames = 3
    for f in range(1, 1 + frames):
        for d in drivers:
            d.render(dynamic(f))
    per = {k: (v - before[0][k]) / frames for k, v in counting.counts.items()}
    calls = (pool[1].stats["calls"] - before[1]["calls"]) / frames
    local = (pool[1].stats["local_reads"] - before[1]["local_reads"]) / frames
    transactions = per["write_regs"] + per["write_mem"] + per["read_regs"] + per["read_mem"]
    # every register read of the driver's frame lies in the blocks an answer carries back and its
    # framebuffer read in the framebuffer the frame's answer brings, so the one round trip is the
    # frame's start, however many writes and reads there are
    assert all(_in_answer_blocks(a, n) for a, n in counting.reg_reads), counting.reg_reads
    assert calls == per["starts"] == 1 and per["read_mem"] == 1
    assert local == per["read_regs"] + per["read_mem"]
    assert transactions >= 10, per
    assert pool[1].stats["writes"] - before[1]["writes"] == frames * (per["write_regs"] + per["write_mem"])


@pytest.mark.e2e
def test_a_frame_brings_its_framebuffer_and_a_read_only_its_bytes(pool: list[DaskTransport]) -> None:
    board = pool[0]
    d = Driver(Hal(board), 64, 48)
    setup_scene(d, rings=6)
    d.render()
    fb = int(d.hal.read_field(CONFIG, "framebuffer_0"))
    before = board.stats["bytes_in"], board.stats["calls"]
    d.render()
    # the frame's one answer: its register blocks and its framebuffer, 64 x 48 words (the
    # driver's read of it answered from that copy)
    assert board.stats["bytes_in"] - before[0] == ANSWER_BYTES + 4 * 64 * 48
    whole = board.read_mem(fb, 4 * 64 * 48)
    assert (board.stats["bytes_in"] - before[0], board.stats["calls"] - before[1]) == \
        (ANSWER_BYTES + 4 * 64 * 48, 1)
    # after a write the copy is no longer the device's: a read goes to the worker for its bytes only
    scratch = board.mem_size() - 4096
    board.write_mem(scratch, np.arange(16, dtype=np.uint8))
    start, rows = 16, 16
    before = board.stats["bytes_in"]
    band = board.read_mem(fb + 4 * 64 * start, 4 * 64 * rows)
    assert board.stats["bytes_in"] - before == band.nbytes + ANSWER_BYTES == 4 * 64 * rows + ANSWER_BYTES
    assert np.array_equal(band, whole[4 * 64 * start:4 * 64 * (start + rows)])


@pytest.mark.e2e
def test_buffered_writes_reach_the_device_in_order(pool: list[DaskTransport]) -> None:
    board = pool[1]
    addr = board.mem_size() - 4096
    board.write_mem(addr, np.arange(64, dtype=np.uint8))
    board.write_mem(addr + 8, np.full(8, 200, np.uint8))
    want = np.arange(64, dtype=np.uint8)
    want[8:16] = 200
    assert np.array_equal(board.read_mem(addr, 64), want)
    word = OPTION.offset() + OPTION.field("rgba_mode").offset
    old = int(board.read_regs(word, 1)[0])
    board.write_regs(word, np.array([old ^ 1], np.uint32))  # a read after a write is not served stale
    assert int(board.read_regs(word, 1)[0]) == old ^ 1
    board.write_regs(word, np.array([old], np.uint32))
    assert int(board.read_regs(word, 1)[0]) == old


@pytest.mark.e2e
def test_an_existing_scheduler_by_address(pool: list[DaskTransport]) -> None:
    host_port = pool[0].pool.client.scheduler.address.removeprefix("tcp://")
    [board] = _boards(f"dask://{host_port}?workers=1&timeout=60")
    try:
        assert board.pool.cluster is None and board.worker == pool[0].worker
        images = []
        for t in (InprocTransport(), board):
            d = Driver(Hal(t), 32, 24)
            setup_scene(d, rings=6)
            images.append(d.render())
        assert np.array_equal(images[1], images[0])
    finally:
        board.close()
    assert pool[0].read_regs(CONTROL.offset(), 1).shape == (1,), "closing it left the cluster running"


@pytest.mark.e2e
def test_more_threads_than_the_worker_has_fail_the_start_naming_it(pool: list[DaskTransport]) -> None:
    host_port = pool[0].pool.client.scheduler.address.removeprefix("tcp://")
    with pytest.raises(TransportError, match=r"did not start: ValueError: threads=999: expected 1\.\."):
        _boards(f"dask://{host_port}?workers=1&threads=999&timeout=60")


@pytest.mark.e2e
def test_a_hung_worker_fails_its_frame_after_the_timeout(pool: list[DaskTransport]) -> None:
    # a second board on the worker of pool[0], with a short call timeout; the worker stopped
    host_port = pool[0].pool.client.scheduler.address.removeprefix("tcp://")
    [board] = _boards(f"dask://{host_port}?workers=1&timeout=2")
    d = Driver(Hal(board), 32, 24)
    setup_scene(d, rings=4)
    d.render()
    os.kill(board.pid, signal.SIGSTOP)
    try:
        t0 = time.monotonic()
        with pytest.raises(LinkTimeout, match=rf"{board.worker}.*no answer rendering a frame within 3 s"):
            d.render(timeout=1.0)  # the frame's wait, then the call's timeout
        assert time.monotonic() - t0 < 3.0 + KILL_DEADLINE
    finally:
        os.kill(board.pid, signal.SIGCONT)
        t1 = time.monotonic()
        board.close()
    assert time.monotonic() - t1 < 10.0
    assert pool[0].read_regs(CONTROL.offset(), 1).shape == (1,), "the worker carries on once continued"


@pytest.mark.e2e
def test_two_dask_boards_render_one_boards_image(pool: list[DaskTransport]) -> None:
    # the driver's split (rcddk.boards) over the pool; not closed: the module's boards stay open
    one, two = Driver(Hal(InprocTransport()), 64, 48), Driver([Hal(b) for b in pool], 64, 48)
    for d in (one, two):
        setup_scene(d, rings=10)
    assert [c.name for c in two.boards.cards] == [f"board {i} (dask://local?workers=2&threads=1&timeout=60"
                                                  f"#{b.worker})" for i, b in enumerate(pool)]
    for f in range(3):
        want, got = one.render(dynamic(f)), two.render(dynamic(f))
        assert np.array_equal(got, want), f"frame {f}: {np.count_nonzero((got != want).any(-1))} pixels differ"
    assert sum(c.blocks for c in two.board_figures.cards) == 48 // 16


@pytest.mark.e2e
def test_a_killed_worker_fails_its_frame_within_2_s_naming_it() -> None:
    """Two Dask boards behind one driver; one worker process killed during the frames."""
    boards = _boards("dask://local?workers=2&threads=1&timeout=60")
    driver = Driver([Hal(b) for b in boards], 160, 128)
    one = Driver(Hal(InprocTransport()), 160, 128)
    try:
        for d in (driver, one):
            setup_scene(d, rings=16)
        driver.render()
        victim = boards[0]
        killer = threading.Timer(0.05, os.kill, (victim.pid, signal.SIGKILL))
        t0 = time.monotonic()
        killer.start()
        with pytest.raises(BoardLost) as e:
            for _ in range(200):  # the kill lands during one of these frames
                driver.render()
        assert time.monotonic() - t0 < 0.05 + KILL_DEADLINE
        assert victim.worker in str(e.value) and "the worker is gone" in str(e.value)
        t1 = time.monotonic()
        with pytest.raises(TransportError, match=victim.worker):
            victim.read_regs(CONTROL.offset(), 1)
        assert time.monotonic() - t1 < KILL_DEADLINE, "a failed board fails at once"
        image = driver.render()  # the next frame: on the board left, nothing uploaded again
        assert [c.hal.transport for c in driver.boards.cards] == [boards[1]]
        assert np.array_equal(image, one.render())
    finally:
        t2 = time.monotonic()
        driver.close()
    assert time.monotonic() - t2 < 10.0
