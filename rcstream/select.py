"""The one frame-selection grammar of every subcommand.

    SEL    := RANGES [ "/" FILTER ]
    RANGES := RANGE { "," RANGE }        RANGE := N | N-M | N-last | last
    FILTER := NAME { "," NAME }          a register block (CONTROL, MATERIAL ...) or a
                                         memory region (node, primitive, framebuffer ...)

``3`` is frame 3, ``2-5`` frames 2 to 5, ``last`` the last frame, ``2-5/CONTROL`` frames 2
to 5 showing only CONTROL. Frames count from 0.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Selection:
    ranges: tuple[tuple[int, int | None], ...]
    """(first, last) pairs; None as last means the stream's last frame."""
    names: frozenset[str] = frozenset()
    text: str = ""

    def frames(self, count: int) -> list[int]:
        """The selected frame numbers of a stream of ``count`` frames, in order."""
        out: list[int] = []
        for lo, hi in self.ranges:
            lo = count - 1 if lo < 0 else lo
            top = count - 1 if hi is None else hi
            out.extend(f for f in range(lo, top + 1) if 0 <= f < count and f not in out)
        return out

    @property
    def needs_count(self) -> bool:
        """Whether ``last`` is used, so that the stream's frame count is needed."""
        return any(lo < 0 for lo, _ in self.ranges)

    def wants(self, frame: int, count: int | None = None) -> bool:
        """Whether ``frame`` is selected (``count`` only matters when ``needs_count``)."""
        for lo, hi in self.ranges:
            if lo < 0:
                if count is None:
                    raise ValueError(f"frame selection {self.text!r} uses 'last': the frame count is needed")
                lo = count - 1
            if lo <= frame and (hi is None or frame <= hi):
                return count is None or frame < count
        return False

    def shows(self, name: str) -> bool:
        """Whether a block or region called ``name`` passes the filter."""
        return not self.names or name in self.names


ALL = Selection(((0, None),), frozenset(), "all")


def parse(text: str | None) -> Selection:
    """A Selection from ``text`` (None: every frame); ValueError naming the grammar."""
    if text is None:
        return ALL
    ranges_text, _, filt = text.partition("/")
    ranges = []
    for part in ranges_text.split(","):
        part = part.strip()
        try:
            if part == "last":
                ranges.append((-1, None))
            elif "-" in part:
                lo, hi = part.split("-", 1)
                ranges.append((int(lo), None if hi == "last" else int(hi)))
            else:
                ranges.append((int(part), int(part)))
        except ValueError:
            raise ValueError(f"frame selection {text!r}: expected N, N-M, N-last or last, "
                             f"comma-separated, then optionally /NAME (e.g. 3, 2-5, last, "
                             f"2-5/CONTROL)") from None
        lo, hi = ranges[-1]
        if lo < -1 or (hi is not None and hi < lo):
            raise ValueError(f"frame selection {text!r}: range {part!r} is empty")
    names = frozenset(n.strip() for n in filt.split(",") if n.strip()) if filt else frozenset()
    return Selection(tuple(ranges), names, text)
