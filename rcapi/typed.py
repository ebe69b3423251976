"""The dtype rule of client memory: what the bytes of a pointer argument are for its type.

A pointer argument (``rc*Pointer``, ``rcDrawElements`` indices, ``rcTexImage2D`` pixels)
comes with a declared type (``RC_FLOAT``, ``RC_UNSIGNED_SHORT``, ...). Following PyOpenGL's
convention:

* a numpy array of numbers whose dtype is not the declared type holds *values*: they are
  converted to the declared type (an int64 array passed as ``RC_FLOAT`` gives its numbers,
  not its bytes read as floats). A value the declared type cannot hold is
  ``RC_INVALID_VALUE``, never wrapped: an integer out of the type's range (an index over
  65535 for ``RC_UNSIGNED_SHORT``, a negative one for an unsigned type), a float that is not
  an integer for an integer type, a finite float that overflows float32 for ``RC_FLOAT``.
  ``RC_FIXED`` holds raw S15.16 words: a float array for it is a ``TypeError`` (as for the
  ``x`` functions), integers are taken as the words;
* ``bytes``, ``bytearray``, ``memoryview``, ``array.array``, numpy ``uint8`` arrays and
  structured (record) numpy arrays are *memory*: their bytes are read as the type says,
  little-endian, as C reads a pointer;
* a numpy array whose dtype is the declared type is both, and is read without a copy.

A stride counts bytes of the memory the declared type reads, as in C: for an array that
is converted, bytes of the converted copy (a float64 (n, 5) array passed as ``RC_FLOAT``
has stride 20, not 40), as PyOpenGL passes the converted array on.
"""
from __future__ import annotations

from typing import TypeGuard

import numpy as np

from .buffers import raw_bytes
from .constants import (RC_BYTE, RC_FIXED, RC_FLOAT, RC_INT, RC_SHORT, RC_UNSIGNED_BYTE,
                        RC_UNSIGNED_INT, RC_UNSIGNED_SHORT)
from .errors import constant_name, invalid_value

DTYPES: dict[int, np.dtype] = {
    RC_BYTE: np.dtype("i1"), RC_UNSIGNED_BYTE: np.dtype("u1"), RC_SHORT: np.dtype("<i2"),
    RC_UNSIGNED_SHORT: np.dtype("<u2"), RC_INT: np.dtype("<i4"),
    RC_UNSIGNED_INT: np.dtype("<u4"), RC_FIXED: np.dtype("<i4"), RC_FLOAT: np.dtype("<f4")}
"""The C type of each type constant, as little-endian numpy dtypes."""


def is_values(obj) -> TypeGuard[np.ndarray]:
    """A numpy array whose elements are numbers to convert (not raw memory)."""
    return isinstance(obj, np.ndarray) and obj.dtype.fields is None and obj.dtype.kind in "biuf" \
        and obj.dtype != np.uint8


def check_pointer(obj, type_: int, what: str) -> None:
    """The checks of a pointer that can be made when it is set: a ``TypeError`` for what
    cannot be read as the type at all."""
    if isinstance(obj, np.ndarray) and obj.dtype.fields is None and obj.dtype.kind not in "biufV":
        raise TypeError(f"{what}: a numpy array of {obj.dtype} values cannot be read as numbers")
    if type_ == RC_FIXED and is_values(obj) and obj.dtype.kind == "f":
        raise TypeError(f"{what}: a {obj.dtype} array for RC_FIXED; pass int32 S15.16 values "
                        "(value * 65536) or use RC_FLOAT")
    raw_bytes(obj, what)


def convert(a: np.ndarray, type_: int, what: str) -> np.ndarray:
    """The values of ``a`` as the type ``type_``; RC_INVALID_VALUE when one does not fit."""
    dtype, type_name = DTYPES[type_], constant_name(type_)
    if a.dtype == dtype:
        return a
    if dtype.kind == "f":
        if a.dtype.kind != "f":
            return a.astype(dtype)  # every integer is within float32's range
        with np.errstate(over="ignore", invalid="ignore"):
            out = a.astype(dtype)
        over = np.isinf(out) & np.isfinite(a)
        if over.any():
            raise invalid_value(f"{what} holds {float(a[over][0])}: {type_name} (float32) cannot "
                                "hold it")
        return out
    info = np.iinfo(dtype)
    if a.dtype.kind == "f":
        f = a.astype(np.float64)  # the bounds compared exactly (float16 rounds 32767 up)
        with np.errstate(invalid="ignore"):
            bad = ~((f >= info.min) & (f <= info.max) & (f == np.trunc(f)))
    elif a.size:
        lo, hi = int(a.min()), int(a.max())
        if lo >= info.min and hi <= info.max:
            return a.astype(dtype)
        bad = (a < info.min) | (a > info.max)
    else:
        bad = np.zeros(0, bool)
    if bad.any():
        v = a[bad][0]
        raise invalid_value(f"{what} holds {v.item()}: {type_name} holds integers "
                            f"{info.min}..{info.max}")
    return a.astype(dtype)


def declared_bytes(obj, type_: int, what: str, limit: int | None = None) -> np.ndarray:
    """The bytes of ``obj`` as the type ``type_`` reads them (uint8).

    ``limit`` bounds the number of values converted (the ones the call reads); memory is
    viewed, never copied.
    """
    raw = raw_bytes(obj, what)
    if not is_values(obj) or obj.dtype == DTYPES[type_]:
        return raw
    a = obj.reshape(-1)
    if limit is not None:
        a = a[:max(limit, 0)]
    return convert(a, type_, what).view(np.uint8)
