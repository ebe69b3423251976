"""RCFramework: the vendor's sample framework (Programming Guide, appendix A) in Python.

The guide's programs subclass the framework, give it a title and a size, and override
three hooks; the framework owns the context and the frame loop::

    class Tutorial(RCFramework):
        title, width, height = "Programming Guide - Translate", 800, 480

        def on_initialize(self) -> bool:      # OnIntialize: once, after the context exists
            rcuLookAt(0, 0, 4, 0, 0, 0, 0, 1, 0) ...
            return True

        def on_draw(self) -> bool:            # OnDraw: once per frame; False stops the loop
            self.i += 1
            if self.is_test_mode() and self.i > 3:
                return False
            ...
            return True

    if __name__ == "__main__":
        Tutorial.main()                       # command line: --frames --size --out --device --window

As the vendor framework does, the framework calls ``rcDepthBounce(10)`` before
``on_initialize`` (where the profile's initial value differs), and every ``on_draw`` that
returns True is followed by ``rcFinish()`` (the vendor calls rcFinish and eglSwapBuffers
after OnDraw; the swap's effect on the next rcFinish is kept, so the ``finish_skip``
switch renders every frame here too). The framework
then reads the frame back (``rcReadPixels``), records its times and triangle count
(``FrameLog``), and writes ``<out>/<name>_<frame>.png`` (Pillow) or shows it in a window.

* **Test mode** (the default of a headless run): ``is_test_mode()`` is True and the framework
  stops after 3 frames, as the vendor's test mode; the guide's ``OnDraw`` counters stop
  there too. ``frames=N`` runs N frames with the test mode off.
* **Window**: ``window=True`` (``--window``) shows the frames in a tkinter window when tkinter
  imports and ``DISPLAY`` is set; otherwise the run says why and goes on headless. A window
  run without ``frames`` goes on until ``on_draw`` returns False or the window is closed.
* **Times** (``FrameLog``, seconds): ``api`` = ``on_draw`` and rcFinish outside the driver
  (the API's primitive assembly to world space and its state hand-over); ``build``,
  ``upload``, ``render``, ``readback`` = the driver's ``FrameTimes`` of the frame (dynamic
  kd-tree build and encoding, memory and register writes, device render, framebuffer
  read); ``pixels`` = rcReadPixels; ``total`` = all of them (not the PNG write). With
  several boards ``boards`` holds the driver's per-card figures (``BoardFigures``).
  ``RunLog.init`` holds ``on_initialize`` (texture uploads, the static tree build).
* **Compile line**: while the numba kernels of the kd-tree builder or the device compile
  (a cold cache, a new precision or unit set), one updating line on stderr says so
  (``rcsdk.jitnotice``); ``compile_line`` of ``run`` replaces its output or turns it off.
* An API error (``rcGetError() != RC_NO_ERROR``) after ``on_initialize`` or a frame stops
  the run with ``RCFrameworkError`` naming the error and its reason (``strict=False`` only
  prints it), so a port that makes a wrong call does not pass unnoticed.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from rcsdk.jitnotice import CompileNotice

from .constants import RC_NO_ERROR, RC_RGB, RC_UNSIGNED_BYTE
from .context import Context
from .errors import ERROR_NAMES
from .frame import FrameRecord

TEST_MODE_FRAMES = 3
FRAMEWORK_DEPTH_BOUNCE = 10
"""The vendor's framework calls rcDepthBounce(10) before OnInitialize (API.md 0.5): the
depth bounce its programs see whatever the profile's initial value (switch depth_bounce).
The call is made only where it changes something (not in the gl profile, whose initial
value is 10), so the command streams' call lists of the gl profile stay as they were."""


class RCFrameworkError(RuntimeError):
    """An example made an API error (the code and the reason are in the message)."""


@dataclass
class FrameLog:
    """One frame: triangles handed to the driver and where the time went (seconds)."""

    index: int
    triangles: int
    static_triangles: int
    dynamic_triangles: int
    total: float = 0.0
    api: float = 0.0
    build: float = 0.0
    upload: float = 0.0
    render: float = 0.0
    readback: float = 0.0
    pixels: float = 0.0
    path: str | None = None
    image: np.ndarray | None = field(default=None, repr=False)
    boards: object = field(default=None, repr=False)
    """The driver's BoardFigures with several boards (each card's blocks, ticks, board time;
    the bytes broadcast), None with one device."""


