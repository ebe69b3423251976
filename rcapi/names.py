"""Object names: the lowest free names of a name table, as the vendor hands them out."""
from __future__ import annotations

from typing import Container


def lowest_free_names(used: Container[int], n: int) -> list[int]:
    """The ``n`` lowest names >= 1 not in ``used`` (not necessarily contiguous)."""
    out, name = [], 1
    while len(out) < n:
        if name not in used:
            out.append(name)
        name += 1
    return out
