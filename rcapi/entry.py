"""Entry points: the registry of rc* functions and the current context of each thread.

Each API function is written once, as ``def rcName(ctx, ...)`` in the module of its
concern, and registered with ``@api``. ``rcapi.functions`` turns every registered function
into a module-level ``rcName(...)`` acting on the calling thread's current context, and a
``Context`` exposes the same functions as methods (``ctx.rcName(...)``). The dispatcher
refuses a closed context (``ContextClosed``), records an ``RCError`` in the context's
error slot and returns the function's error value, or, on a context with error checking
on (``Context(error_checking=True)``, ``RC_ERROR_CHECKING=1``), raises it to the caller
with the call's name.

The current context is per thread, as EGL's ``eglMakeCurrent`` makes it: a context made
or entered (``with``) in one thread is current in that thread only, so two threads with
their own contexts never draw into each other's frames.
"""
from __future__ import annotations

import functools
import threading
from typing import Any, Callable

from rchal.provenance import api_call

from .errors import RCError

REGISTRY: dict[str, Callable[..., Any]] = {}
ACCEPTS: dict[str, dict[str, Any]] = {}
"""Per entry point, the ``rcapi.accepted.Enums`` each enum parameter is checked against."""
_local = threading.local()


class ContextClosed(RuntimeError):
    """An rc* function was called on a context after its ``close()``."""


def api(fn: Callable[..., Any] | None = None, *, on_error: Any = None,
        accepts: dict[str, Any] | None = None):
    """Register ``fn(ctx, ...)`` as an entry point; ``on_error`` is returned when it fails;
    ``accepts`` names the declared kind (``rcapi.accepted.Enums``) each enum parameter is
    checked against, for the reference."""
    def deco(f):
        @functools.wraps(f)
        def bound(ctx, *args, **kwargs):
            if ctx.closed:
                raise ContextClosed(f"{f.__name__} on {ctx!r}: the context was closed; make a "
                                    "new Context")
            try:
                with api_call(f.__name__, args, kwargs):  # for command-stream captures
                    return f(ctx, *args, **kwargs)
            except RCError as e:
                if ctx.error_checking:
                    ctx.errors.raised(e.why)
                    raise RCError(e.code, e.why, call=f.__name__) from None
                ctx.errors.record(e.code, e.why)
                return on_error(*args, **kwargs) if callable(on_error) else on_error
        if f.__name__ in REGISTRY:
            raise RuntimeError(f"entry point {f.__name__} registered twice")
        REGISTRY[f.__name__] = bound
        if accepts:
            ACCEPTS[f.__name__] = dict(accepts)
        return bound
    return deco(fn) if fn is not None else deco


def current():
    """The calling thread's current context; a default one (800x480) is made on first use."""
    ctx = peek_current()
    if ctx is None:
        from .context import Context
        ctx = Context()
    return ctx


def make_current(ctx) -> None:
    """Make ``ctx`` (or None) the calling thread's current context."""
    _local.current = ctx


def peek_current():
    """The calling thread's current context or None, without creating one."""
    return getattr(_local, "current", None)
