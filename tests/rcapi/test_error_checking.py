"""Errors that can raise (Context(error_checking=True), RC_ERROR_CHECKING=1), the reason of the
last error (rcGetErrorReason) and the form of every message: constants by name, values as
plain numbers."""
import inspect

import numpy as np
import pytest

import rcapi
from rcapi import *  # noqa: F401,F403
from rcapi import Context, RCError
from rcapi.entry import REGISTRY


def test_error_checking_raises_at_the_failing_call_with_call_name_and_reason():
    with Context(32, 32, render=False, error_checking=True):
        with pytest.raises(RCError) as info:
            rcEnable(RC_FLOAT)
        e = info.value
        assert (e.call, e.code, e.name) == ("rcEnable", RC_INVALID_ENUM, "RC_INVALID_ENUM")
        assert e.why.startswith("capability RC_FLOAT: not one of the")
        assert str(e) == f"rcEnable: RC_INVALID_ENUM: {e.why}"
        # raised, not recorded: the C slot stays clear, the reason stays readable
        assert rcGetError() == RC_NO_ERROR
        assert rcGetErrorReason() == e.why
        with pytest.raises(RCError) as info:
            rcPopMatrix()
        assert info.value.name == "RC_STACK_UNDERFLOW" and info.value.call == "rcPopMatrix"


def test_a_raised_error_changes_no_state():
    with Context(32, 32, render=False, error_checking=True):
        rcTranslatef(1, 2, 3)
        before = rcGetFloatv(RC_MODELVIEW_MATRIX).copy()
        with pytest.raises(RCError):
            rcViewport(0, 0, -1, 5)
        with pytest.raises(RCError):
            rcMatrixMode(0x1234)
        np.testing.assert_array_equal(rcGetFloatv(RC_MODELVIEW_MATRIX), before)
        assert rcGetIntegerv(RC_VIEWPORT).tolist() == [0, 0, 32, 32]


def test_the_c_behaviour_is_the_default(monkeypatch):
    monkeypatch.delenv("RC_ERROR_CHECKING", raising=False)
    with Context(32, 32, render=False) as ctx:
        assert ctx.error_checking is False
        assert rcEnable(RC_FLOAT) is None
        assert rcGetError() == RC_INVALID_ENUM


@pytest.mark.parametrize("value, on", [("1", True), ("0", False)])
def test_the_environment_variable_turns_it_on(monkeypatch, value, on):
    monkeypatch.setenv("RC_ERROR_CHECKING", value)
    with Context(32, 32, render=False) as ctx:
        assert ctx.error_checking is on
    with Context(32, 32, render=False, error_checking=not on) as ctx:  # the argument wins
        assert ctx.error_checking is (not on)


def test_a_bad_environment_value_is_refused(monkeypatch):
    monkeypatch.setenv("RC_ERROR_CHECKING", "yes")
    with pytest.raises(ValueError, match="RC_ERROR_CHECKING='yes': expected 0 or 1"):
        Context(32, 32, render=False)


def test_the_reason_stays_readable_after_rcGetError(ctx):
    assert rcGetErrorReason() == ""
    rcMatrixMode(0x1234)
    rcViewport(0, 0, -1, 5)          # dropped: the first error sticks, and its reason
    reason = ("matrix mode 0x1234: expected RC_MODELVIEW, RC_PROJECTION, RC_TEXTURE or "
              "RC_MATRIX_PALETTE_OES")
    assert rcGetErrorReason() == reason
    assert rcGetError() == RC_INVALID_ENUM
    assert rcGetErrorReason() == reason
    assert rcGetError() == RC_NO_ERROR
    assert rcGetErrorReason() == reason
    rcViewport(0, 0, -1, 5)
    assert rcGetError() == RC_INVALID_VALUE
    assert "-1" in rcGetErrorReason() and "matrix" not in rcGetErrorReason()


BAD_ARGUMENTS = [np.float64(0.5), np.float32(-2.5), np.int64(0x1234), np.int64(-7), np.float64("nan"),
                 np.float64(1e300), 3.5, "RC_FLOAT", None, [np.float64(1.5)] * 3,
                 np.array([0.5, np.inf]), np.array([70000, 1], np.int64)]
FORBIDDEN = ("np.float64(", "np.float32(", "np.int64(", "an RC_* constant", "array(")


def test_no_message_shows_a_numpy_repr_or_an_unnamed_constant():
    """Every rc* function called with every bad argument in every position: each TypeError,
    ValueError and recorded reason shows numbers plainly and constants by name."""
    messages = []
    for name, fn in sorted(REGISTRY.items()):
        params = [p for p in inspect.signature(fn.__wrapped__).parameters.values()][1:]
        arity = sum(1 for p in params if p.default is p.empty and p.kind == p.POSITIONAL_OR_KEYWORD)
        for bad in BAD_ARGUMENTS:
            for pos in range(max(arity, 1)):
                call = [0] * arity
                if arity:
                    call[pos] = bad
                with Context(16, 16, render=False) as ctx:
                    try:
                        fn(ctx, *call)
                    except (TypeError, ValueError) as e:
                        messages.append((name, call, str(e)))
                    messages.append((name, call, ctx.errors.reason))
    assert len(messages) > 1000
    bad = [m for m in messages if any(f in m[2] for f in FORBIDDEN)]
    assert not bad, bad[:10]
    named = [m for m in messages if "RC_INVALID_ENUM" in m[2] or "0x1234" in m[2]]
    assert named, "the sweep reached no enum message"


def test_rcerror_is_exported():
    assert rcapi.RCError is RCError
    assert "rcGetErrorReason" in rcapi.__all__
