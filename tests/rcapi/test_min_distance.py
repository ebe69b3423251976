"""rcMinDistance / rcMinDistancex: the hardware's minimum hit distance (AST.min_dist). The
register keeps only the exponent, so the device uses the power of two at or below the
distance, and rcGetFloatv(RC_MIN_DISTANCE) returns that programmed value."""
import math

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context
from rchal.spec.numformats import F24_MAX, f24_decode
from rchal.spec.registers import AST


def programmed(d: float) -> float:
    """The power of two at or below d (exact for the float32 values used here)."""
    return 2.0 ** math.floor(math.log2(d))


def test_default_is_the_ddks_2_to_the_minus_15(ctx):
    assert rcGetFloatv(RC_MIN_DISTANCE)[0] == 2.0 ** -15
    assert rcGetFixedv(RC_MIN_DISTANCE)[0] == 2  # trunc(2^-15 * 65536)


@pytest.mark.parametrize("d", [2.0 ** -10, 0.001, 0.75, 1.0, 3.0, 1e-12, 2.0 ** -62, 1e19])
def test_the_getter_returns_the_power_of_two_at_or_below(ctx, d):
    rcMinDistance(d)
    assert rcGetError() == RC_NO_ERROR
    assert rcGetFloatv(RC_MIN_DISTANCE)[0] == np.float32(programmed(d))


def test_the_fixed_form(ctx):
    rcMinDistancex(3 * 65536 // 2)        # 1.5
    assert rcGetFloatv(RC_MIN_DISTANCE)[0] == 1.0
    rcMinDistancex(1)                     # 2^-16
    assert rcGetFloatv(RC_MIN_DISTANCE)[0] == 2.0 ** -16
    rcMinDistancex(-65536)
    assert rcGetError() == RC_INVALID_VALUE


@pytest.mark.parametrize("d", [0.0, -1.0, -0.0, float("nan"), float("inf"), 2.0 ** -63, F24_MAX * 1.01])
def test_bad_distances_are_invalid_value_and_change_nothing(ctx, d):
    rcMinDistance(0.5)
    rcMinDistance(d)
    assert rcGetError() == RC_INVALID_VALUE
    assert rcGetFloatv(RC_MIN_DISTANCE)[0] == 0.5


def test_the_device_register_gets_the_exponent_only():
    with Context(16, 16) as ctx:
        hal = ctx.driver.hal
        assert hal.read_block(AST)["min_dist"] == 2.0 ** -15          # at creation, as the DDK
        rcMinDistance(0.01)
        rcFinish()
        assert rcGetError() == RC_NO_ERROR
        word = int(hal.read_words(AST.offset(), AST.dwords)[AST.field("min_dist").word])
        assert word & 0xFFFF == 0 and f24_decode(word) == 2.0 ** -7
        assert rcGetFloatv(RC_MIN_DISTANCE)[0] == 2.0 ** -7
