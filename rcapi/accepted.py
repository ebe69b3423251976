"""The accepted values of the API's parameters: one declaration per parameter kind (enums)
and per rule on a value (``Rule``, e.g. a spot cone's degrees).

An entry point checks an enum argument with its kind's ``Enums.check`` (the error and the
message come from the declaration), and registers which kind each parameter takes with
``@api(accepts={"cap": CAPABILITIES, ...})``; ``python -m rcapi.reference`` writes
docs/reference.md from the same declarations, so the reference lists exactly what the
checks accept.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from . import constants
from .constants import RC_INVALID_ENUM, RC_INVALID_VALUE
from .errors import ERROR_NAMES, RCError, constant_name


LISTED = 10
"""A message lists the accepted names of a kind with at most this many."""


@dataclass(frozen=True)
class Enums:
    """The values one kind of enum parameter accepts (``names`` in declaration order) and
    the error any other value is."""

    kind: str
    names: tuple[str, ...]
    error: int = RC_INVALID_ENUM
    doc: str = ""
    values: frozenset[int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", frozenset(getattr(constants, n) for n in self.names))

    @classmethod
    def of(cls, kind: str, names: str, error: int = RC_INVALID_ENUM, doc: str = "") -> "Enums":
        """A declaration from the RC_* names, written as one string (spaces or newlines)."""
        declared = tuple(names.split())
        unknown = [n for n in declared if not hasattr(constants, n)]
        if unknown:
            raise ValueError(f"{kind}: unknown constants {unknown}")
        return cls(kind, declared, error, doc)

    @classmethod
    def of_values(cls, kind: str, values, error: int = RC_INVALID_ENUM, doc: str = "") -> "Enums":
        """A declaration from values that one constant name each denotes."""
        names = tuple(constant_name(v) for v in values)
        ambiguous = [n for n in names if not n.startswith("RC_")]
        if ambiguous:
            raise ValueError(f"{kind}: values {ambiguous} have no single RC_* name; use Enums.of")
        return cls(kind, names, error, doc)

    def __contains__(self, value: int) -> bool:
        return value in self.values

    def __iter__(self):
        """The values in declaration order."""
        return (getattr(constants, n) for n in self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __or__(self, other: "Enums") -> "Enums":
        """The same kind, accepting the names of both."""
        return Enums(self.kind, self.names + tuple(n for n in other.names if n not in self.names),
                     self.error, self.doc)

    @classmethod
    def union(cls, kind: str, *parts: "Enums", doc: str = "") -> "Enums":
        """A new kind accepting the names of every part (the first part's error)."""
        names: list[str] = []
        for p in parts:
            names += [n for n in p.names if n not in names]
        return cls(kind, tuple(names), parts[0].error, doc)

    def check(self, value: int) -> int:
        """``value`` when accepted, else the declared error naming the value."""
        if value not in self.values:
            raise RCError(self.error, f"{self.kind} {constant_name(value)}: {self.expected}")
        return value

    @property
    def expected(self) -> str:
        """What a message says is accepted: the names, or where to find them when many."""
        if len(self.names) == 1:
            return f"expected {self.names[0]}"
        if len(self.names) <= LISTED:
            return f"expected {', '.join(self.names[:-1])} or {self.names[-1]}"
        return f"not one of the {len(self.names)} accepted (docs/reference.md, {self.kind})"

    @property
    def error_name(self) -> str:
        return ERROR_NAMES[self.error]


@dataclass(frozen=True)
class Rule:
    """What a numeric value must be (``text``, as the reference and the message say it),
    the test of it, and the error any other value is."""

    text: str
    test: Callable[[float], bool]
    error: int = RC_INVALID_VALUE

    def check(self, value: float, what: str) -> float:
        if not self.test(value):
            raise RCError(self.error, f"{what} {value}: must be {self.text}")
        return value


NON_NEGATIVE = Rule(">= 0", lambda v: v >= 0)