@dataclass
class RunLog:
    """One run of an example: its frames, the initialisation and the whole time."""

    name: str
    title: str
    width: int
    height: int
    device: str | None
    init: float = 0.0
    static_build: float = 0.0
    static_upload: float = 0.0
    total: float = 0.0
    frames: list[FrameLog] = field(default_factory=list)

    @property
    def images(self) -> list[np.ndarray | None]:  # None: a frame of a run with keep_images=False
        return [f.image for f in self.frames]

    @property
    def triangles(self) -> int:
        return max((f.triangles for f in self.frames), default=0)

    def summary(self) -> str:
        lines = [f"{self.name}: {self.title!r} {self.width}x{self.height}, "
                 f"init {self.init * 1e3:.1f} ms"]
        for f in self.frames:
            lines.append(f"  frame {f.index}: {f.triangles} triangles, {f.total * 1e3:.1f} ms "
                         f"(api {f.api * 1e3:.1f}, build {f.build * 1e3:.1f}, upload "
                         f"{f.upload * 1e3:.1f}, render {f.render * 1e3:.1f}, readback "
                         f"{f.readback * 1e3:.1f}, rcReadPixels {f.pixels * 1e3:.1f})"
                         + (f" -> {f.path}" if f.path else ""))
        return "\n".join(lines)


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"size {text!r}: expected WIDTHxHEIGHT, e.g. 800x480") from err
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size {text!r}: width and height must be >= 1")
    return w, h


class _Window:
    """A tkinter window that shows each frame; ``closed`` once the user closes it."""

    def __init__(self, title: str, width: int, height: int) -> None:
        import tkinter
        self.tk = tkinter
        self.root = tkinter.Tk()
        self.root.title(title)
        self.root.protocol("WM_DELETE_WINDOW", self._close)
        self._photo = tkinter.PhotoImage(width=width, height=height)  # blank until frame 0
        self.label = tkinter.Label(self.root, image=self._photo)
        self.label.pack()
        self.closed = False
        self.pump()

    def _close(self) -> None:
        self.closed = True

    def show(self, image: np.ndarray) -> None:
        h, w = image.shape[:2]
        ppm = b"P6 %d %d 255\n" % (w, h) + np.ascontiguousarray(image[..., :3]).tobytes()
        self._photo = self.tk.PhotoImage(data=ppm, format="PPM")
        self.label.configure(image=self._photo)
        self.pump()

    def pump(self) -> None:
        if not self.closed:
            self.root.update()

    def wait_closed(self) -> None:
        while not self.closed:
            self.pump()
            time.sleep(0.02)

    def destroy(self) -> None:
        try:
            self.root.destroy()
        except self.tk.TclError:
            pass


def window_unavailable() -> str | None:
    """None when a tkinter window can be opened, else the reason."""
    try:
        import tkinter  # noqa: F401
    except ImportError as e:
        return f"tkinter does not import ({e})"
    if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
        return "DISPLAY is not set"
    return None


def _module_name(cls) -> str:
    """The module of ``cls`` by its import name, also when it runs as ``python -m``."""
    mod = cls.__module__
    if mod == "__main__":
        spec = getattr(sys.modules["__main__"], "__spec__", None)
        if spec is not None and spec.name:
            return spec.name
        path = getattr(sys.modules["__main__"], "__file__", None) or "main"
        return os.path.splitext(os.path.basename(path))[0]
    return mod


