"""A rendering context: the whole API state and one driver (DESIGN 4).

    with Context(400, 240) as ctx:        # current inside the block
        rcViewport(0, 0, 400, 240) ...

A Context is current in the thread that makes it from its creation (and again inside
``with``, in the thread that enters it); the module-level rc* functions act on the calling
thread's current context (``rcapi.entry``), and each is also a method: ``ctx.rcFinish()``.
``close()`` (and leaving ``with``) releases the device; any rc* call on a closed context
raises ``ContextClosed``.
Its width and height are its surface, as an EGL surface is: the viewport starts as
(0, 0, width, height). ``device`` is a device URL (else RC_DEVICE, else inproc://), or several boards: a list of
URLs or one string of them separated by commas (RC_DEVICE may hold one too); the driver
spreads every frame over them (HARDWARE.md 8, docs/cluster.md) and the application changes
nothing else; ``rcGetIntegerv(RC_BOARD_COUNT)`` says how many there are;
``render=False`` makes a context without a device: every call behaves the same, rcFinish
records the frame (``last_frame``) but renders nothing (for tests of the geometry).
``precision`` picks the device model's precision variant (DESIGN 6, docs/precision.md):
the argument, else the URL's ``?precision=``, else ``RC_PRECISION``, else the device's own
(f24 by default); ``set_precision`` switches it later without a new scene upload, and
``rcGetString(RC_PRECISION_SIMX)`` names the active one.
``compat`` picks the convention profile (``rcapi.compat``, docs/api.md): ``"gl"`` (the
default), ``"vendor"``, or single switches (``"vendor,-lookat"``, ``"gl,+pixel_corners"``):
the argument, else the URL's ``?compat=``, else ``RC_COMPAT``, else ``gl``; ``ctx.compat``
holds it and ``rcGetString(RC_COMPAT_PROFILE)`` names it.
``error_checking=True`` (default: on when ``RC_ERROR_CHECKING`` is 1) raises every API
error as ``rcapi.RCError`` at the failing call instead of recording it for rcGetError.
"""
from __future__ import annotations

import functools
import os
from collections.abc import Sequence

import numpy as np

from rchal import open_hals
from rchal.spec.registers import VARIANTS
from rcddk.driver import Driver

from .arrays import ArrayState
from . import compat as _compat
from .buffers import BufferState
from .camera import MAX_VIEWPORT, CameraState
from .entry import REGISTRY, make_current, peek_current
from .errors import ErrorSlot
from .frame import DeviceSync, FrameRecord, FrameState
from .lights import LightTable
from .materials import MaterialTable
from .matrices import MatrixState
from .options import VENDOR_DEPTH_BOUNCE, OptionState
from .textures import TextureState

PRECISION_ENV = "RC_PRECISION"
ERROR_CHECKING_ENV = "RC_ERROR_CHECKING"


def _error_checking(asked: bool | None) -> bool:
    if asked is not None:
        return bool(asked)
    v = os.environ.get(ERROR_CHECKING_ENV, "0")
    if v not in ("0", "1"):
        raise ValueError(f"{ERROR_CHECKING_ENV}={v!r}: expected 0 or 1")
    return v == "1"


class Context:
    def __init__(self, width: int = 800, height: int = 480, device: str | Sequence[str] | None = None,
                 render: bool = True, precision: str | None = None,
                 error_checking: bool | None = None, compat: str | None = None) -> None:
        if not (isinstance(width, int) and isinstance(height, int)):
            raise TypeError(f"context size must be integers, not {width!r} x {height!r}")
        if not (1 <= width <= MAX_VIEWPORT and 1 <= height <= MAX_VIEWPORT):
            raise ValueError(f"context size {width}x{height}: 1..{MAX_VIEWPORT} each")
        if precision is not None and precision not in VARIANTS:
            raise ValueError(f"precision {precision!r}: expected one of {', '.join(VARIANTS)}")
        if compat is not None:
            _compat.parse(compat)  # a bad argument fails before a device is opened
        self.width, self.height = width, height
        self.closed = False
        self.error_checking = _error_checking(error_checking)
        self.errors = ErrorSlot()
        self.matrices = MatrixState()
        self.camera = CameraState(width, height)
        self.buffers = BufferState()
        self.arrays = ArrayState()
        self.materials = MaterialTable()
        self.textures = TextureState()
        self.lights = LightTable()
        self.options = OptionState()
        self.frame = FrameState()
        self.driver = None
        self.compat: _compat.Profile = _compat.GL
        self._precision = precision or os.environ.get(PRECISION_ENV) or None
        if render:
            hals = open_hals(device)
            wanted = precision or getattr(hals[0].transport, "precision", None) \
                or os.environ.get(PRECISION_ENV) or None
            try:
                if wanted is not None and wanted not in VARIANTS:
                    raise ValueError(f"{PRECISION_ENV}={wanted!r}: expected one of {', '.join(VARIANTS)}")
                asked = {getattr(h.transport, "compat", None) for h in hals} - {None}
                if len(asked) > 1:
                    raise ValueError(f"the boards' URLs ask for different convention profiles "
                                     f"({', '.join(sorted(map(str, asked)))}); a context has one")
                self.compat = _compat.choose(compat, asked.pop() if asked else None)
                self.driver = Driver(hals, width, height, precision=wanted)
            except ValueError:
                for hal in hals:
                    hal.close()
                raise
        else:
            self.compat = _compat.choose(compat, None)
        if self.compat.has("depth_bounce"):
            self.options.depth_bounce = VENDOR_DEPTH_BOUNCE
        self.sync = DeviceSync(self.driver)
        self.framebuffer: np.ndarray | None = None
        self.last_frame: FrameRecord | None = None
        self._previous: list[Context | None] = []
        self._replaced = peek_current()  # what ``with`` restores when it enters a new context
        make_current(self)

    def __getattr__(self, name: str):
        f = REGISTRY.get(name)
        if f is None:
            raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")
        return functools.partial(f, self)

    def __enter__(self) -> "Context":
        prev = peek_current()
        self._previous.append(self._replaced if prev is self else prev)
        make_current(self)
        return self

    def __exit__(self, *exc) -> None:
        make_current(self._previous.pop() if self._previous else None)
        self.close()

    @property
    def precision(self) -> str:
        """The active precision variant (the device's; without a device, the one asked for)."""
        if self.driver is not None:
            return self.driver.precision
        return self._precision or VARIANTS[0]

    def set_precision(self, name: str) -> None:
        """Switch the device's precision variant; the scene stays on the device (DESIGN 6)."""
        if name not in VARIANTS:
            raise ValueError(f"precision {name!r}: expected one of {', '.join(VARIANTS)}")
        if self.driver is not None:
            self.driver.set_precision(name)
        self._precision = name

    def close(self) -> None:
        """Release the device link; every later rc* call on this context raises
        ``ContextClosed`` (closing twice is harmless)."""
        self.closed = True
        if self.driver is not None:
            try:
                self.driver.close()
            finally:
                self.driver = None
                self.sync.driver = None

    def pending_triangles(self):
        """The dynamic triangles drawn since the last frame (world space)."""
        return self.frame.dynamic_set()

    def __repr__(self) -> str:
        state = "closed" if self.closed else "no device" if self.driver is None else "device"
        return f"Context({self.width}x{self.height}, {state})"
