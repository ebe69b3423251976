"""``dask://HOST:PORT`` and ``dask://local``: a pool of device models, one on each Dask worker.

The URL opens several transports (one per board): ``dask://HOST:PORT`` uses the workers of
an existing Dask scheduler (``?workers=N``: the first N by address; all by default),
``dask://local?workers=N`` starts a ``distributed.LocalCluster`` of N worker processes bound
to 127.0.0.1 only (its scheduler's HTTP routes too, on a free port), closed with the last of
its boards. The device options are ``inproc://``'s (``memory_mib``, ``clock_mhz``,
``threads``: the numba kernel threads of each worker's device), passed to the device factory
on the worker. Dask's ``distributed`` is the optional extra ``rcsdk[cluster]``; every worker
needs this package installed, since the device model is built there by the ``rcsdk.devices``
factory (rchal never imports the model itself).

Each board is a Dask *actor* (``DeviceActor``) pinned to its worker, not pinned state
reached through tasks: an actor call goes from the client straight to the worker, one
request and one answer, several times faster than a task that finds the device in the
worker's state through the scheduler (docs/cluster.md, ``bench/dask_calls.py``), and the
worker runs a given actor's calls one at a time in its one actor thread, so the device sees
the order the host wrote in. One board per worker: two actors on one worker would share that thread.

A frame costs one round trip, not one per register block: register and memory writes are
kept in a write-behind buffer and sent in one call with the next read, or when the write
that sets CONTROL.start arrives. That call is sent without waiting for its answer (the
device renders inside it), so the driver can start every board before it waits for any;
the next call first collects it. Every answer also carries the register blocks a driver
reads after a frame (``ANSWER_BLOCKS``: CONTROL, OPTION, REPORT, SIMX, 344 bytes), and a
register read inside them with no write buffered since is answered from that copy: the
model changes its registers only inside the calls that write them (it renders inside the
write that starts the frame) and the worker runs one actor's calls one at a time, so the
copy is what the device holds. The answer to the call that starts a frame carries the
framebuffer the frame wrote as well (``fb_stride`` x ``height`` words at
``CONFIG.framebuffer_0``, HARDWARE.md 3: what a driver reads after every frame, and with
several boards exactly a card's band), and a memory read inside it with no write since is
answered from that copy the same way. So the HAL's wait for CONTROL.end (``wait_reg``), the
error check, the counters and the band cost nothing more than collecting the frame (the
band's own round trip was a measurable part of a frame: docs/performance.md). Any other
read sends back only the words or bytes asked for.

Every call has a timeout (``?timeout=S``; a call that collects a frame adds the wait's own
timeout). A worker that dies closes its connection, which fails a call in flight at once,
and a call made after its death is failed by a check that its address still listens (every
quarter second while the call is unanswered; Dask itself retries the refused connection for
its connect timeout, 30 s by default): the board then raises ``TransportError`` naming its
worker's address on that call and on every later one (a Dask nanny may restart the
process, but the device and everything uploaded to it are gone: the driver decides whether
to carry on without it).
"""
from __future__ import annotations

import socket
import threading
import time
from typing import Any, Mapping, Sequence
from urllib.parse import urlsplit

import numpy as np

from ..link.host import WaitResult
from ..options import Option, host_port
from ..registry import Scheme
from ..spec.registers import CONFIG, CONTROL, OPTION, REPORT, SIMX
from ..transport import DEFAULT_TIMEOUT, LinkTimeout, ProgressCallback, Transport, TransportError
from .inproc import CLOCK_MHZ, DEVICE_OPTIONS, MEMORY_MIB, THREADS, load_device_factory

