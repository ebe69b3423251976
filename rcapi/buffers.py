"""Buffer objects (API.md 1) and the reading of Python buffers as C memory.

A buffer object's store is a ``bytearray``. Name 0 exists from the start (``rcIsBuffer(0)``
is TRUE, as in the vendor code); binding 0 means no buffer. Client pointers are Python
buffers (numpy arrays, bytes, bytearray, array.array, memoryview): ``raw_bytes`` views
their bytes; ``rcapi.typed`` decides whether a typed pointer is read as those bytes or as
values converted to its type. A buffer object's data are always bytes.
"""
from __future__ import annotations

import numpy as np

from . import args
from .constants import (RC_ARRAY_BUFFER, RC_BUFFER_SIZE, RC_DYNAMIC_DRAW, RC_ELEMENT_ARRAY_BUFFER,
                        RC_OUT_OF_MEMORY, RC_STATIC_DRAW)
from .accepted import Enums
from .entry import api
from .names import NAME_LIMIT, count, lowest_free_names, names_arg
from .errors import RCError, invalid_operation, invalid_value

TARGETS = Enums.of("buffer target", "RC_ARRAY_BUFFER RC_ELEMENT_ARRAY_BUFFER")
MAX_BUFFER_SIZE = 2 ** 31 - 1
"""The largest store: RCsizeiptr is a signed 32-bit size on the vendor's target; larger is
RC_OUT_OF_MEMORY before anything is allocated (as is a failed host allocation)."""
USAGES = Enums.of("buffer usage", "RC_STATIC_DRAW RC_DYNAMIC_DRAW",
                  doc="rcBufferSubData needs RC_DYNAMIC_DRAW")
PARAMETERS = Enums.of("buffer parameter", "RC_BUFFER_SIZE RC_BUFFER_USAGE")


def raw_bytes(obj, what: str = "pointer") -> np.ndarray:
    """The bytes of a Python buffer as a read-only uint8 array (no copy when contiguous)."""
    if isinstance(obj, np.ndarray):
        if not obj.flags.c_contiguous:
            raise TypeError(f"{what}: a numpy array with strides {obj.strides} is not contiguous "
                            "memory; pass np.ascontiguousarray(a) (stride is given in bytes)")
        return obj.reshape(-1).view(np.uint8)
    if isinstance(obj, (str, int, float, list, tuple)):
        raise TypeError(f"{what} must be a Python buffer (numpy array, bytes, bytearray, "
                        f"array.array, memoryview), not {type(obj).__name__}")
    try:
        mv = memoryview(obj)
    except TypeError:
        raise TypeError(f"{what} must be a Python buffer (numpy array, bytes, bytearray, "
                        f"array.array, memoryview), not {type(obj).__name__}") from None
    if not mv.c_contiguous:
        raise TypeError(f"{what}: the buffer is not contiguous memory")
    return np.frombuffer(mv.cast("B") if mv.ndim else mv, dtype=np.uint8) if mv.nbytes else \
        np.zeros(0, np.uint8)


class BufferObject:
    def __init__(self) -> None:
        self.store: bytearray | None = None
        self.usage = RC_STATIC_DRAW

    @property
    def size(self) -> int:
        return 0 if self.store is None else len(self.store)


class BufferState:
    def __init__(self) -> None:
        self.objects: dict[int, BufferObject] = {0: BufferObject()}
        self.bound = {RC_ARRAY_BUFFER: 0, RC_ELEMENT_ARRAY_BUFFER: 0}

    def bound_object(self, target: int) -> BufferObject | None:
        name = self.bound[target]
        return self.objects[name] if name else None


def _target(target) -> int:
    return TARGETS.check(args.enum(target, "target"))


@api(on_error=lambda n, *a: [])
def rcGenBuffers(ctx, n, buffers=None) -> list[int]:
    names = lowest_free_names(ctx.buffers.objects, count(n), limit=NAME_LIMIT)
    for name in names:
        ctx.buffers.objects[name] = BufferObject()
    if buffers is not None:
        args.out(buffers, np.array(names, dtype=np.int64))
    return names