class RCFramework:
    """The sample framework: subclass it, set ``title``/``width``/``height``, override the hooks."""

    title = "RayCore"
    width = 800
    height = 480
    name: str | None = None  # file names out/<name>_<frame>.png; default: the module's name

    def __init__(self, title: str | None = None, width: int | None = None,
                 height: int | None = None) -> None:
        if title is not None:
            self.title = title
        if width is not None:
            self.width = int(width)
        if height is not None:
            self.height = int(height)
        if self.name is None:
            self.name = _module_name(type(self)).rsplit(".", 1)[-1]
        self.context: Context | None = None
        self.frame_index = 0
        self._test_mode = True

    # the vendor's accessors
    def Width(self) -> int:  # noqa: N802 (vendor name)
        return self.width

    def Height(self) -> int:  # noqa: N802 (vendor name)
        return self.height

    def is_test_mode(self) -> bool:
        """The vendor's IsTestMode(): True in a 3-frame test run."""
        return self._test_mode

    IsTestMode = is_test_mode

    # the hooks (the vendor's OnIntialize, OnDraw, OnRelease)
    def on_initialize(self) -> bool:
        return True

    def on_draw(self) -> bool:
        return True

    def on_release(self) -> None:
        pass

    # the loop
    def run(self, frames: int | None = None, out_dir: str | None = "out", device: str | None = None,
            window: bool = False, keep_images: bool = True, strict: bool = True,
            log=None, progress=None, compile_line=None) -> RunLog:
        """Initialise, draw frames, release; returns the RunLog.

        ``frames=None`` is the test mode (3 frames, ``is_test_mode()`` True); ``frames=N``
        draws at most N frames with the test mode off. ``out_dir=None`` writes no PNG.
        ``log`` is a callable for messages (default: print to stderr); ``progress(frame_log)``
        is called after each frame. ``compile_line``: None shows the compile line on stderr,
        False shows none, a callable ``show(text, final)`` gets it (``rcsdk.jitnotice``).
        """
        if compile_line is False:
            return self._run(frames, out_dir, device, window, keep_images, strict, log, progress)
        with CompileNotice(compile_line):
            return self._run(frames, out_dir, device, window, keep_images, strict, log, progress)

    def _run(self, frames, out_dir, device, window, keep_images, strict, log, progress) -> RunLog:
        say = log if log is not None else (lambda msg: print(msg, file=sys.stderr))
        self._test_mode = frames is None
        limit: int | None = TEST_MODE_FRAMES if frames is None else int(frames)
        win = None
        if window:
            why = window_unavailable()
            if why is None:
                try:
                    win = _Window(self.title, self.width, self.height)
                except Exception as e:  # a display that refuses the connection, a broken Tk
                    why = f"tkinter could not open a window ({e})"
            if why is not None:
                say(f"{self.name}: no window: {why}; rendering headless"
                    + (f" into {out_dir}/" if out_dir else ""))
            elif frames is None:
                self._test_mode, limit = False, None  # a window runs until closed
        assert self.name is not None  # __init__ gives it the module's name
        run = RunLog(self.name, self.title, self.width, self.height, device)
        t_run = time.perf_counter()
        self.context = ctx = Context(self.width, self.height, device=device)
        try:
            with ctx:
                assert ctx.driver is not None  # a Context made with render=True has one
                if ctx.options.depth_bounce != FRAMEWORK_DEPTH_BOUNCE:
                    ctx.rcDepthBounce(FRAMEWORK_DEPTH_BOUNCE)  # as the vendor's framework does
                t0 = time.perf_counter()
                uploads = ctx.driver.static_uploads
                ok = self.on_initialize()
                run.init = time.perf_counter() - t0
                if ctx.driver.static_uploads != uploads:
                    run.static_build, run.static_upload = ctx.driver.times.build, ctx.driver.times.upload
                self._check_errors("on_initialize", strict, say)
                if ok is False:
                    say(f"{self.name}: on_initialize returned False; nothing drawn")
                self.frame_index = 0
                while ok is not False and (limit is None or self.frame_index < limit):
                    if win is not None and win.closed:
                        break
                    f = self._frame(ctx, out_dir)
                    if f is None:
                        break
                    self._check_errors(f"frame {f.index}", strict, say)
                    if win is not None:
                        assert f.image is not None  # _frame sets it from rcReadPixels
                        win.show(f.image)
                    if not keep_images:
                        f.image = None
                    run.frames.append(f)
                    self.frame_index += 1
                    if progress is not None:
                        progress(f)
                if win is not None and limit is not None:
                    say(f"{self.name}: {len(run.frames)} frames drawn; close the window to end")
                    win.wait_closed()
                self.on_release()
        finally:
            if win is not None:
                win.destroy()
            self.context = None
        run.total = time.perf_counter() - t_run
        return run

    def _frame(self, ctx: Context, out_dir: str | None) -> FrameLog | None:
        t0 = time.perf_counter()
        if self.on_draw() is False:
            return None
        t1 = time.perf_counter()
        ctx.rcFinish()
        ctx.frame.swapped()  # the vendor's eglSwapBuffers after rcFinish
        t2 = time.perf_counter()
        # rcFinish recorded the frame unless it failed before (an open static scene in the
        # first frame, error checking off): then, as before, rec is None and len(rec.static)
        # raises AttributeError
        rec, d = cast(FrameRecord, ctx.last_frame), ctx.driver
        assert d is not None  # _run made the context with render=True
        img = ctx.framebuffer
        h, w = (img.shape[:2] if img is not None else (0, 0))
        image = ctx.rcReadPixels(0, 0, w, h, RC_RGB, RC_UNSIGNED_BYTE)
        t3 = time.perf_counter()
        times = d.times
        f = FrameLog(self.frame_index, len(rec.static) + len(rec.dynamic), len(rec.static),
                     len(rec.dynamic), build=times.build, upload=times.upload,
                     render=times.render, readback=times.readback, boards=d.board_figures)
        driver_part = f.build + f.upload + f.render + f.readback
        f.api = (t1 - t0) + max(0.0, (t2 - t1) - driver_part)
        f.pixels = t3 - t2
        f.total = t3 - t0
        f.image = image
        if out_dir:
            from PIL import Image
            os.makedirs(out_dir, exist_ok=True)
            f.path = os.path.join(out_dir, f"{self.name}_{f.index}.png")
            Image.fromarray(image).save(f.path)
        return f

    def _check_errors(self, where: str, strict: bool, say) -> None:
        ctx = self.context
        assert ctx is not None  # called by _run, which holds the context
        why = ctx.errors.why
        code = ctx.rcGetError()
        if code != RC_NO_ERROR:
            msg = (f"{self.name}: API error {ERROR_NAMES.get(code, hex(code))} in {where}"
                   + (f": {why}" if why else ""))
            if strict:
                raise RCFrameworkError(msg)
            say(msg)

    # the command line
    @classmethod
    def arg_parser(cls) -> argparse.ArgumentParser:
        doc = (sys.modules[cls.__module__].__doc__ or cls.__doc__ or cls.title).strip()
        p = argparse.ArgumentParser(prog=f"python -m {_module_name(cls)}", description=doc,
                                    formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("--frames", type=int, default=None,
                       help="frames to draw (default: the test mode, 3 frames)")
        p.add_argument("--size", type=_parse_size, default=None,
                       help=f"WIDTHxHEIGHT (default {cls.width}x{cls.height})")
        p.add_argument("--out", default="out", help="folder of the PNGs (default out/)")
        p.add_argument("--no-png", action="store_true", help="write no PNG")
        p.add_argument("--device", default=None,
                       help="device URL (default: RC_DEVICE, else inproc://)")
        p.add_argument("--window", action="store_true",
                       help="show the frames in a window (tkinter, needs DISPLAY)")
        p.add_argument("--quiet", action="store_true", help="print nothing but errors")
        return p

    @classmethod
    def main(cls, argv: list[str] | None = None) -> RunLog:
        """Parse the command line, run, print the frame log; returns the RunLog."""
        a = cls.arg_parser().parse_args(argv)
        w, h = a.size if a.size is not None else (cls.width, cls.height)
        app = cls(width=w, height=h)
        if a.frames is not None and a.frames < 0:
            raise SystemExit("--frames must be >= 0")
        try:
            run = app.run(frames=a.frames, out_dir=None if a.no_png else a.out, device=a.device,
                          window=a.window)
        except RCFrameworkError as e:
            raise SystemExit(str(e)) from e
        if not a.quiet:
            print(run.summary())
        return run
