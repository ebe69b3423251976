"""Matrix stacks (API.md 6): MODELVIEW, PROJECTION, TEXTURE (depth 32 each) and the
OES matrix palette (128 matrices).

Matrices are float64 4x4 in math orientation (``M @ v`` for column vectors); the API's
16-value arrays are GL column-major. Transforms post-multiply, as in GL. The modelview
maps object to world space; the projection is stored and queryable, never used for
rendering (API.md 0.3).
"""
from __future__ import annotations

import math

import numpy as np

from . import args
from .constants import (RC_MATRIX_PALETTE_OES, RC_MODELVIEW, RC_PROJECTION, RC_STACK_OVERFLOW,
                        RC_STACK_UNDERFLOW, RC_TEXTURE)
from .accepted import Enums
from .entry import api
from .errors import RCError, invalid_operation

MAX_STACK_DEPTH = 32
PALETTE_SIZE = 128
_IDENTITY = np.eye(4)
_IDENTITY.flags.writeable = False
"""The palette's initial matrix, shared read-only: a palette entry is only ever replaced, and
128 fresh np.eye(4) per context were a third of making one."""
STACK_MODES = (RC_MODELVIEW, RC_PROJECTION, RC_TEXTURE)
MODES = Enums.of("matrix mode", "RC_MODELVIEW RC_PROJECTION RC_TEXTURE RC_MATRIX_PALETTE_OES",
                 doc="RC_MATRIX_PALETTE_OES needs rcEnable(RC_MATRIX_PALETTE_OES), else "
                     "RC_INVALID_OPERATION")


class MatrixStack:
    """The current matrix plus up to 31 saved ones; ``depth`` counts the current one.

    ``slots`` keeps what each push wrote into the vendor's stack array (slot i: the matrix
    pushed from depth i + 1), which its matrix queries return (switch matrix_query)."""

    def __init__(self) -> None:
        self.top = np.eye(4)
        self.saved: list[np.ndarray] = []
        self.slots: dict[int, np.ndarray] = {}

    @property
    def depth(self) -> int:
        return len(self.saved) + 1

    def push(self) -> None:
        self.slots[len(self.saved)] = self.top.copy()
        self.saved.append(self.top.copy())

    def vendor_slot(self) -> np.ndarray:
        """The stack slot at the current depth: zeros until a push wrote it (the vendor's
        matrix query)."""
        return self.slots.get(len(self.saved), np.zeros((4, 4)))


class MatrixState:
    def __init__(self) -> None:
        self.stacks = {m: MatrixStack() for m in STACK_MODES}
        self.mode = RC_MODELVIEW
        self.palette = [_IDENTITY] * PALETTE_SIZE
        self.palette_enabled = False
        self.palette_index = 0

    @property
    def modelview(self) -> np.ndarray:
        return self.stacks[RC_MODELVIEW].top

    @property
    def texture(self) -> np.ndarray:
        return self.stacks[RC_TEXTURE].top

    def reset_frame(self) -> None:
        """Modelview and texture matrices back to identity (after a frame, API.md 0.3)."""
        self.stacks[RC_MODELVIEW].top = np.eye(4)
        self.stacks[RC_TEXTURE].top = np.eye(4)

    def in_palette(self) -> bool:
        return self.mode == RC_MATRIX_PALETTE_OES

    def _check_palette(self) -> None:
        if not self.palette_enabled:
            raise invalid_operation("matrix mode RC_MATRIX_PALETTE_OES while the palette is disabled")

    def load(self, m: np.ndarray) -> None:
        if self.in_palette():
            self._check_palette()
            self.palette[self.palette_index] = m.copy()
        else:
            self.stacks[self.mode].top = m.copy()

    def mult(self, m: np.ndarray) -> None:
        if self.in_palette():
            self._check_palette()
            self.palette[self.palette_index] = self.palette[self.palette_index] @ m
        else:
            s = self.stacks[self.mode]
            s.top = s.top @ m

    def transform(self, m: np.ndarray) -> None:
        """Translate / rotate / scale: ignored (no error) in palette mode (API.md 6)."""
        if not self.in_palette():
            s = self.stacks[self.mode]
            s.top = s.top @ m


# matrices of the transforms (math orientation)

def from_gl(m16: np.ndarray) -> np.ndarray:
    """16 column-major values -> 4x4 math orientation."""
    return np.asarray(m16, dtype=np.float64).reshape(4, 4).T.copy()


def to_gl(m: np.ndarray) -> np.ndarray:
    return np.asarray(m, dtype=np.float64).T.ravel()


