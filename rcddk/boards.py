"""Several boards behind one driver: the vendor's multi-card screen split (HARDWARE.md 8).

The rules are plain functions, each tested against the fact sheet by hand:

- ``first_split``: the screen in 16-line blocks, B = surface height >> 4; every card gets
  floor(B / n), the last card the remainder too;
- ``bands``: card i renders lines 16 * sum(b_j, j < i) .. + 16 * b_i of the host surface;
- ``card_control``: the CONTROL block of card i: resolution.height = 16 * b_i and start.y =
  f24(start_y + pixel_size_y * 16 * sum(b_j, j < i)), the other fields as the full frame's;
  for a device model (SIMX version 2) start.y stays the full frame's and SIMX.first_row
  holds the band's first line instead, so its rays are the full frame's bit for bit (the
  vendor's rounding of start.y to f24 moves the band's rays; docs/cluster.md);
- ``rebalance``: after a frame, elapsed_i = tick_i * 4096 / clock_MHz_i; the slowest card
  loses one block and the fastest gains it, unless the slowest would be left with none.

``BoardSet`` holds the cards and is the one place that fans out: ``hal`` is a ``Hal`` over
``FanOut``, a transport that sends every memory write and register block to every card and
reads from the first (the driver writes through it as to one board; CONTROL is never
written through it), and ``render`` writes each card's CONTROL, waits for its end and reads
its band back from a thread of the set's pool, so the cards render at once, with one
timeout for the frame. A card whose link fails (a closed socket, a killed server, a timeout)
is dropped: the frame fails with ``BoardLost`` naming it (an error code at the API, as
other device errors), and the next renders on the cards left, split afresh between them;
every card holds the whole scene, so nothing is uploaded again.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field

import numpy as np

from rchal.hal import Hal
from rchal.spec.registers import (BOARD_CLOCK_MHZ, CONTROL, DEFAULT_CLOCK_MHZ, REPORT, SIMX, SIMX_ID)
from rchal.transport import ProgressCallback, Transport, TransportError

from .simx import DeviceError, check_error

BLOCK_LINES = 16
"""Lines per block of the split (HARDWARE.md 8)."""
TICK_CYCLES = 4096
"""Clock cycles per unit of REPORT.tick_count: elapsed = tick * 4096 / clock_MHz microseconds."""
EXACT_ROWS_VERSION = 2
"""SIMX.version from which a device model takes SIMX.first_row."""
JOIN_GRACE = 1.0
"""Seconds past the frame's timeout that a card's thread is given to report before the card
counts as lost (its own waits end at the timeout)."""


class BoardLost(DeviceError):
    """A board of several stopped answering during a frame; the frame failed, the next one
    renders on the boards left."""


# the rules --------------------------------------------------------------------------------
def block_count(surface_height: int) -> int:
    """B: the whole 16-line blocks of the surface."""
    return int(surface_height) >> 4


def first_split(blocks: int, cards: int) -> list[int]:
    """floor(B / n) blocks per card, the remainder to the last card too."""
    if cards < 1:
        raise ValueError(f"a split over {cards} cards: expected at least one")
    share = blocks // cards
    return [share] * (cards - 1) + [blocks - share * (cards - 1)]


def bands(blocks: Sequence[int]) -> list[tuple[int, int]]:
    """(first line, lines) of each card's band in the host surface."""
    out, line = [], 0
    for b in blocks:
        out.append((line, BLOCK_LINES * b))
        line += BLOCK_LINES * b
    return out


def elapsed_us(ticks: int, clock_mhz: float) -> float:
    """The vendor's estimate of a frame on a board: tick * 4096 / clock_MHz microseconds."""
    return ticks * TICK_CYCLES / clock_mhz


def rebalance(blocks: Sequence[int], elapsed: Sequence[float]) -> list[int]:
    """The next frame's blocks: the slowest card (largest elapsed) gives one block to the
    fastest, unless that would leave it with none. A card with no blocks was not started and
    counts as the fastest (elapsed 0), so it gains a block. Ties go to the lower index."""
    if len(blocks) != len(elapsed):
        raise ValueError(f"{len(blocks)} cards' blocks and {len(elapsed)} elapsed times")
    times = [float(e) if b > 0 else 0.0 for b, e in zip(blocks, elapsed)]
    slow = max(range(len(times)), key=lambda i: (times[i], -i))
    fast = min(range(len(times)), key=lambda i: (times[i], i))
    out = list(blocks)
    if slow != fast and out[slow] > 1 and times[slow] > times[fast]:
        out[slow] -= 1
        out[fast] += 1
    return out


def card_control(values: Mapping[str, float | int], first_line: int, lines: int,
                 exact_rows: bool) -> np.ndarray:
    """CONTROL of one card: ``values`` (the full frame's CONTROL fields) with the band's
    height and, unless the card takes SIMX.first_row (``exact_rows``), the vendor's start.y
    of its first line (rounded to f24 by the packing)."""
    vals = dict(values, height=lines)
    if not exact_rows:
        vals["start_y"] = float(values["start_y"]) + float(values["pixel_size_y"]) * first_line
    return CONTROL.pack(vals)


