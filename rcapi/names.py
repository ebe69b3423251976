"""Object names: the lowest free names of a name table, as the vendor hands them out, and
the argument checks every rcGen* / rcDelete* function shares."""
from __future__ import annotations

from typing import Collection

from . import args
from .constants import RC_OUT_OF_MEMORY
from .errors import RCError, invalid_value

NAME_LIMIT = 2 ** 32
"""Buffer and texture names are RCuint (1 .. 2^32 - 1): asking for more than are free is
RC_OUT_OF_MEMORY at once, never a loop over billions of names."""


def count(n) -> int:
    """The ``n`` of an rcGen* / rcDelete* call: an integer >= 0."""
    n = args.integer(n, "n")
    if n < 0:
        raise invalid_value(f"n = {n}: must be >= 0")
    return n


def lowest_free_names(used: Collection[int], n: int, limit: int | None = None) -> list[int]:
    """The ``n`` lowest names >= 1 not in ``used`` (not necessarily contiguous); names stay
    below ``limit`` when one is given, and RC_OUT_OF_MEMORY when fewer than ``n`` are free."""
    if limit is not None:
        free = limit - 1 - sum(1 for u in used if 1 <= u < limit)
        if n > free:
            raise RCError(RC_OUT_OF_MEMORY, f"{n} names asked, {free} free below {limit}")
    out: list[int] = []
    name = 1
    while len(out) < n:
        if name not in used:
            out.append(name)
        name += 1
    return out


def names_arg(n, names, what: str) -> list[int]:
    """The first ``n`` names of an rcDelete* array (NULL or fewer is RC_INVALID_VALUE)."""
    n = count(n)
    if n == 0:
        return []
    if names is None:
        raise invalid_value(f"{what} is NULL")
    out = [args.enum(v, what) for v in list(names)[:n]]
    if len(out) < n:
        raise invalid_value(f"{what} has {len(out)} names, n = {n}")
    return out
