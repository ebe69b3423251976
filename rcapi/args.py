"""Argument checking and the number conversions of the f / x / ub variants.

Python-level misuse that the C API could not even express (a string where an enum goes, a
list where a number goes) raises ``TypeError``; a parameter array with fewer values than
the parameter needs is ``RC_INVALID_VALUE`` (DESIGN 5), never a read past its end.
Fixed-point arguments are signed S15.16 (DESIGN 5; the vendor reads them unsigned).
A float argument (RCfloat, RCclampf, and the values of an ``f`` parameter array) must be a
finite number that float32 holds: NaN, an infinity or a value over float32's maximum is
``RC_INVALID_VALUE``, so a non-finite value never reaches the driver.
"""
from __future__ import annotations

import array
import numbers

import numpy as np

from .errors import invalid_value, shown

FIXED_ONE = 65536.0
F32_MAX = float(np.finfo(np.float32).max)


def enum(value, what: str = "enum") -> int:
    """An RCenum / RCuint / RCint argument: a Python or numpy integer (bool included)."""
    if isinstance(value, (numbers.Integral, np.integer)):
        return int(value)
    raise TypeError(f"{what} must be an integer (an enum such as RC_FLOAT, or a count), not "
                    f"{type(value).__name__} {shown(value)}")


integer = enum


def number(value, what: str = "argument") -> float:
    """An RCfloat / RCclampf argument: a finite number within float32's range."""
    if isinstance(value, (numbers.Real, np.integer, np.floating)) and not isinstance(value, np.bool_):
        v = float(value)
        if not abs(v) <= F32_MAX:
            raise invalid_value(f"{what} {v}: a float argument must be finite (|value| <= {F32_MAX:g})")
        return v
    raise TypeError(f"{what} must be a number, not {type(value).__name__} {shown(value)}")


def finite(a: np.ndarray) -> bool:
    """Every value of ``a`` is finite and within float32's range (one pass; NaN fails it)."""
    return a.size == 0 or bool(np.abs(a).max() <= F32_MAX)


def float32_of(a: np.ndarray) -> np.ndarray | None:
    """``a`` (float64) rounded to float32, contiguous, or None where ``finite(a)`` fails.

    The test is made on the rounded values (their largest and smallest: two passes over half
    the bytes, contiguous whatever the layout of ``a``, and no temporary), and on ``a``
    itself only when a rounded value is float32's maximum:
    a value just past it rounds down to it; NaN and what is beyond round to NaN and inf.
    Two-dimensional ``a`` is converted a column at a time (a strided view's cast loop runs
    per row otherwise).
    """
    out = np.empty(a.shape, dtype=np.float32)
    with np.errstate(over="ignore"):
        if a.ndim == 2:
            for j in range(a.shape[1]):
                out[:, j] = a[:, j]
        else:
            out[...] = a
    if out.size == 0:
        return out
    hi, lo = out.max(), out.min()   # NaN fails every comparison below
    if hi < F32_MAX and lo > -F32_MAX:
        return out
    return out if hi <= F32_MAX and lo >= -F32_MAX and finite(a) else None


def int32(value: int) -> int:
    """The low 32 bits of an integer as a signed int32 (what C does with an RCfixed)."""
    return (int(value) + 2 ** 31) % 2 ** 32 - 2 ** 31


def uint32(value: int) -> int:
    """The low 32 bits of an integer, unsigned (the vendor's reading of an RCfixed)."""
    return int(value) & 0xFFFFFFFF


def fixed(value, what: str = "argument", unsigned: bool = False) -> float:
    """An RCfixed argument (signed 16.16) as a float; ``unsigned``: the bit pattern read
    unsigned, as the vendor does (the ``fixed_unsigned`` switch)."""
    return (uint32 if unsigned else int32)(enum(value, what)) / FIXED_ONE


def ubyte(value, what: str = "argument") -> float:
    """An RCubyte colour component (low 8 bits, as C truncates) as a float in [0, 1]."""
    return (enum(value, what) & 0xFF) / 255.0


def to_fixed(values) -> np.ndarray:
    """Getter conversion float -> fixed: truncation of value * 65536, as int32."""
    v = np.trunc(np.asarray(values, dtype=np.float64) * FIXED_ONE)
    v = np.nan_to_num(v, nan=0.0, posinf=2 ** 31 - 1, neginf=-2 ** 31)
    return np.clip(v, -2 ** 31, 2 ** 31 - 1).astype(np.int32)


_RAW = (bytes, bytearray)


def values(params, n: int, kind: str, what: str = "params",
           unsigned: bool = False) -> np.ndarray:
    """The first ``n`` values of a parameter array as float64.

    ``kind`` is "f" (float), "x" (fixed; ``unsigned`` as ``fixed`` says) or "i" (integer).
    ``bytes`` / ``bytearray`` are the C array's raw bytes (float32 / int32 little-endian);
    sequences, numpy arrays,
    ``array.array`` and typed memoryviews give their values. Fewer than ``n`` values is
    RC_INVALID_VALUE.
    """
    if params is None:
        raise invalid_value(f"{what} is NULL")
    if isinstance(params, _RAW) or (isinstance(params, memoryview) and params.format in "Bbc"):
        a = np.frombuffer(bytes(params), dtype="<f4" if kind == "f" else "<i4")
    else:
        if isinstance(params, (str, dict, set)):
            raise TypeError(f"{what} must be an array of numbers, not {type(params).__name__}")
        if isinstance(params, (numbers.Number, np.generic)):
            raise TypeError(f"{what} must be an array of numbers (a sequence), not a scalar "
                            f"{shown(params)}; use the scalar form of the function")
        try:
            a = np.asarray(params)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{what} must be an array of numbers: {e}") from None
        if a.dtype == object or a.dtype.kind not in "biuf":
            raise TypeError(f"{what} must be an array of numbers, not {a.dtype} values")
        a = a.ravel()
        if kind in "xi" and a.dtype.kind == "f":
            raise TypeError(f"{what} of a fixed/integer function must hold integers, not {a.dtype}")
    if a.size < n:
        raise invalid_value(f"{what} has {a.size} values; the parameter needs {n}")
    a = a[:n]
    if kind == "x":
        word = uint32 if unsigned else int32
        return np.array([word(v) for v in a.tolist()], dtype=np.float64) / FIXED_ONE
    a = a.astype(np.float64)
    if kind == "f" and not finite(a):
        bad = a[~(np.abs(a) <= F32_MAX)][0]
        raise invalid_value(f"{what} holds {float(bad)}: float parameters must be finite "
                            f"(|value| <= {F32_MAX:g})")
    return a


def out(params, result: np.ndarray):
    """Getter result: written into ``params`` when the caller passed an output array."""
    if params is None:
        return result
    if isinstance(params, np.ndarray):
        if params.size < result.size:
            raise TypeError(f"output array of {params.size} values; this query returns {result.size}")
        params.ravel()[:result.size] = result
        return params
    if isinstance(params, (list, array.array, bytearray)):
        if len(params) < result.size:
            raise TypeError(f"output array of {len(params)} values; this query returns {result.size}")
        if isinstance(params, bytearray):
            params[:result.size] = type(params)(result.tolist())
        elif isinstance(params, list):
            params[:result.size] = result.tolist()
        else:
            params[:result.size] = array.array(params.typecode, result.tolist())
        return params
    raise TypeError(f"output array must be a numpy array, list or array.array, not {type(params).__name__}")
