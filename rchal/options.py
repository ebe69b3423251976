"""Declared URL query options: a name, how its text becomes a value, its range and meaning.

A scheme module declares the options its URLs take as ``Option`` objects (options several
schemes share as one ``OptionSet``); the URL parser uses the same declarations to convert a
query, to word the error for a bad value, and ``python -m rchal urls`` prints them into the
README, so the parser, its errors and the documentation cannot disagree.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from urllib.parse import urlsplit

__all__ = ["Option", "OptionSet", "UrlError", "host_port"]


class UrlError(ValueError):
    """A device URL that names no device: malformed, an unknown scheme or option, a bad value."""


def host_port(rest: str, form: str) -> str:
    """``rest`` if it is ``HOST:PORT`` with a numeric port and nothing after it, else a
    UrlError saying the scheme's ``form`` (``socket://HOST:PORT``)."""
    parts = urlsplit("//" + rest)
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None or parts.path:
        raise UrlError(f"expected {form}")
    return rest


@dataclass(frozen=True)
class Option:
    """One query option, ``name=value``.

    ``type`` is ``int``, ``float`` or ``str``; ``choices`` restricts a ``str`` to a list.
    The range follows JSON Schema's words: ``minimum`` and ``maximum`` are inclusive,
    ``exclusive_minimum`` is not (``exclusive_minimum=0``: positive). ``placeholder`` stands
    for the value in URL forms (``timeout=S``); ``default`` is shown in the documentation only
    (the opener applies its own, from the same constant).
    """

    name: str
    type: type
    meaning: str
    placeholder: str = ""
    default: object = None
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: float | None = None

    @property
    def form(self) -> str:
        """``name=placeholder`` as URL forms show it (``precision=f24|f64``)."""
        return f"{self.name}={'|'.join(self.choices) or self.placeholder or 'VALUE'}"

    @property
    def values(self) -> str:
        """The accepted values in words, for the documentation."""
        if self.choices:
            return ", ".join(f"`{c}`" for c in self.choices)
        kind = {int: "whole number", float: "number"}.get(self.type, "text")
        return f"{kind} {self._range()}".rstrip()

    def _range(self) -> str:
        """``> 0``, ``>= 0``, ``256..65536`` or nothing (no bounds)."""
        if self.minimum is not None and self.maximum is not None:
            return f"{self.minimum:g}..{self.maximum:g}"
        bounds = [f"{sign} {value:g}" for sign, value in
                  ((">", self.exclusive_minimum), (">=", self.minimum), ("<=", self.maximum)) if value is not None]
        return ", ".join(bounds)

    def parse(self, text: str) -> int | float | str:
        """The value of ``name=text``; UrlError says what was expected."""
        if self.type is str:
            if self.choices and text not in self.choices:
                raise UrlError(f"option {self.name}={text!r}: expected one of {', '.join(self.choices)}")
            return text
        kind = "number" if self.type is float else "whole number"
        try:
            value = self.type(text)
        except ValueError:
            raise UrlError(f"option {self.name}={text!r} is not a {kind}") from None
        if isinstance(value, float) and not math.isfinite(value):
            raise UrlError(f"option {self.name}={text!r} is not a finite number")
        if self.exclusive_minimum is not None and value <= self.exclusive_minimum:
            limit = "positive" if self.exclusive_minimum == 0 else f"above {self.exclusive_minimum:g}"
            raise UrlError(f"option {self.name}={text!r} must be {limit}")
        low = self.minimum if self.minimum is not None else -math.inf
        high = self.maximum if self.maximum is not None else math.inf
        if not low <= value <= high:
            raise UrlError(f"option {self.name}={text!r} must be {self._range()}")
        return value


@dataclass(frozen=True)
class OptionSet:
    """Options several schemes share, declared once (the link client's, on every link URL).

    ``what`` names the URLs that take them in the accepted-forms text ("link URLs").
    """

    what: str
    options: tuple[Option, ...]
