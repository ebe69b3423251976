"""Entry points: the registry of rc* functions and the current context.

Each API function is written once, as ``def rcName(ctx, ...)`` in the module of its
concern, and registered with ``@api``. ``rcapi.functions`` turns every registered function
into a module-level ``rcName(...)`` acting on the current context, and a ``Context``
exposes the same functions as methods (``ctx.rcName(...)``). The dispatcher records an
``RCError`` in the context's error slot and returns the function's error value.
"""
from __future__ import annotations

import functools
from typing import Any, Callable

from .errors import RCError

REGISTRY: dict[str, Callable[..., Any]] = {}
_current = None


def api(fn: Callable[..., Any] | None = None, *, on_error: Any = None):
    """Register ``fn(ctx, ...)`` as an entry point; ``on_error`` is returned when it fails."""
    def deco(f):
        @functools.wraps(f)
        def bound(ctx, *args, **kwargs):
            try:
                return f(ctx, *args, **kwargs)
            except RCError as e:
                ctx.errors.record(e.code, e.why)
                return on_error(*args, **kwargs) if callable(on_error) else on_error
        if f.__name__ in REGISTRY:
            raise RuntimeError(f"entry point {f.__name__} registered twice")
        REGISTRY[f.__name__] = bound
        return bound
    return deco(fn) if fn is not None else deco


def current():
    """The current context; a default one (800x480) is made on first use."""
    global _current
    if _current is None:
        from .context import Context
        Context()
    return _current


def make_current(ctx) -> None:
    global _current
    _current = ctx


def peek_current():
    """The current context or None, without creating one."""
    return _current