# the cards --------------------------------------------------------------------------------
@dataclass(eq=False)
class Card:
    """One board of the set: its HAL, its name in errors, its clock and whether it is a
    device model that takes SIMX.first_row."""

    hal: Hal
    name: str
    clock_mhz: int
    is_model: bool
    exact_rows: bool
    first_row: int = 0

    @classmethod
    def probe(cls, hal: Hal, index: int) -> "Card":
        """Read what the board is: SIMX.id and version, and its clock (SIMX.clock_mhz of a
        model, else the transport's or its link INFO's, else the Arria V board's 84 MHz)."""
        url = getattr(hal.transport, "url", "") or type(hal.transport).__name__
        model = hal.read32(SIMX.offset()) == SIMX_ID
        version = int(hal.read_field(SIMX, "version")) if model else 0
        clock = int(hal.read_field(SIMX, "clock_mhz")) if version >= EXACT_ROWS_VERSION else 0
        info = getattr(hal.transport, "info", None)
        clock = clock or getattr(hal.transport, "clock_mhz", None) or getattr(info, "clock_mhz", None) \
            or (DEFAULT_CLOCK_MHZ if model else BOARD_CLOCK_MHZ)
        return cls(hal, f"board {index} ({url})", int(clock), model, version >= EXACT_ROWS_VERSION)


@dataclass
class CardFigures:
    """One card's part of the last frame."""

    name: str
    clock_mhz: int
    blocks: int
    first_line: int
    ticks: int
    board_us: float
    """The vendor's estimate of the band on a board of that clock: ticks * 4096 / clock_mhz."""
    seconds: float
    """Host seconds from the card's CONTROL write to the end of its band's readback."""


@dataclass
class BoardFigures:
    """The last frame over several boards: each card's part, the bytes broadcast."""

    cards: list[CardFigures]
    bytes_broadcast: int
    """Bytes of memory and register words each board received for the frame (sent once per
    board: a link carried that many times the number of boards)."""
    control_bytes: int
    """Bytes of the per-card CONTROL (and SIMX.first_row) words, over all cards."""
    readback_bytes: int
    """Bytes of the bands read back, over all cards."""
    blocks_next: list[int] = field(default_factory=list)
    """The split of the next frame, after the rebalance."""


class FanOut(Transport):
    """Every write to every live card, reads from the first (the cards hold the same)."""

    def __init__(self, boards: "BoardSet") -> None:
        self.boards = boards
        self.url = ",".join(getattr(c.hal.transport, "url", "") for c in boards.cards)
        asked = {str(p) for p in (getattr(c.hal.transport, "precision", None) for c in boards.cards)
                 if p is not None}
        if len(asked) > 1:
            raise ValueError(f"the boards' URLs ask for different precision variants "
                             f"({', '.join(sorted(asked))}); the driver runs every board in one")
        self.precision = asked.pop() if asked else None

    def _each(self, send: Callable[[Transport], None], nbytes: int) -> None:
        for card in list(self.boards.cards):
            try:
                send(card.hal.transport)
            except TransportError as e:
                self.boards.lose(card, e)
        self.boards.bytes_broadcast += nbytes

    def _first(self, read: Callable[[Transport], np.ndarray]) -> np.ndarray:
        while True:
            card = self.boards.cards[0]
            try:
                return read(card.hal.transport)
            except TransportError as e:
                self.boards.lose(card, e)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        self._each(lambda t: t.write_regs(addr, words), 4 * len(words))

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        self._each(lambda t: t.write_mem(addr, data, progress), len(data))

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        return self._first(lambda t: t.read_regs(addr, count))

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        return self._first(lambda t: t.read_mem(addr, nbytes, progress))

    def mem_size(self) -> int:
        return min(c.hal.mem_size() for c in self.boards.cards)


