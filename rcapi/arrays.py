"""Client arrays (API.md 4, 9): the rc*Pointer state and reading vertices at draw time.

A pointer is a Python buffer, or, while an RC_ARRAY_BUFFER is bound, a byte offset into
that buffer object (GL semantics: the array keeps reading the object's current store, also
after the buffer is unbound or its data replaced; the vendor's reset is the switch
buffer_pointer_reset). It is read at draw time as ``type``
says, ``stride`` bytes apart (0 = tightly packed), by the dtype rule of ``rcapi.typed``
(memory is read as its bytes, a numpy array of other numbers is converted to the type). An
array too short for the vertices a draw needs is RC_INVALID_VALUE, never a read past its
end; ``check_extent`` makes that check from the sizes alone, before anything is read.

Conversions to float (DESIGN 5: RC_BYTE signed; FIXED signed 16.16; normals honour type):
positions and texture coordinates take integer values as they are; normals and colours of
integer types are normalised as GL does ((2c + 1) / (2^b - 1) signed, c / (2^b - 1) unsigned).
The vendor's readings are switches of the profile (``read_as``, rcapi.compat); the bounds
check counts the bytes the reading takes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import args, typed
from .buffers import raw_bytes
from .constants import (RC_ARRAY_BUFFER, RC_BYTE, RC_COLOR_ARRAY, RC_FIXED, RC_FLOAT,
                        RC_MATRIX_INDEX_ARRAY_OES, RC_NORMAL_ARRAY, RC_POINT_SIZE_ARRAY_OES,
                        RC_TEXTURE_COORD_ARRAY, RC_UNSIGNED_BYTE, RC_VERTEX_ARRAY,
                        RC_WEIGHT_ARRAY_OES)
from .accepted import Enums
from .entry import api
from .errors import invalid_operation, invalid_value
from .typed import DTYPES


@dataclass(frozen=True)
class ArrayKind:
    name: str
    sizes: tuple[int, ...]
    types: Enums
    normalized: bool
    default_size: int
    needs_palette: bool = False


def _types(kind: str, names: str) -> Enums:
    return Enums.of(f"{kind} array type", names)


KINDS = {
    RC_VERTEX_ARRAY: ArrayKind("vertex", (2, 3, 4), _types("vertex", "RC_BYTE RC_SHORT RC_FIXED RC_FLOAT"),
                               False, 4),
    RC_NORMAL_ARRAY: ArrayKind("normal", (3,), _types("normal", "RC_BYTE RC_SHORT RC_FIXED RC_FLOAT"),
                               True, 3),
    RC_TEXTURE_COORD_ARRAY: ArrayKind("texcoord", (2, 3, 4),
                                      _types("texcoord", "RC_BYTE RC_SHORT RC_FIXED RC_FLOAT"), False, 4),
    RC_COLOR_ARRAY: ArrayKind("color", (4,), _types("color", """RC_BYTE RC_UNSIGNED_BYTE RC_SHORT
                                                    RC_UNSIGNED_SHORT RC_FIXED RC_FLOAT"""), True, 4),
    RC_MATRIX_INDEX_ARRAY_OES: ArrayKind("matrix index", tuple(range(1, 129)),
                                         _types("matrix index", "RC_UNSIGNED_BYTE RC_UNSIGNED_INT"),
                                         False, 0, True),
    RC_WEIGHT_ARRAY_OES: ArrayKind("weight", tuple(range(1, 129)), _types("weight", "RC_FIXED RC_FLOAT"),
                                   False, 0, True),
}
VENDOR_SIZES = {RC_VERTEX_ARRAY: 3, RC_TEXTURE_COORD_ARRAY: 2}
"""The one size each of these arrays takes under the ``array_sizes`` switch (the vendor's)."""
CLIENT_STATES = Enums.of("client array", """RC_VERTEX_ARRAY RC_NORMAL_ARRAY RC_TEXTURE_COORD_ARRAY
    RC_COLOR_ARRAY RC_MATRIX_INDEX_ARRAY_OES RC_WEIGHT_ARRAY_OES RC_POINT_SIZE_ARRAY_OES""",
                         doc="RC_POINT_SIZE_ARRAY_OES is accepted and has no effect")


class ClientArray:
    """One array's pointer state; ``pointer`` is a Python buffer or None (NULL)."""

    def __init__(self, kind: ArrayKind) -> None:
        self.kind = kind
        self.enabled = False
        self.size = kind.default_size
        self.type = RC_FLOAT
        self.stride = 0
        self.pointer: object = None  # client memory: a numpy array, bytes, memoryview, array.array
        self.buffer = 0
        self.offset = 0

    @property
    def effective_stride(self) -> int:
        return self.stride or self.size * DTYPES[self.type].itemsize

    @property
    def is_null(self) -> bool:
        return self.pointer is None and self.buffer == 0

    def reset(self) -> None:
        self.size, self.type, self.stride = self.kind.default_size, RC_FLOAT, 0
        self.pointer, self.buffer, self.offset = None, 0, 0

    def _converted(self) -> bool:
        """The pointer is a numpy array of values that are converted to the type."""
        return not self.buffer and typed.is_values(self.pointer) \
            and self.pointer.dtype != DTYPES[self.type]

    def layout(self, ctx) -> tuple[int, int, int]:
        """(bytes the array holds as its type reads them, start offset, stride), no copy."""
        if self.buffer:
            return self.buffer_object(ctx).size, self.offset, self.effective_stride
        if self._converted():
            assert isinstance(self.pointer, np.ndarray)  # _converted: is_values(self.pointer)
            return self.pointer.size * DTYPES[self.type].itemsize, 0, self.effective_stride
        return raw_bytes(self.pointer, f"{self.kind.name} pointer").size, 0, self.effective_stride

    def buffer_object(self, ctx):
        return ctx.buffers.objects[self.buffer]

    def source(self, ctx, nbytes: int) -> np.ndarray:
        """The array's bytes as its type reads them, at least the first ``nbytes`` of them."""
        if self.buffer:
            store = self.buffer_object(ctx).store
            return np.frombuffer(store, dtype=np.uint8) if store else np.zeros(0, np.uint8)
        return typed.declared_bytes(self.pointer, self.type, f"{self.kind.name} array",
                                    -(-nbytes // DTYPES[self.type].itemsize))


class ArrayState:
    def __init__(self) -> None:
        self.arrays = {k: ClientArray(kind) for k, kind in KINDS.items()}
        self.point_size_enabled = False

    def __getitem__(self, which: int) -> ClientArray:
        return self.arrays[which]

    def forget_buffer(self, name: int) -> None:
        """Arrays sourced from a deleted buffer become NULL (API.md 1)."""
        for a in self.arrays.values():
            if a.buffer == name:
                a.reset()


def check_bounds(nbytes: int, offset: int, stride: int, esize: int, lo: int, hi: int,
                 what: str) -> int:
    """Bytes a read of vertices ``lo..hi`` needs from the start; RC_INVALID_VALUE past the end."""
    need = offset + hi * stride + esize
    if lo < 0 or need > nbytes:
        raise invalid_value(f"{what} array of {nbytes - offset} bytes is too short: vertex {hi} "
                            f"with stride {stride} needs {need - offset}")
    return need


def read_as(ctx, which: int) -> tuple[np.dtype, int]:
    """(C type, values per vertex) a draw reads the array's memory as: its type and size,
    or the vendor's reading under the profile's switches (rcapi.compat): ``normals_float``
    (3 float32 whatever the type), ``weights_float`` (RC_FIXED weights as float32),
    ``byte_unsigned`` (RC_BYTE positions and texture coordinates as uint8)."""
    a, has = ctx.arrays[which], ctx.compat.has
    if which == RC_NORMAL_ARRAY and has("normals_float"):
        return DTYPES[RC_FLOAT], 3
    if which == RC_WEIGHT_ARRAY_OES and a.type == RC_FIXED and has("weights_float"):
        return DTYPES[RC_FLOAT], a.size
    if which in (RC_VERTEX_ARRAY, RC_TEXTURE_COORD_ARRAY) and a.type == RC_BYTE and has("byte_unsigned"):
        return DTYPES[RC_UNSIGNED_BYTE], a.size
    return DTYPES[a.type], a.size


def check_extent(ctx, which: int, lo: int, hi: int) -> None:
    """The bounds check of a read of vertices ``lo..hi`` from the sizes alone (O(1))."""
    a = ctx.arrays[which]
    nbytes, offset, stride = a.layout(ctx)
    dtype, size = read_as(ctx, which)
    check_bounds(nbytes, offset, stride, size * dtype.itemsize, lo, hi, a.kind.name)


def _span(indices: np.ndarray | range) -> tuple[int, int]:
    """(smallest, largest) of non-empty indices; a range's from its ends."""
    if isinstance(indices, range):
        return min(indices[0], indices[-1]), max(indices[0], indices[-1])
    return int(indices.min()), int(indices.max())


def gather(raw: np.ndarray, offset: int, stride: int, size: int, dtype: np.dtype,
           indices: np.ndarray | range) -> np.ndarray:
    """(n, size) values of ``dtype`` for the vertices ``indices`` (bounds checked before).

    A strided view of ``raw`` holds one row per vertex up to the largest index (numpy checks
    that it fits); taking the rows copies only the values, where a gather of byte positions
    built an index array eight times the size of the data. Indices that are a run (the
    usual draw; a range of step 1 is one without a look at it) give a view of the rows
    instead of a copy: ``read`` converts what it gets.
    """
    rows = np.ndarray((_span(indices)[1] + 1, size), dtype=dtype, buffer=np.ascontiguousarray(raw),
                      offset=offset, strides=(stride, dtype.itemsize))
    if isinstance(indices, range):
        return rows[indices.start:indices.stop] if indices.step == 1 else rows[np.asarray(indices)]
    first = int(indices[0])
    if int(indices[-1]) - first == len(indices) - 1 and (np.diff(indices) == 1).all():
        return rows[first:first + len(indices)]
    return rows[indices]


def to_float(values: np.ndarray, type_: int, normalized: bool) -> np.ndarray:
    v = values.astype(np.float64)
    if type_ == RC_FIXED:
        return v / args.FIXED_ONE
    if type_ == RC_FLOAT or not normalized:
        return v
    bits = 8 * values.dtype.itemsize
    if values.dtype.kind == "i":
        return (2.0 * v + 1.0) / (2.0 ** bits - 1.0)
    return v / (2.0 ** bits - 1.0)


def read(ctx, which: int, indices: np.ndarray | range, keep_float32: bool = False) -> np.ndarray:
    """Float64 (n, size) values of an array for ``indices`` (vertex numbers, an array or a
    range); with ``keep_float32`` an array
    read as float32 gives its float32 values as they are (a view of client memory when the
    indices are a run: never written), for a caller that converts them where it stores them
    (every float32 is a float64: the same values, without a float64 copy between)."""
    a = ctx.arrays[which]
    dtype, size = read_as(ctx, which)
    if len(indices) == 0:
        vals = np.zeros((0, size), dtype=dtype)
    else:
        nbytes, offset, stride = a.layout(ctx)
        need = check_bounds(nbytes, offset, stride, size * dtype.itemsize, *_span(indices),
                            a.kind.name)
        vals = gather(a.source(ctx, need), offset, stride, size, dtype, indices)
    if which == RC_MATRIX_INDEX_ARRAY_OES:
        return vals.astype(np.int64)
    if dtype.kind == "f":
        return vals if keep_float32 else vals.astype(np.float64)
    if a.type == RC_FIXED and which == RC_TEXTURE_COORD_ARRAY and ctx.compat.has("fixed_texcoords"):
        return vals.astype(np.float64)  # the vendor forgot the 2^-16
    if a.type == RC_FIXED and which == RC_VERTEX_ARRAY and ctx.compat.has("fixed_unsigned"):
        return (vals.astype(np.int64) & 0xFFFFFFFF) / args.FIXED_ONE
    return to_float(vals, a.type, a.kind.normalized)


# entry points

def _client_state(array) -> int:
    return CLIENT_STATES.check(args.enum(array, "array"))


@api(accepts={"array": CLIENT_STATES})
def rcEnableClientState(ctx, array) -> None:
    array = _client_state(array)
    if array == RC_POINT_SIZE_ARRAY_OES:
        ctx.arrays.point_size_enabled = True
    else:
        ctx.arrays[array].enabled = True


@api(accepts={"array": CLIENT_STATES})
def rcDisableClientState(ctx, array) -> None:
    array = _client_state(array)
    if array == RC_POINT_SIZE_ARRAY_OES:
        ctx.arrays.point_size_enabled = False
    else:
        ctx.arrays[array].enabled = False


def set_pointer(ctx, which: int, size, type_, stride, pointer) -> None:
    """The checks of API.md 4 / 9 in their order, then the state."""
    kind = KINDS[which]
    if kind.needs_palette and not ctx.matrices.palette_enabled:
        raise invalid_operation(f"{kind.name} pointer while the matrix palette is disabled")
    size, type_, stride = args.integer(size, "size"), args.enum(type_, "type"), args.integer(stride, "stride")
    kind.types.check(type_)
    vendor_size = VENDOR_SIZES.get(which) if ctx.compat.has("array_sizes") else None
    if vendor_size is not None and size != vendor_size:
        raise invalid_value(f"{kind.name} array size {size}: expected {vendor_size} (the vendor's "
                            "only size, switch array_sizes)")
    if size not in kind.sizes:
        raise invalid_value(f"{kind.name} array size {size}: expected one of {kind.sizes[0]}.."
                            f"{kind.sizes[-1]}" if len(kind.sizes) > 1 else
                            f"{kind.name} array size {size}: expected {kind.sizes[0]}")
    if stride < 0:
        raise invalid_value(f"stride {stride}: must be >= 0")
    vbo = ctx.buffers.bound[RC_ARRAY_BUFFER]
    if vbo:
        if pointer is None:
            pointer = 0
        if not isinstance(pointer, (int, np.integer)) or isinstance(pointer, bool):
            raise TypeError(f"{kind.name} pointer: with an RC_ARRAY_BUFFER bound the pointer is a "
                            f"byte offset (int), not {type(pointer).__name__}")
        pointer = int(pointer)
        obj = ctx.buffers.objects[vbo]
        if obj.store is None:
            raise invalid_operation("the bound RC_ARRAY_BUFFER has no store (rcBufferData first)")
        if pointer < 0 or pointer >= obj.size:
            raise invalid_value(f"offset {pointer} outside the buffer store of {obj.size} bytes")
    elif pointer is not None:
        if isinstance(pointer, (int, np.integer)):
            raise TypeError(f"{kind.name} pointer: an int is a buffer offset and needs a bound "
                            "RC_ARRAY_BUFFER; pass a Python buffer (numpy array, bytes, ...)")
        typed.check_pointer(pointer, type_, f"{kind.name} pointer")
    a = ctx.arrays[which]
    a.size, a.type, a.stride = size, type_, stride
    if vbo:
        a.pointer, a.buffer, a.offset = None, vbo, pointer
    else:
        a.pointer, a.buffer, a.offset = pointer, 0, 0


@api(accepts={"type": KINDS[RC_VERTEX_ARRAY].types})
def rcVertexPointer(ctx, size, type, stride, pointer) -> None:
    set_pointer(ctx, RC_VERTEX_ARRAY, size, type, stride, pointer)


@api(accepts={"type": KINDS[RC_NORMAL_ARRAY].types})
def rcNormalPointer(ctx, type, stride, pointer) -> None:
    set_pointer(ctx, RC_NORMAL_ARRAY, 3, type, stride, pointer)


@api(accepts={"type": KINDS[RC_TEXTURE_COORD_ARRAY].types})
def rcTexCoordPointer(ctx, size, type, stride, pointer) -> None:
    set_pointer(ctx, RC_TEXTURE_COORD_ARRAY, size, type, stride, pointer)


@api(accepts={"type": KINDS[RC_COLOR_ARRAY].types})
def rcColorPointer(ctx, size, type, stride, pointer) -> None:
    set_pointer(ctx, RC_COLOR_ARRAY, size, type, stride, pointer)


@api(accepts={"type": KINDS[RC_MATRIX_INDEX_ARRAY_OES].types})
def rcMatrixIndexPointerOES(ctx, size, type, stride, pointer) -> None:
    set_pointer(ctx, RC_MATRIX_INDEX_ARRAY_OES, size, type, stride, pointer)


@api(accepts={"type": KINDS[RC_WEIGHT_ARRAY_OES].types})
def rcWeightPointerOES(ctx, size, type, stride, pointer) -> None:
    set_pointer(ctx, RC_WEIGHT_ARRAY_OES, size, type, stride, pointer)
