"""The error model of API.md 0.1: one slot per context, the first error sticks.

An entry point that finds an error raises ``RCError(code)`` *before* it changes any state;
the dispatcher (``rcapi.entry``) catches it and records the code here, so a call that
raises an error changes no state. ``rcGetError`` returns the slot and clears it;
``rcGetErrorReason`` reads the reason of the pending error, or once ``rcGetError`` has
taken it, of the error it returned. A context made with ``error_checking=True`` (or under
``RC_ERROR_CHECKING=1``) gets the ``RCError`` raised at the failing call instead, as
PyOpenGL raises ``GLError``; its reason is kept the same way.
"""
from __future__ import annotations

import functools

import numpy as np

from . import constants
from .constants import (RC_INVALID_ENUM, RC_INVALID_OPERATION, RC_INVALID_VALUE, RC_NO_ERROR,
                        RC_OUT_OF_MEMORY, RC_STACK_OVERFLOW, RC_STACK_UNDERFLOW)

ERROR_NAMES = {
    RC_NO_ERROR: "RC_NO_ERROR", RC_INVALID_ENUM: "RC_INVALID_ENUM",
    RC_INVALID_VALUE: "RC_INVALID_VALUE", RC_INVALID_OPERATION: "RC_INVALID_OPERATION",
    RC_STACK_OVERFLOW: "RC_STACK_OVERFLOW", RC_STACK_UNDERFLOW: "RC_STACK_UNDERFLOW",
    RC_OUT_OF_MEMORY: "RC_OUT_OF_MEMORY",
}


class RCError(Exception):
    """An API error: the call is abandoned and ``code`` goes to the context's error slot
    (or, with error checking on, this exception reaches the caller). ``call`` names the rc*
    function, ``name`` the code's RC_* name, ``why`` the reason."""

    def __init__(self, code: int, why: str = "", call: str = "") -> None:
        self.code, self.why, self.call = code, why, call
        self.name = ERROR_NAMES.get(code, f"{code:#x}")
        super().__init__(": ".join(p for p in (call, self.name, why) if p))


class ErrorSlot:
    """One error code; ``record`` keeps the first, ``take`` returns and clears it.

    ``why`` is the reason of the pending error ("" when none). ``reason`` is the reason of
    the last error this context reported, pending, taken by ``take`` or raised (error
    checking on); ``take`` leaves it, so it stays readable after rcGetError."""

    def __init__(self) -> None:
        self.code = RC_NO_ERROR
        self.why = ""
        self.reason = ""

    def record(self, code: int, why: str = "") -> None:
        if self.code == RC_NO_ERROR:
            self.code = code
            self.why = self.reason = why

    def take(self) -> int:
        code, self.code, self.why = self.code, RC_NO_ERROR, ""
        return code

    def raised(self, why: str) -> None:
        """An error that reached the caller as an exception: its reason stays readable."""
        self.reason = why


def invalid_enum(why: str) -> RCError:
    return RCError(RC_INVALID_ENUM, why)


def invalid_value(why: str) -> RCError:
    return RCError(RC_INVALID_VALUE, why)


def invalid_operation(why: str) -> RCError:
    return RCError(RC_INVALID_OPERATION, why)


@functools.lru_cache(maxsize=1)
def _names_by_value() -> dict[int, list[str]]:
    out: dict[int, list[str]] = {}
    for name, value in vars(constants).items():
        if name.startswith("RC_") and isinstance(value, int):
            out.setdefault(value, []).append(name)
    return out


SHOWN_ITEMS = 8


def shown(value) -> str:
    """How a message shows an argument: numpy scalars as the plain number they hold
    (``0.5``, not ``np.float64(0.5)``), arrays and sequences as their first SHOWN_ITEMS
    values shown so, anything else as its repr."""
    if isinstance(value, np.ndarray):
        value = value.ravel()[:SHOWN_ITEMS + 1].tolist()
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (list, tuple)):
        items = [shown(v) for v in value[:SHOWN_ITEMS]] + (["..."] if len(value) > SHOWN_ITEMS else [])
        return "[" + ", ".join(items) + "]"
    return repr(value)


def constant_name(value: int) -> str:
    """How a message shows an enum: its RC_* name when one constant alone has that value
    (``RC_FLOAT``), else the number in hex (``0x1234``)."""
    names = _names_by_value().get(value, [])
    return names[0] if len(names) == 1 else f"{value:#x}"