class BoardSet:
    """Several boards driven as one (the module docstring)."""

    def __init__(self, hals: Sequence[Hal]) -> None:
        if len(hals) < 2:
            raise ValueError(f"a board set of {len(hals)} boards: one board is driven without a set")
        self.cards = [Card.probe(h, i) for i, h in enumerate(hals)]
        self.all_models = all(c.is_model for c in self.cards)
        self.blocks: list[int] = []
        self.bytes_broadcast = 0
        self.lost: list[str] = []
        """Cards lost since the last frame (raised as BoardLost by the next frame)."""
        self.figures: BoardFigures | None = None
        self._closed: list[Card] = []
        self._block_total = -1
        self._pool = ThreadPoolExecutor(len(hals), thread_name_prefix="rcddk-board")
        self._lock = threading.Lock()
        self.hal = Hal(FanOut(self), record=False)

    @property
    def count(self) -> int:
        return len(self.cards)

    def lose(self, card: Card, why: BaseException) -> None:
        """Drop ``card`` (its link failed); with no card left, the failure is the caller's."""
        with self._lock:
            if card not in self.cards:
                return
            self.cards.remove(card)
            self._closed.append(card)
            self.lost.append(f"{card.name}: {type(why).__name__}: {why}")
            self._block_total = -1  # split afresh over the cards left
        if not self.cards:
            raise TransportError(f"every board is lost; the last, {card.name}: {why}") from why

    def _split(self, blocks: int) -> list[int]:
        if blocks != self._block_total or len(self.blocks) != len(self.cards):
            self.blocks = first_split(blocks, len(self.cards))
            self._block_total = blocks
        return self.blocks

    def render(self, control: Mapping[str, float | int], fb_addr: int, surface: tuple[int, int],
               timeout: float) -> tuple[np.ndarray, float]:
        """One frame on every card with blocks: (the host surface's words, (height, width)
        uint32, and the seconds of the longest readback). Raises BoardLost naming the cards
        lost since the last frame or in this one, DeviceError for a card's frame error."""
        self._raise_lost()
        sw, sh = surface
        blocks = self._split(block_count(sh))
        cards = list(self.cards)
        deadline = time.monotonic() + timeout
        jobs: dict[Future, tuple[Card, int, int]] = {}
        control_bytes = 0
        for card, (line, lines), b in zip(cards, bands(blocks), blocks):
            if b > 0:
                words = card_control(control, line, lines, card.exact_rows)
                control_bytes += words.nbytes + (4 if card.exact_rows and card.first_row != line else 0)
                jobs[self._pool.submit(self._card_frame, card, words, line, lines, fb_addr, sw,
                                       deadline, timeout)] = (card, line, lines)
        done, late = wait(jobs, timeout=max(0.0, deadline - time.monotonic()) + JOIN_GRACE)
        out = np.zeros((sh, sw), dtype=np.uint32)
        parts: dict[int, CardFigures] = {}
        device_errors: list[str] = []
        readback = 0.0
        for fut, (card, line, lines) in jobs.items():
            if fut in late:
                self.lose(card, TransportError(f"did not finish its band (lines {line}..{line + lines - 1}) "
                                               f"within the frame's timeout of {timeout:.3g} s"))
                continue
            try:
                raw, ticks, seconds, read_s = fut.result()
            except TransportError as e:
                self.lose(card, e)
                continue
            except DeviceError as e:
                device_errors.append(f"{card.name}: {e}")
                continue
            out[line:line + lines] = raw.view(np.uint32).reshape(lines, sw)
            readback = max(readback, read_s)
            parts[id(card)] = CardFigures(card.name, card.clock_mhz, lines // BLOCK_LINES, line, ticks,
                                          elapsed_us(ticks, card.clock_mhz), seconds)
        figures = [parts.get(id(c)) or CardFigures(c.name, c.clock_mhz, b, ln, 0, 0.0, 0.0)
                   for c, b, (ln, _) in zip(cards, blocks, bands(blocks)) if c in self.cards]
        self.figures = BoardFigures(figures, self.bytes_broadcast, control_bytes,
                                    sum(4 * sw * lines for _, _, lines in jobs.values()))
        self.bytes_broadcast = 0
        self._raise_lost()
        if device_errors:
            raise DeviceError("; ".join(device_errors))
        self.blocks = rebalance([f.blocks for f in figures], [f.board_us for f in figures])
        self.figures.blocks_next = list(self.blocks)
        return out, readback

    def _card_frame(self, card: Card, words: np.ndarray, line: int, lines: int, fb_addr: int,
                    stride: int, deadline: float, timeout: float) -> tuple[np.ndarray, int, float, float]:
        """One card's frame, in a thread of the pool: its first row (a model), CONTROL, the
        wait for end, its error code (a model), its tick_count and its band."""
        t0 = time.perf_counter()
        hal = card.hal
        if card.exact_rows and card.first_row != line:
            hal.write32(SIMX.addr("first_row"), line)
            card.first_row = line
        hal.write_block(CONTROL, words)
        hal.wait_for(CONTROL, "end", 1, max(0.0, deadline - time.monotonic()))
        if card.is_model:
            check_error(hal)
        ticks = int(hal.read_field(REPORT, "tick_count"))
        t1 = time.perf_counter()
        raw = hal.read_mem(fb_addr, 4 * stride * lines)
        t2 = time.perf_counter()
        return raw, ticks, t2 - t0, t2 - t1

    def _raise_lost(self) -> None:
        if self.lost:
            lost, self.lost = self.lost, []
            raise BoardLost(f"{len(lost)} board(s) lost, the frame failed; the next renders on the "
                            f"{len(self.cards)} left: " + "; ".join(lost))

    def describe(self) -> list[str]:
        """Each live card's name and clock."""
        return [f"{c.name}, {c.clock_mhz} MHz" for c in self.cards]

    def close(self) -> None:
        """Close every card's link (the lost ones' too) and the pool."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        for card in self.cards + self._closed:
            try:
                card.hal.close()
            except (OSError, TransportError):
                pass
