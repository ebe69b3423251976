"""A process that misses the SDK's kernel cache while a warmup compiles into it waits for the
warmup's entry instead of compiling the same kernel a second time.

Why: ``make demo`` starts the warmup in the background (``warmup --background``) and the
demo at once, so the first example renders as soon as the kernels it needs are saved (the
f24 set and the kd-tree builder, compiled side by side) while the texture unit's set still
compiles; without the wait the demo would compile those kernels itself, the same work twice
on the same cores. A user's script started while a warmup runs gains the same way.

How: a warmup holds a shared ``flock`` on ``<cache folder>/.warmup-running`` (``running``)
from before its first child starts until its last one ends; the kernel ends the lock with
the process, so a killed warmup leaves nothing stale. ``install(folder, modules)`` wraps
numba's ``Cache.load_overload`` for the functions of ``modules`` (the packages whose kernels
a warmup compiles: the device model, the kd-tree builder) cached under ``folder``; other
jitted code (the link codec, a user's own) compiles at once, as no warmup will save it. On a
miss while the lock is held, it reads the function's cache index again every ``POLL_S`` until the entry is there
(the warmup saved it: this process loads it), the warmup has ended (this process compiles),
or ``WAIT_S`` passed (it compiles: nothing hangs on a stuck warmup). numba writes a cache
file under a temporary name and renames it, so a poll never reads half an entry. A kernel
the warmup does not compile (another signature) waits for the warmup's end, then compiles,
as it would have after a warmup run in the foreground.

The wait is an event of numba's event system, ``WAIT_EVENT``, with the data of a compile
event (the dispatcher's function, the argument types), so the compile line
(``rcsdk.jitnotice.CompileNotice``: the demo, ``RCFramework``) shows it in its own place:
``waiting for the warmup in progress to compile the device kernels for f24 (...) 12 s``.
A warmup's own children do not wait (``disable``): they are the ones compiling.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import pathlib
import time
from collections.abc import Callable, Iterator

LOCK_NAME = ".warmup-running"
POLL_S = 0.5
"""How often a waiting process reads the function's cache index again."""
WAIT_S = 1800.0
"""The longest wait for one function (the warmup's own timeout per child)."""
WAIT_EVENT = "rcsdk:warmup-wait"
"""The event kind of a wait (numba.core.event: a kind outside numba's own prefix)."""


class _Settings:
    """This process's wait: the folder and packages ``install`` gave, and whether it waits."""

    folder: str | None = None
    modules: tuple[str, ...] = ()
    enabled = True


def lock_path(folder: str | os.PathLike) -> pathlib.Path:
    """The file a running warmup holds its lock on."""
    return pathlib.Path(folder) / LOCK_NAME


@contextlib.contextmanager
def running(folder: str | os.PathLike) -> Iterator[int]:
    """Hold the warmup's lock on ``folder`` for the block; yields the locked descriptor (a
    background warmup passes it to its process, which then holds the lock)."""
    path = lock_path(folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH)
        yield fd
    finally:
        os.close(fd)


def warmup_running(folder: str | os.PathLike) -> bool:
    """Whether some process holds the warmup's lock on ``folder``."""
    try:
        fd = os.open(lock_path(folder), os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing drops the probe's own lock
    return False


def disable() -> None:
    """This process compiles whatever it misses, warmup or not (a warmup's child)."""
    _Settings.enabled = False


def wait_for_entry(load: Callable[[], object], folder: str | os.PathLike,
                   wait_s: float = WAIT_S, poll_s: float = POLL_S) -> object:
    """Call ``load()`` every ``poll_s`` while a warmup holds ``folder``'s lock, until it
    returns an entry (returned), the warmup has ended or ``wait_s`` passed (one last
    ``load()``'s result returned: None means compile)."""
    t0 = time.perf_counter()
    while warmup_running(folder) and time.perf_counter() - t0 < wait_s:
        time.sleep(poll_s)
        entry = load()
        if entry is not None:
            return entry
    return load()


def wait_for_warmup(folder: str | os.PathLike, wait_s: float = WAIT_S,
                    poll_s: float = POLL_S) -> float:
    """Wait until no warmup holds ``folder``'s lock (at most ``wait_s``); the seconds waited.
    For work whose own timeouts must not count a compile (the tests of servers and links)."""
    t0 = time.perf_counter()
    while warmup_running(folder) and time.perf_counter() - t0 < wait_s:
        time.sleep(poll_s)
    return time.perf_counter() - t0


def _covers(module: str, modules: tuple[str, ...]) -> bool:
    return any(module == m or module.startswith(m + ".") for m in modules)


class _Named:
    """What a compile event's listener reads of a dispatcher: its Python function."""

    def __init__(self, py_func) -> None:
        self.py_func = py_func


def install(folder: str | os.PathLike, modules: tuple[str, ...]) -> None:
    """Make this process's cache misses of the functions of ``modules`` (packages, by name)
    under ``folder`` wait for a running warmup (once per process; a later call moves the
    wait to its folder)."""
    from numba.core import caching

    first = _Settings.folder is None
    _Settings.folder, _Settings.modules = str(folder), tuple(modules)
    if not first:
        return
    load_overload = caching.Cache.load_overload

    def waiting_load(self, sig, target_context):
        entry = load_overload(self, sig, target_context)
        where = _Settings.folder
        if entry is not None or not _Settings.enabled or where is None \
                or not _covers(getattr(self._py_func, "__module__", "") or "", _Settings.modules) \
                or not str(self.cache_path).startswith(where) or not warmup_running(where):
            return entry
        from numba.core import event

        data = {"dispatcher": _Named(self._py_func), "args": tuple(getattr(sig, "args", sig))}
        with event.trigger_event(WAIT_EVENT, data=data):
            return wait_for_entry(lambda: load_overload(self, sig, target_context), where)

    caching.Cache.load_overload = waiting_load
