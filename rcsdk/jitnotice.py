"""One updating line while the SDK's numba kernels compile.

A cold start compiles the device kernels and the kd-tree builder for minutes; a user who sees
nothing thinks the program hangs. ``CompileNotice`` listens to numba's ``numba:compile``
events (numba raises them only for a real compile, not for a load from the cache), and while
a compile of a jitted function of the SDK runs it shows::

    compiling the device kernels for f24 and f32 (first run only, cached in DIR) 12 s

updated every second on a terminal (printed once, and once at the end, elsewhere), shown
only for a compile that lasts ``MERGE_S`` or more. The compiles of one frame come one after
another (several top-level kernels); those within ``MERGE_S`` of each other stay on the
same line, with the time counted from the first.

What a compile is called comes from the describers: ``describe(prefix, fn)`` registers
``fn(dispatcher, args) -> str | None`` for the jitted functions of the modules whose name
starts with ``prefix``; the packages register theirs at import (rcdevice_sim: the device
kernels and their variant, rcddk: the kd-tree builder). A compile no describer claims (a
user's own numba code) shows nothing.
"""
from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable

from numba.core import config, event

MERGE_S = 1.0
"""Compiles this close to each other share one line."""
TICK_S = 1.0
"""How often the line is redrawn on a terminal."""

Describer = Callable[[object, tuple], "str | None"]
_describers: dict[str, Describer] = {}


def describe(prefix: str, fn: Describer) -> None:
    """Name the compiles of the jitted functions of modules ``prefix...`` by ``fn``."""
    _describers[prefix] = fn


def describe_compile(dispatcher, args: tuple) -> str | None:
    """What the compile of ``dispatcher`` for ``args`` is, or None when no describer claims it."""
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    for prefix in sorted(_describers, key=len, reverse=True):
        if module.startswith(prefix):
            return _describers[prefix](dispatcher, tuple(args))
    return None


def terminal_writer(stream=None) -> Callable[[str, bool], None]:
    """``show(text, final)`` for a stream: redraws one line on a terminal, else prints the
    first and the final text only."""
    out = stream if stream is not None else sys.stderr
    tty = hasattr(out, "isatty") and out.isatty()
    state = {"shown": False, "width": 0}

    def show(text: str, final: bool) -> None:
        if tty:
            out.write("\r" + text.ljust(state["width"]))
            state["width"] = len(text)
            if final:
                out.write("\n")
                state["width"] = 0
        elif final or not state["shown"]:
            out.write(text + "\n")
        state["shown"] = not final
        out.flush()

    return show


class CompileNotice(event.Listener):
    """The listener that shows the line (``show(text, final)``, default: stderr).

    Use as a context manager (installs and removes the listener) or ``install()`` /
    ``uninstall()``. Thread-safe: the line is drawn by a daemon thread while the
    compiling thread works.
    """

    def __init__(self, show: Callable[[str, bool], None] | None = None, merge_s: float = MERGE_S,
                 tick_s: float = TICK_S) -> None:
        self.show = show if show is not None else terminal_writer()
        self.merge_s, self.tick_s = merge_s, tick_s
        self._lock = threading.Lock()
        self._depth = 0
        self._label: str | None = None
        self._t0 = 0.0
        self._idle_since: float | None = None
        self._thread: threading.Thread | None = None
        self._wake = threading.Event()
        self.lines: list[str] = []
        """The final text of every line shown (for the caller's log and the tests)."""

    # numba's listener interface
    def on_start(self, ev) -> None:
        label = describe_compile(ev.data["dispatcher"], ev.data["args"])
        with self._lock:
            if self._depth == 0 and label is None:
                return
            self._depth += 1
            if self._depth > 1:
                return
            self._idle_since = None
            if self._thread is None:
                self._label, self._t0 = label, time.perf_counter()
                self._thread = threading.Thread(target=self._run, name="compile-notice", daemon=True)
                self._thread.start()
            elif label != self._label:
                self._label = f"{self._label}, {label}"

    def on_end(self, ev) -> None:
        with self._lock:
            if self._depth == 0:
                return
            self._depth -= 1
            if self._depth == 0:
                self._idle_since = time.perf_counter()
                self._wake.set()

    # the line
    def text(self, now: float | None = None) -> str:
        t = (time.perf_counter() if now is None else now) - self._t0
        return f"compiling {self._label} (first run only, cached in {config.CACHE_DIR}) {t:.0f} s"

    def _run(self) -> None:
        shown = False
        while True:
            self._wake.wait(self.tick_s if shown else self.merge_s)
            self._wake.clear()
            with self._lock:
                now = time.perf_counter()
                idle = self._idle_since
                done = idle is not None and now - idle >= self.merge_s
                if done:
                    text = self.text(idle)
                    self._thread, self._label = None, None
                else:
                    text = self.text(now)
            if done:
                assert idle is not None
                if shown or idle - self._t0 >= self.merge_s:
                    self.show(text, True)
                    self.lines.append(text)
                return
            if idle is None or shown:
                self.show(text, False)
                shown = True

    def wait(self, timeout: float = 5.0) -> None:
        """Wait until the line is finished (the compiles ended ``merge_s`` ago)."""
        t = self._thread
        if t is not None:
            t.join(timeout)

    def install(self) -> "CompileNotice":
        event.register("numba:compile", self)
        return self

    def uninstall(self) -> None:
        event.unregister("numba:compile", self)
        self.wait(self.merge_s + self.tick_s + 1.0)

    def __enter__(self) -> "CompileNotice":
        return self.install()

    def __exit__(self, *exc) -> None:
        self.uninstall()


class CompileCounter(event.Listener):
    """Counts the compiles of the SDK's jitted functions (those a describer claims, callees
    included) while installed; a context manager."""

    def __init__(self) -> None:
        self.compiles = 0

    def on_start(self, ev) -> None:
        if describe_compile(ev.data["dispatcher"], ev.data["args"]) is not None:
            self.compiles += 1

    def on_end(self, ev) -> None:
        pass

    def __enter__(self) -> "CompileCounter":
        event.register("numba:compile", self)
        return self

    def __exit__(self, *exc) -> None:
        event.unregister("numba:compile", self)