LOCAL = "local"
"""The URL path that starts a LocalCluster instead of naming a scheduler."""
LOCAL_HOST = "127.0.0.1"
"""Where the local cluster's scheduler and workers listen: loopback only."""
LOCAL_WORKERS = 2
"""Workers (boards) of ``dask://local`` without ``?workers=``."""
FLUSH_BYTES = 64 << 20
"""Buffered write bytes past which the buffer is sent without waiting for a read."""
CLOSE_TIMEOUT = 5.0
"""Seconds closing the client and a local cluster may take."""
LOCAL_CONFIG = {"distributed.worker.profile.enabled": False,
                "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}
"""Dask settings of the local cluster's workers: no statistical profiler, whose samples every
10 ms interrupt the frames (a board's frame time varied by a third with it), and glibc's own
trim threshold instead of Dask's 64 KiB (None unsets it), which returned the frame's large
arrays to the system after every frame (the sphere's frames took a quarter longer with it;
both in docs/cluster.md)."""
LIVENESS_POLL_S = 0.25
"""Seconds between checks that a worker still listens while a call to it is unanswered."""
START_WORD = (CONTROL.base + CONTROL.field("start").offset) // 4
START_BIT = 1 << CONTROL.field("start").lsb
ANSWER_BLOCKS = (CONTROL, OPTION, REPORT, SIMX)
"""The register blocks every answer carries back: what a driver reads between frames."""
_ANSWER_SPANS = tuple((b.offset(), b.dwords, sum(a.dwords for a in ANSWER_BLOCKS[:i]))
                      for i, b in enumerate(ANSWER_BLOCKS))
"""(byte address, words, index in the answer's copy) of each block of ANSWER_BLOCKS."""

WORKERS = Option("workers", int, "boards: the local cluster's worker processes (default 2), or how many of "
                 "the scheduler's workers to use (default all)", "N", minimum=1)
TIMEOUT = Option("timeout", float, "seconds one call to a worker may take (connecting and starting "
                 "workers too); a call that collects a frame adds the frame's wait", "S", DEFAULT_TIMEOUT,
                 exclusive_minimum=0)


# the worker side ------------------------------------------------------------------------------
class DeviceActor:
    """The device model on a Dask worker, built there by the ``rcsdk.devices`` factory.

    ``apply`` is the one call a frame's traffic uses: the buffered writes in order, then at
    most one read, answered with the words of ``ANSWER_BLOCKS``. The device's own exceptions
    come back as ``("error", text, None)`` so that the host can tell them from a lost worker.
    """

    def __init__(self, options: Mapping[str, Any]) -> None:
        self.device = load_device_factory()(**options)  # it sets its kernel threads in each frame

    def info(self) -> dict[str, int]:
        """What the host keeps: the process (for tests that kill it) and the memory size."""
        import os

        return {"pid": os.getpid(), "mem_size": int(self.device.mem_size())}

    def apply(self, writes: Sequence[tuple[str, int, np.ndarray]], read: tuple[str, int, int] | None,
              frame: bool = False) -> tuple[str, Any, np.ndarray | None, tuple[int, np.ndarray] | None]:
        """Apply ``writes`` (``("regs" | "mem", address, data)``), then answer ``read``
        (``("regs", address, words)`` or ``("mem", address, bytes)``) with a copy of just that,
        the words of ``ANSWER_BLOCKS`` as they are then and, when ``frame`` (the writes start
        a frame), the framebuffer the frame wrote as (address, bytes)."""
        try:
            for kind, addr, data in writes:
                if kind == "regs":
                    self.device.reg_write(addr, data)
                else:
                    self.device.mem_write(addr, data)
            value = None
            if read is not None:
                kind, addr, count = read
                value = (np.array(self.device.reg_read(addr, count), dtype=np.uint32) if kind == "regs"
                         else np.array(self.device.mem_read(addr, count), dtype=np.uint8))
            blocks = np.concatenate([self.device.reg_read(addr, n) for addr, n, _ in _ANSWER_SPANS])
            return "ok", value, blocks.astype(np.uint32), self._framebuffer() if frame else None
        except Exception as e:  # the device's own error, reported as such (not a lost worker)
            return "error", f"{type(e).__name__}: {e}", None, None

    def _framebuffer(self) -> tuple[int, np.ndarray] | None:
        """(address, bytes) of the frame's framebuffer, fb_stride x height words at
        CONFIG.framebuffer_0, or None where that lies outside the memory (the frame failed)."""
        ctl = CONTROL.unpack(self.device.reg_read(CONTROL.offset(), CONTROL.dwords))
        addr = int(self.device.reg_read(CONFIG.addr("framebuffer_0"), 1)[0])
        nbytes = 4 * int(ctl["fb_stride"]) * int(ctl["height"])
        if addr % 4 or addr + nbytes > self.device.mem_size():
            return None
        return addr, np.array(self.device.mem_read(addr, nbytes), dtype=np.uint8)


# the host side --------------------------------------------------------------------------------
class _Pool:
    """The Dask client the boards of one URL share, and the local cluster it started (if any);
    closed when the last board is."""

    def __init__(self, client: Any, cluster: Any | None) -> None:
        self.client = client
        self.cluster = cluster
        self.users = 0
        self._lock = threading.Lock()

    def acquire(self) -> None:
        with self._lock:
            self.users += 1

    def release(self) -> None:
        with self._lock:
            self.users -= 1
            if self.users:
                return
        self.client.close(timeout=CLOSE_TIMEOUT)
        if self.cluster is not None:
            self.cluster.close(timeout=CLOSE_TIMEOUT)


class DaskTransport(Transport):
    """One board: a ``DeviceActor`` on the worker at ``worker``, with a write-behind buffer.
    Its ``url`` is the pool's with the worker as fragment (``dask://local#tcp://127.0.0.1:40159``),
    so that the boards of one URL are told apart wherever a transport is named.

    ``stats`` counts ``calls`` (round trips to the worker), ``writes`` (write calls buffered),
    ``local_reads`` (register reads answered from the last answer's ``ANSWER_BLOCKS``, and
    memory reads from the framebuffer a frame's answer carried),
    ``bytes_out`` (write bytes sent) and ``bytes_in`` (bytes received: reads and blocks).
    """

    def __init__(self, pool: _Pool, actor_future: Any, worker: str, url: str, timeout: float) -> None:
        self.pool = pool
        self.worker = worker
        self.pool_url = url
        self.url = f"{url}#{worker}"
        self.timeout = timeout
        self.stats = dict.fromkeys(("calls", "writes", "local_reads", "bytes_out", "bytes_in"), 0)
        self._future = actor_future
        self._actor = actor_future.result(timeout=timeout)
        self._writes: list[tuple[str, int, np.ndarray]] = []
        self._buffered = 0
        self._in_flight: Any = None
        self._blocks: np.ndarray | None = None
        self._frame_fb: tuple[int, np.ndarray] | None = None
        self._failed: TransportError | None = None
        self._closed = False
        self._lock = threading.Lock()  # one call at a time
        self._close_lock = threading.Lock()
        try:
            info = self._actor.info().result(timeout=timeout)
        except Exception as e:
            raise self._lost(e, "asking for the device's memory size", timeout) from e
        self.pid = int(info["pid"])
        self._mem_size = int(info["mem_size"])
        pool.acquire()

    @property
    def name(self) -> str:
        """The board as errors name it: its worker's address."""
        return f"dask board on worker {self.worker} ({self.pool_url})"

    # Transport
    def read_regs(self, addr: int, count: int) -> np.ndarray:
        out = self._round_trip(("regs", addr, count))
        if out.shape != (count,):
            raise TransportError(f"{self.name}: {count} register words asked at {addr:#x}, {out.size} answered")
        return out

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        data = np.array(words, dtype=np.uint32).reshape(-1)
        first = addr // 4
        starts = first <= START_WORD < first + data.size and bool(data[START_WORD - first] & START_BIT)
        with self._lock:
            self._queue("regs", addr, data)
            if starts:
                self._send_frame()

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        out = self._round_trip(("mem", addr, nbytes))
        if out.shape != (nbytes,):
            raise TransportError(f"{self.name}: {nbytes} memory bytes asked at {addr:#x}, {out.size} answered")
        if progress:
            progress(nbytes, nbytes)
        return out

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        raw = (np.frombuffer(data, dtype=np.uint8) if isinstance(data, (bytes, bytearray, memoryview))
               else np.ascontiguousarray(data).view(np.uint8).reshape(-1)).copy()  # the buffer owns a copy
        with self._lock:
            self._queue("mem", addr, raw)
            if self._buffered > FLUSH_BYTES:
                self._call(None, 0.0)
        if progress:
            progress(raw.size, raw.size)

    def mem_size(self) -> int:
        return self._mem_size

    def wait_reg(self, addr: int, mask: int, value: int, timeout: float) -> WaitResult:
        """Collect the frame in flight (at most ``timeout`` + the call timeout), then read the word
        (from the answer's blocks for CONTROL.end: no further trip).

        The model renders inside the call that starts the frame and this board's calls run
        one at a time, so the word read then is final: not reached means it never will be.
        """
        t0 = time.monotonic()
        word = int(self._round_trip(("regs", addr, 1), timeout)[0])
        return WaitResult((word & mask) == value, word, time.monotonic() - t0)

    def close(self) -> None:
        """Drop the device (the actor) and, with the last board of the URL, the client and cluster.

        It does not wait for a call in flight in another thread (a hung worker's, until its
        timeout): that call fails when the client closes, or on its own timeout."""
        with self._close_lock:
            if self._closed:
                return
            self._closed = True
        try:
            self.pool.client.cancel(self._future)
        finally:
            self.pool.release()

    # the buffer and the calls
    def _queue(self, kind: str, addr: int, data: np.ndarray) -> None:
        self._check_usable()
        self._blocks = None
        self._frame_fb = None
        self._writes.append((kind, addr, data))
        self._buffered += data.nbytes
        self.stats["writes"] += 1

    def _round_trip(self, read: tuple[str, int, int], wait: float = 0.0) -> np.ndarray:
        with self._lock:
            return self._call(read, wait)

    def _send_frame(self) -> None:
        """Send the buffer (ending with the CONTROL write that starts the frame) without waiting;
        its answer brings the frame's framebuffer."""
        self._in_flight = self._send(None, "starting a frame", frame=True)

    def _call(self, read: tuple[str, int, int] | None, wait: float) -> Any:
        """Collect the frame in flight, then answer ``read`` from the last answer's blocks if it
        can, else send the buffer with ``read`` and return its answer."""
        self._check_usable()
        if self._in_flight is not None:
            future, self._in_flight = self._in_flight, None
            self._answer(future, wait + self.timeout, "rendering a frame")
        if read is not None:
            local = self._from_blocks(read[1], read[2]) if read[0] == "regs" else \
                self._from_frame(read[1], read[2])
            if local is not None:
                return local
        what = "sending writes" if read is None else f"reading {read[2]} {read[0]} at {read[1]:#x}"
        return self._answer(self._send(read, what), self.timeout, what)

    def _send(self, read: tuple[str, int, int] | None, what: str, frame: bool = False) -> Any:
        """Send the buffered writes and ``read`` in one actor call (``frame``: the writes start
        a frame, whose framebuffer the answer brings); its future."""
        writes, self._writes = self._writes, []
        self.stats["calls"] += 1
        self.stats["bytes_out"] += self._buffered
        self._buffered = 0
        try:
            return self._actor.apply(writes, read, frame)
        except Exception as e:  # Dask already knows the worker is lost
            raise self._lost(e, what, self.timeout) from e

    def _answer(self, future: Any, timeout: float, what: str) -> Any:
        """The answer of an ``apply`` call (its read's array, or None). Waited for in slices of
        LIVENESS_POLL_S; between them a worker whose address refuses connections is gone."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                status, value, blocks, fb = future.result(
                    timeout=max(0.001, min(LIVENESS_POLL_S, deadline - time.monotonic())))
                break
            except TimeoutError as e:
                if time.monotonic() >= deadline:
                    raise self._lost(e, what, timeout) from e
                if _refuses(self.worker):
                    gone = ConnectionRefusedError(f"{self.worker} refuses connections")
                    raise self._lost(gone, what, timeout) from e
            except Exception as e:
                raise self._lost(e, what, timeout) from e
        if status != "ok":
            raise TransportError(f"{self.name}: the device failed {what}: {value}")
        if not self._writes:  # else the device no longer holds these words
            self._blocks = blocks
            if fb is not None:
                self._frame_fb = fb
        self.stats["bytes_in"] += blocks.nbytes + (0 if value is None else value.nbytes) + \
            (0 if fb is None else fb[1].nbytes)
        return value

    def _from_blocks(self, addr: int, count: int) -> np.ndarray | None:
        """``count`` words at ``addr`` from the last answer's blocks, if they lie in one of them."""
        if self._blocks is None or addr % 4:
            return None
        for base, words, at in _ANSWER_SPANS:
            if base <= addr and addr + 4 * count <= base + 4 * words:
                self.stats["local_reads"] += 1
                first = at + (addr - base) // 4
                return self._blocks[first:first + count].copy()
        return None

    def _from_frame(self, addr: int, nbytes: int) -> np.ndarray | None:
        """``nbytes`` at ``addr`` from the framebuffer the last frame's answer carried, if they
        lie in it."""
        if self._frame_fb is None:
            return None
        base, data = self._frame_fb
        if base <= addr and addr + nbytes <= base + data.size:
            self.stats["local_reads"] += 1
            return data[addr - base:addr - base + nbytes].copy()
        return None

    def _lost(self, e: Exception, what: str, timeout: float) -> TransportError:
        """The error of a call that got no answer; the board stays failed from now on."""
        if isinstance(e, TimeoutError):
            self._failed = LinkTimeout(f"{self.name}: no answer {what} within {timeout:.3g} s")
        else:  # OSError, CommClosedError, "Worker holding Actor was lost"
            self._failed = TransportError(f"{self.name}: the worker is gone ({what}): {type(e).__name__}: {e}")
        return self._failed

    def _check_usable(self) -> None:
        if self._closed:
            raise TransportError(f"{self.name}: the board is closed")
        if self._failed is not None:
            raise type(self._failed)(f"{self._failed} (the board failed earlier and stays unusable)")


def _refuses(worker: str) -> bool:
    """True when the worker's address refuses a TCP connection: its process is gone (a call
    to it waits for Dask's connect timeout, 30 s by default, retrying the refusals). A
    connection that is accepted, or that cannot be made in LIVENESS_POLL_S, says nothing."""
    where = urlsplit(worker)
    try:
        socket.create_connection((where.hostname, where.port), timeout=LIVENESS_POLL_S).close()
    except ConnectionRefusedError:
        return True
    except OSError:
        return False
    return False


# the URL --------------------------------------------------------------------------------------
def _distributed(url: str) -> Any:
    try:
        import distributed
    except ImportError as e:
        raise TransportError(f"{url}: Dask's distributed is not installed ({e}); "
                             f"pip install 'rcsdk[cluster]'") from None
    return distributed


def open_dask(url: str, rest: str, options: Mapping[str, Any]) -> list[DaskTransport]:
    """The boards of a Dask pool: one ``DaskTransport`` per worker used."""
    address = None if rest == LOCAL else host_port(rest, "dask://HOST:PORT (a Dask scheduler) or dask://local")
    distributed = _distributed(url)
    timeout = float(options.get(TIMEOUT.name, DEFAULT_TIMEOUT))
    wanted = options.get(WORKERS.name)
    if address is None:
        import dask

        with dask.config.set(LOCAL_CONFIG):  # the nannies hand their config to the workers
            cluster = distributed.LocalCluster(
                n_workers=wanted or LOCAL_WORKERS, threads_per_worker=1, processes=True, host=LOCAL_HOST,
                dashboard_address=f"{LOCAL_HOST}:0", worker_dashboard_address=None)
        try:
            client = distributed.Client(cluster, timeout=timeout)
        except BaseException:
            cluster.close(timeout=CLOSE_TIMEOUT)
            raise
        pool = _Pool(client, cluster)
    else:
        try:
            client = distributed.Client(address, timeout=timeout)
        except (OSError, TimeoutError) as e:
            raise TransportError(f"{url}: no Dask scheduler reachable at {address} ({e}); start one with "
                                 f"dask scheduler --host HOST --port PORT (a TLS scheduler needs Dask's TLS "
                                 f"settings: docs/cluster.md)") from e
        pool = _Pool(client, None)
    pool.acquire()  # held while the boards start, so that a board's close cannot close the pool
    boards: list[DaskTransport] = []
    futures: list[Any] = []
    try:
        workers = _workers(client, wanted, timeout, url)
        device_options = {o.name: options[o.name] for o in DEVICE_OPTIONS if o.name in options}
        futures = [client.submit(DeviceActor, device_options, actor=True, workers=[w],
                                 allow_other_workers=False, pure=False) for w in workers]
        for worker, future in zip(workers, futures):
            boards.append(_start_board(pool, future, worker, url, timeout))
    except BaseException:
        for board in boards:
            board.close()
        client.cancel(futures)
        raise
    finally:
        pool.release()
    return boards


def _start_board(pool: _Pool, future: Any, worker: str, url: str, timeout: float) -> DaskTransport:
    """The board whose actor ``future`` is starting on ``worker``; errors name the worker."""
    try:
        return DaskTransport(pool, future, worker, url, timeout)
    except TransportError:
        raise
    except TimeoutError as e:
        raise LinkTimeout(f"{url}: the device on worker {worker} did not start within {timeout:.3g} s") from e
    except Exception as e:
        hint = " (is rcsdk installed on every worker?)" if isinstance(e, ImportError) else ""
        raise TransportError(f"{url}: the device on worker {worker} did not start: {type(e).__name__}: "
                             f"{e}{hint}") from e


def _workers(client: Any, wanted: int | None, timeout: float, url: str) -> list[str]:
    """The addresses of the workers to use: ``wanted`` of them (waiting up to ``timeout``), or all."""
    if wanted is not None:
        try:
            client.wait_for_workers(wanted, timeout=timeout)
        except TimeoutError:
            have = len(client.scheduler_info()["workers"])
            raise TransportError(f"{url}: {wanted} workers asked, the scheduler has {have} after "
                                 f"{timeout:.3g} s") from None
    workers = sorted(client.scheduler_info()["workers"])
    if not workers:
        raise TransportError(f"{url}: the scheduler has no workers (start some with dask worker ADDRESS)")
    return workers[:wanted] if wanted is not None else workers


SCHEME = Scheme("dask", "dask://HOST:PORT",
                "device models on the workers of a Dask scheduler, one board per worker; `dask://local` "
                "starts a LocalCluster on 127.0.0.1 (pip install rcsdk[cluster]; docs/cluster.md)",
                open_dask, options=(WORKERS, TIMEOUT, MEMORY_MIB, CLOCK_MHZ, THREADS), opens_many=True)
