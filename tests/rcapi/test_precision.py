"""Precision selection (DESIGN 6): Context(precision=), ?precision= in the URL, RC_PRECISION,
Context.set_precision, and rcGetString(RC_PRECISION_SIMX)."""
import pytest

from rcapi import (RC_EXTENSIONS, RC_INVALID_ENUM, RC_NO_ERROR, RC_PRECISION_SIMX, Context,
                   rcGetError, rcGetString)
from rchal.hal import Hal
from rchal.testing import SilentBoard
from rchal.spec.registers import SIMX

URL = "inproc://?memory_mib=16"


def variant(ctx):
    return ctx.driver.hal.read_field(SIMX, "variant")


def test_default_is_f24(monkeypatch):
    monkeypatch.delenv("RC_PRECISION", raising=False)
    with Context(16, 16, device=URL) as ctx:
        assert rcGetString(RC_PRECISION_SIMX) == "f24" and variant(ctx) == 0
        assert "RC_SIMX_precision" in rcGetString(RC_EXTENSIONS).split()


def test_argument_url_and_environment_in_that_order(monkeypatch):
    monkeypatch.setenv("RC_PRECISION", "f32")
    with Context(16, 16, device=URL) as ctx:
        assert ctx.precision == "f32" and variant(ctx) == 3
    with Context(16, 16, device=URL + "&precision=f64") as ctx:
        assert rcGetString(RC_PRECISION_SIMX) == "f64" and variant(ctx) == 1
    with Context(16, 16, device=URL + "&precision=f64", precision="f24x") as ctx:
        assert rcGetString(RC_PRECISION_SIMX) == "f24x" and variant(ctx) == 2
    monkeypatch.setenv("RC_PRECISION", "f99")
    with pytest.raises(ValueError, match="RC_PRECISION='f99'"):
        Context(16, 16, device=URL)


def test_set_precision_switches_the_device(monkeypatch):
    monkeypatch.delenv("RC_PRECISION", raising=False)
    with Context(16, 16, device=URL) as ctx:
        ctx.set_precision("f64")
        assert rcGetString(RC_PRECISION_SIMX) == "f64" and variant(ctx) == 1
        assert rcGetError() == RC_NO_ERROR
        with pytest.raises(ValueError, match="expected one of"):
            ctx.set_precision("double")


def test_without_a_device_the_requested_one(monkeypatch):
    monkeypatch.delenv("RC_PRECISION", raising=False)
    with Context(16, 16, render=False, precision="f32"):
        assert rcGetString(RC_PRECISION_SIMX) == "f32"
    with pytest.raises(ValueError, match="expected one of"):
        Context(16, 16, render=False, precision="F64")




def test_a_real_board_has_no_precision_extension(monkeypatch):
    import rcapi.context as context_module
    monkeypatch.delenv("RC_PRECISION", raising=False)
    monkeypatch.setattr(context_module, "open_hals", lambda url: [Hal(SilentBoard())])
    with Context(16, 16):
        assert rcGetString(RC_EXTENSIONS) == ""
        assert rcGetString(RC_PRECISION_SIMX) is None and rcGetError() == RC_INVALID_ENUM
    with pytest.raises(ValueError, match="real board"):
        Context(16, 16, precision="f64")