@api
def rcDeleteBuffers(ctx, n, buffers) -> None:
    bs = ctx.buffers
    for name in names_arg(n, buffers, "buffers"):
        if name == 0 or name not in bs.objects:
            continue
        if bs.bound[RC_ARRAY_BUFFER] == name:
            bs.bound[RC_ARRAY_BUFFER] = 0
        elif bs.bound[RC_ELEMENT_ARRAY_BUFFER] == name:
            bs.bound[RC_ELEMENT_ARRAY_BUFFER] = 0
        ctx.arrays.forget_buffer(name)
        del bs.objects[name]


@api(on_error=0)
def rcIsBuffer(ctx, buffer) -> int:
    return int(args.enum(buffer, "buffer") in ctx.buffers.objects)


@api(accepts={"target": TARGETS})
def rcBindBuffer(ctx, target, buffer) -> None:
    target = _target(target)
    buffer = args.enum(buffer, "buffer")
    if buffer < 0 or buffer > 0xFFFFFFFF:
        raise invalid_value(f"buffer name {buffer}")
    if buffer not in ctx.buffers.objects:
        ctx.buffers.objects[buffer] = BufferObject()
    previous = ctx.buffers.bound[target]
    ctx.buffers.bound[target] = buffer
    if buffer == 0 and previous and ctx.compat.has("buffer_pointer_reset"):
        ctx.arrays.forget_buffer(previous)  # the vendor: unbinding resets the arrays sourced from it


@api(accepts={"target": TARGETS, "usage": USAGES})
def rcBufferData(ctx, target, size, data, usage) -> None:
    target = _target(target)
    size = args.integer(size, "size")
    usage = USAGES.check(args.enum(usage, "usage"))
    if size <= 0:
        raise invalid_value(f"buffer size {size}")
    if data is None and ctx.compat.has("buffer_null_data"):
        raise invalid_value("data is NULL (the vendor refuses it: switch buffer_null_data)")
    raw = None if data is None else raw_bytes(data, "data")
    if raw is not None and raw.size < size:
        raise invalid_value(f"data holds {raw.size} bytes, size is {size}")
    obj = ctx.buffers.bound_object(target)
    if obj is None:
        raise invalid_operation("no buffer bound to the target")
    if size > MAX_BUFFER_SIZE:
        raise RCError(RC_OUT_OF_MEMORY, f"buffer size {size}: at most {MAX_BUFFER_SIZE} bytes")
    try:
        store = bytearray(size) if raw is None else bytearray(raw[:size])
    except MemoryError:
        raise RCError(RC_OUT_OF_MEMORY, f"no host memory for a buffer of {size} bytes") from None
    obj.store, obj.usage = store, usage
    if ctx.compat.has("buffer_pointer_reset"):
        ctx.arrays.forget_buffer(ctx.buffers.bound[target])  # the vendor: new data resets its arrays


@api(accepts={"target": TARGETS})
def rcBufferSubData(ctx, target, offset, size, data) -> None:
    target = _target(target)
    offset, size = args.integer(offset, "offset"), args.integer(size, "size")
    if offset < 0 or size <= 0 or data is None:
        raise invalid_value(f"offset {offset}, size {size}, data {'NULL' if data is None else 'set'}")
    raw = raw_bytes(data, "data")
    obj = ctx.buffers.bound_object(target)
    if obj is None or obj.usage != RC_DYNAMIC_DRAW or obj.store is None:
        raise invalid_operation("rcBufferSubData needs a bound buffer with a store and usage "
                                "RC_DYNAMIC_DRAW")
    if offset + size > obj.size:
        raise invalid_value(f"offset {offset} + size {size} past the store of {obj.size} bytes")
    if raw.size < size:
        raise invalid_value(f"data holds {raw.size} bytes, size is {size}")
    obj.store[offset:offset + size] = raw[:size].tobytes()


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcGetBufferParameteriv(ctx, target, pname, params=None):
    target = _target(target)
    pname = args.enum(pname, "pname")
    obj = ctx.buffers.bound_object(target)
    if obj is None:
        raise invalid_operation("no buffer bound to the target")
    v = obj.size if PARAMETERS.check(pname) == RC_BUFFER_SIZE else obj.usage
    return args.out(params, np.array([v], dtype=np.int32))
