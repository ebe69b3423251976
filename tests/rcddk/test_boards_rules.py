"""The rules of the multi-card split (HARDWARE.md 8), worked by hand from the fact sheet:
the first split, the bands, each card's CONTROL words and the rebalance after a frame, and
the rebalance settling at the boards' speed ratio under a deterministic tick source."""
from __future__ import annotations

import pytest

from rcddk.boards import (BLOCK_LINES, bands, block_count, card_control, elapsed_us, first_split,
                          rebalance)
from rchal.spec.numformats import f24_decode, f24_encode
from rchal.spec.registers import CONTROL


@pytest.mark.parametrize("height, cards, split", [
    (480, 1, [30]),          # one card: the whole screen
    (480, 2, [15, 15]),      # B = 30: floor(30 / 2) each
    (480, 4, [7, 7, 7, 9]),  # floor(30 / 4) = 7, the last 7 + 2
    (496, 3, [10, 10, 11]),  # B = 31
    (48, 4, [0, 0, 0, 3]),   # B = 3 < n: only the last card has blocks
    (40, 2, [1, 1]),         # height 40: B = 40 >> 4 = 2 (lines 32..39 are no block)
])
def test_the_first_split_is_floor_b_over_n_with_the_remainder_to_the_last(height, cards, split) -> None:
    assert first_split(block_count(height), cards) == split
    assert sum(split) == height >> 4


def test_each_band_starts_at_sixteen_times_the_blocks_before_it() -> None:
    assert BLOCK_LINES == 16
    assert bands([7, 7, 7, 9]) == [(0, 112), (112, 112), (224, 112), (336, 144)]
    assert bands([0, 0, 0, 3]) == [(0, 0), (0, 0), (0, 0), (0, 48)]


@pytest.mark.parametrize("blocks, elapsed, after", [
    ([15, 15], [200.0, 100.0], [14, 16]),           # the slowest gives one to the fastest
    ([15, 15], [100.0, 200.0], [16, 14]),
    ([1, 29], [500.0, 100.0], [1, 29]),             # the slowest would be left with none
    ([10, 10], [100.0, 100.0], [10, 10]),           # equal: nothing moves
    ([10, 10, 10], [50.0, 50.0, 10.0], [9, 10, 11]),  # a tie for slowest: the lower index
    ([10, 10, 10], [50.0, 10.0, 10.0], [9, 11, 10]),  # a tie for fastest: the lower index
    ([0, 0, 0, 3], [0.0, 0.0, 0.0, 300.0], [1, 0, 0, 2]),  # a card not started counts as fastest
])
def test_the_rebalance_moves_one_block_from_the_slowest_to_the_fastest(blocks, elapsed, after) -> None:
    assert rebalance(blocks, elapsed) == after


def test_elapsed_is_tick_times_4096_over_the_clock() -> None:
    assert elapsed_us(84_000, 84) == 4096_000.0
    assert elapsed_us(1000, 42) == pytest.approx(1000 * 4096 / 42)


def _values(start_y: float, psy: float) -> dict:
    return dict(width=800, height=480, pixel_size_x=0.002, pixel_size_y=psy, start_x=-0.8, start_y=start_y,
                background_r=0.1, background_g=0.2, background_b=0.3, fb_stride=800, chip_mask=0xE,
                start=1, cache_clear=1)


def test_a_cards_control_has_its_band_height_and_the_vendors_start_y() -> None:
    full = _values(-0.4985, 0.0021)
    words = card_control(full, 112, 144, exact_rows=False)
    got = CONTROL.unpack(words)
    assert got["height"] == 144 and got["width"] == 800 and got["fb_stride"] == 800
    # start.y = f24(start_y + pixel_size_y * 16 * (blocks before)), here 7 blocks = 112 lines
    assert words[CONTROL.field("start_y").word] == f24_encode(-0.4985 + 0.0021 * 112)
    assert got["start_y"] == f24_decode(f24_encode(-0.4985 + 0.0021 * 112))
    others = [f.name for f in CONTROL.fields if f.name not in ("height", "start_y")]
    assert {k: got[k] for k in others} == {k: CONTROL.unpack(CONTROL.pack(full))[k] for k in others}


def test_a_model_card_keeps_the_full_frames_start_y_and_takes_its_first_row_apart() -> None:
    full = _values(-0.4985, 0.0021)
    words = card_control(full, 112, 144, exact_rows=True)
    one = CONTROL.pack(full)
    assert words[CONTROL.field("start_y").word] == one[CONTROL.field("start_y").word]
    assert CONTROL.unpack(words)["height"] == 144


def _settle(speeds: list[float], blocks: int, frames: int, cost=lambda line: 1000) -> list[list[int]]:
    """The splits of ``frames`` frames of boards of the given speeds (work per tick), each
    frame's ticks the sum of the cost of its lines divided by the board's speed."""
    split = first_split(blocks, len(speeds))
    history = [split]
    for _ in range(frames):
        elapsed = []
        for (line, lines), speed in zip(bands(split), speeds):
            ticks = sum(cost(y) for y in range(line, line + lines)) / speed
            elapsed.append(elapsed_us(int(ticks), 100))
        split = rebalance(split, elapsed)
        history.append(split)
    return history


def test_boards_of_speeds_two_to_one_settle_at_two_to_one_within_ten_frames() -> None:
    history = _settle([2.0, 1.0], 30, 10)
    assert history[0] == [15, 15]
    assert history[5] == [20, 10] and history[10] == [20, 10]


def test_four_unequal_boards_settle_near_their_speed_ratio_and_the_frame_time_falls() -> None:
    speeds = [2.0, 1.0, 1.0, 2.0]
    history = _settle(speeds, 30, 10)

    def frame_time(split):
        return max(b / s for b, s in zip(split, speeds))
    assert history[0] == [7, 7, 7, 9]
    ideal = [30 * s / sum(speeds) for s in speeds]  # 10, 5, 5, 10
    assert all(abs(b - i) <= 1 for b, i in zip(history[10], ideal))
    assert frame_time(history[10]) < frame_time(history[0])