def translation(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scaling(x: float, y: float, z: float) -> np.ndarray:
    return np.diag([x, y, z, 1.0])


def rotation(angle: float, x: float, y: float, z: float) -> np.ndarray | None:
    """GL's rotation by ``angle`` degrees about the normalised axis; None for a null axis."""
    ln = math.sqrt(x * x + y * y + z * z)
    if not ln > 1e-4:
        return None
    x, y, z = x / ln, y / ln, z / ln
    a = math.radians(angle)
    c, s = math.cos(a), math.sin(a)
    t = 1.0 - c
    m = np.eye(4)
    m[:3, :3] = [[x * x * t + c, x * y * t - z * s, x * z * t + y * s],
                 [y * x * t + z * s, y * y * t + c, y * z * t - x * s],
                 [z * x * t - y * s, z * y * t + x * s, z * z * t + c]]
    return m


def normal_matrix(m: np.ndarray) -> np.ndarray:
    """3x3 that maps normals: inverse transpose, or the cofactor matrix when singular."""
    a = m[:3, :3]
    det = np.linalg.det(a)
    if det != 0 and np.isfinite(det):
        return np.linalg.inv(a).T
    return np.array([[a[(i + 1) % 3, (j + 1) % 3] * a[(i + 2) % 3, (j + 2) % 3]
                      - a[(i + 1) % 3, (j + 2) % 3] * a[(i + 2) % 3, (j + 1) % 3]
                      for j in range(3)] for i in range(3)])


# entry points

@api(accepts={"mode": MODES})
def rcMatrixMode(ctx, mode) -> None:
    mode = args.enum(mode, "mode")
    if mode == RC_MATRIX_PALETTE_OES:
        if not ctx.matrices.palette_enabled:
            raise invalid_operation("RC_MATRIX_PALETTE_OES needs rcEnable(RC_MATRIX_PALETTE_OES)")
    else:
        MODES.check(mode)
    ctx.matrices.mode = mode


@api
def rcLoadIdentity(ctx) -> None:
    ctx.matrices.load(np.eye(4))


def _matrix_arg(ctx, m, kind: str) -> np.ndarray:
    return from_gl(args.values(m, 16, kind, "matrix", unsigned=ctx.compat.has("fixed_unsigned")))


@api
def rcLoadMatrixf(ctx, m) -> None:
    ctx.matrices.load(_matrix_arg(ctx, m, "f"))


@api
def rcLoadMatrixx(ctx, m) -> None:
    ctx.matrices.load(_matrix_arg(ctx, m, "x"))


@api
def rcMultMatrixf(ctx, m) -> None:
    ctx.matrices.mult(_matrix_arg(ctx, m, "f"))


@api
def rcMultMatrixx(ctx, m) -> None:
    ctx.matrices.mult(_matrix_arg(ctx, m, "x"))


def _rotate(ctx, angle, x, y, z) -> None:
    r = rotation(angle, x, y, z)
    if r is not None:
        ctx.matrices.transform(r)


@api
def rcRotatef(ctx, angle, x, y, z) -> None:
    _rotate(ctx, *(args.number(v) for v in (angle, x, y, z)))


@api
def rcRotatex(ctx, angle, x, y, z) -> None:
    _rotate(ctx, *(args.fixed(v, unsigned=ctx.compat.has("fixed_unsigned")) for v in (angle, x, y, z)))


@api
def rcScalef(ctx, x, y, z) -> None:
    ctx.matrices.transform(scaling(*(args.number(v) for v in (x, y, z))))


@api
def rcScalex(ctx, x, y, z) -> None:
    ctx.matrices.transform(scaling(*(args.fixed(v, unsigned=ctx.compat.has("fixed_unsigned")) for v in (x, y, z))))


@api
def rcTranslatef(ctx, x, y, z) -> None:
    ctx.matrices.transform(translation(*(args.number(v) for v in (x, y, z))))


@api
def rcTranslatex(ctx, x, y, z) -> None:
    ctx.matrices.transform(translation(*(args.fixed(v, unsigned=ctx.compat.has("fixed_unsigned")) for v in (x, y, z))))


@api
def rcPushMatrix(ctx) -> None:
    ms = ctx.matrices
    if ms.in_palette():
        return
    s = ms.stacks[ms.mode]
    if s.depth >= MAX_STACK_DEPTH:
        raise RCError(RC_STACK_OVERFLOW, f"matrix stack already {MAX_STACK_DEPTH} deep")
    s.push()


@api
def rcPopMatrix(ctx) -> None:
    ms = ctx.matrices
    if ms.in_palette():
        return
    s = ms.stacks[ms.mode]
    if not s.saved:
        raise RCError(RC_STACK_UNDERFLOW, "matrix stack at depth 1")
    s.top = s.saved.pop()


# OES matrix palette (API.md 9); the pointers are in rcapi.arrays

@api
def rcCurrentPaletteMatrixOES(ctx, index) -> None:
    index = args.enum(index, "matrixpaletteindex")
    if not ctx.matrices.palette_enabled:
        raise invalid_operation("the matrix palette is disabled")
    if not 0 <= index < PALETTE_SIZE:
        from .errors import invalid_value
        raise invalid_value(f"palette index {index}: expected 0..{PALETTE_SIZE - 1}")
    ctx.matrices.palette_index = index


@api
def rcLoadPaletteFromModelViewMatrixOES(ctx) -> None:
    ms = ctx.matrices
    if not ms.palette_enabled:
        raise invalid_operation("the matrix palette is disabled")
    ms.palette[ms.palette_index] = ms.modelview.copy()
