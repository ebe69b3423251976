"""The error model of API.md 0.1: one slot per context, the first error sticks.

An entry point that finds an error raises ``RCError(code)`` *before* it changes any state;
the dispatcher (``rcapi.entry``) catches it and records the code here, so a call that
raises an error changes no state. ``rcGetError`` returns the slot and clears it.
"""
from __future__ import annotations

import functools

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
    """An API error: the call is abandoned and ``code`` goes to the context's error slot."""

    def __init__(self, code: int, why: str = "") -> None:
        super().__init__(f"{ERROR_NAMES.get(code, hex(code))}: {why}" if why else ERROR_NAMES.get(code, hex(code)))
        self.code = code
        self.why = why


class ErrorSlot:
    """One error code; ``record`` keeps the first, ``take`` returns and clears it."""

    def __init__(self) -> None:
        self.code = RC_NO_ERROR
        self.why = ""  # the reason of the recorded error (for debugging, not part of the API)

    def record(self, code: int, why: str = "") -> None:
        if self.code == RC_NO_ERROR:
            self.code = code
            self.why = why

    def take(self) -> int:
        code, self.code, self.why = self.code, RC_NO_ERROR, ""
        return code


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


def constant_name(value: int) -> str:
    """How a message shows an enum: its RC_* name when one constant alone has that value
    (``RC_FLOAT``), else the number in hex (``0x1234``)."""
    names = _names_by_value().get(value, [])
    return names[0] if len(names) == 1 else f"{value:#x}"
