"""Provenance labels: which ``rc*`` call and which driver function caused a transaction.

The label is context-local (``contextvars``), so threads and asyncio tasks keep their own.
The upper layers set it by calling down into rchal (``with provenance("rcFinish")`` in the
API's entry wrapper, ``@labelled`` on driver functions), and the capture recorder reads it
for every transaction; rchal never imports upward. A label is a tuple of names, outermost
first: ``("rcFinish", "render")``; ``label_text`` joins it with ``/``.

``api_call`` is the label of an API entry point that also tells the observers registered
with ``observe_calls`` (the capture recorder) the call and its arguments; with no observer
it costs what ``provenance`` costs.
"""
from __future__ import annotations

import functools
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Callable, Iterator, TypeVar

_LABEL: ContextVar[tuple[str, ...]] = ContextVar("rchal_provenance", default=())
SEPARATOR = "/"

F = TypeVar("F", bound=Callable)
CallObserver = Callable[[str, tuple, dict], None]
"""Called as (function name, positional arguments, keyword arguments)."""
_observers: list[CallObserver] = []


def current() -> tuple[str, ...]:
    """The label in force in this context (empty outside any labelled call)."""
    return _LABEL.get()


def label_text(label: tuple[str, ...]) -> str:
    return SEPARATOR.join(label)


@contextmanager
def provenance(name: str) -> Iterator[None]:
    """Append ``name`` to the label for the duration of the block."""
    token = _LABEL.set(_LABEL.get() + (name,))
    try:
        yield
    finally:
        _LABEL.reset(token)


def observe_calls(observer: CallObserver) -> None:
    _observers.append(observer)


def unobserve_calls(observer: CallObserver) -> None:
    if observer in _observers:
        _observers.remove(observer)


@contextmanager
def api_call(name: str, args: tuple, kwargs: dict) -> Iterator[None]:
    """``provenance(name)`` that first tells every call observer about the call."""
    for observer in list(_observers):
        observer(name, args, kwargs)
    with provenance(name):
        yield


def labelled(fn: F) -> F:
    """Decorator: calls of ``fn`` run with its name appended to the label."""
    name = fn.__name__

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with provenance(name):
            return fn(*args, **kwargs)
    return wrapper  # type: ignore[return-value]
