"""The convention profiles (rcapi.compat, docs/api.md): how a context takes one, how it is
named, and that the declaration, its tests and the docs' table agree. What each switch
does is tests/rcapi/test_compat_switches.py."""
from __future__ import annotations

import ast
import pathlib
import re

import pytest

from rcapi import RC_COMPAT_PROFILE, RC_NO_ERROR, Context, compat
from rchal import open_transport
from rchal.registry import COMPAT

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.delenv(compat.COMPAT_ENV, raising=False)


def test_profiles_and_single_switches_parse_to_their_sets_and_back() -> None:
    every = frozenset(s.name for s in compat.SWITCHES)
    assert compat.parse("gl").switches == frozenset() and compat.parse("vendor").switches == every
    assert compat.parse("vendor,-lookat").switches == every - {"lookat"}
    assert compat.parse("gl,+pixel_corners,+lookat").switches == {"pixel_corners", "lookat"}
    assert compat.parse("gl, pixel_corners").switches == {"pixel_corners"}   # a URL's decoded '+'
    assert compat.parse("vendor,-lookat,+lookat") == compat.VENDOR
    for text in ("gl", "vendor", "vendor,-lookat", "gl,+pixel_corners,+finish_skip",
                 "vendor,-pixel_corners,-emission_query"):
        assert compat.parse(text).name == text
    # the nearer profile names a set: all but one switch is vendor minus one
    assert compat.Profile(every - {"palette"}).name == "vendor,-palette"
    assert compat.parse("gl,+lookat,-lookat").name == "gl"


@pytest.mark.parametrize("text, wrong", [("vendr", "unknown profile 'vendr'"), ("", "unknown profile ''"),
                                         ("vendor,-bogus", "unknown item '-bogus'"),
                                         ("gl,+a,b", "unknown items '\\+a', 'b'"),
                                         ("+lookat", "unknown profile '\\+lookat'")])
def test_an_unknown_value_is_a_value_error_listing_the_accepted(text, wrong) -> None:
    with pytest.raises(ValueError, match=wrong) as e:
        Context(8, 8, render=False, compat=text)
    assert "(gl, vendor)" in str(e.value) and ", ".join(compat.BY_NAME) in str(e.value)
    with pytest.raises(TypeError):
        compat.parse(None)  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="no compat switch 'lokat'"):
        compat.GL.has("lokat")


def test_the_argument_beats_the_url_which_beats_the_environment(monkeypatch) -> None:
    def named(**kw) -> str:
        with Context(8, 8, error_checking=False, **kw) as ctx:
            got = ctx.rcGetString(RC_COMPAT_PROFILE)
            assert ctx.rcGetError() == RC_NO_ERROR and got == ctx.compat.name
            return got
    assert named(device="inproc://") == "gl"
    monkeypatch.setenv(compat.COMPAT_ENV, "vendor,-lookat")
    assert named(device="inproc://") == "vendor,-lookat"
    assert Context(8, 8, render=False).compat.name == "vendor,-lookat"
    assert named(device="inproc://?compat=gl,%2Bpalette") == "gl,+palette"
    assert named(device="inproc://?compat=gl,+palette") == "gl,+palette"   # '+' arrives as a space
    assert named(device="inproc://?compat=vendor", compat="gl") == "gl"
    monkeypatch.setenv(compat.COMPAT_ENV, "bogus")
    with pytest.raises(ValueError, match="RC_COMPAT 'bogus'"):
        Context(8, 8, render=False)
    assert named(device="inproc://?compat=vendor") == "vendor"   # the URL wins before the env is read


def test_a_bad_url_value_names_the_url_option() -> None:
    with pytest.raises(ValueError, match=r"device URL \?compat= 'vendor,-x'"):
        Context(8, 8, device="inproc://?compat=vendor,-x")


def test_the_url_option_is_the_hosts_the_device_factory_never_sees_it(monkeypatch) -> None:
    seen = {}
    from rchal.transports import inproc

    real = inproc.load_device_factory()

    def factory(**options):
        seen.update(options)
        return real(**options)

    monkeypatch.setattr(inproc, "load_device_factory", lambda name="inproc": factory)
    t = open_transport("inproc://?compat=vendor&precision=f32")
    assert t.compat == "vendor" and t.precision == "f32"
    assert "compat" not in seen and seen.get("precision") == "f32"
    t.close()
    assert open_transport("inproc://").compat is None
    assert COMPAT.form.startswith("compat=gl|vendor")


def test_a_capture_keeps_the_urls_host_options(tmp_path) -> None:
    from rchal import open_hal
    hal = open_hal("inproc://?compat=vendor&precision=f64", capture=tmp_path / "s.rcs")
    assert (hal.transport.compat, hal.transport.precision) == ("vendor", "f64")
    hal.close()


def test_every_switch_names_one_layer_and_has_its_test() -> None:
    tests = ast.parse((ROOT / compat.TEST_MODULE).read_text())
    defined = {n.name for n in tests.body if isinstance(n, ast.FunctionDef)}
    for s in compat.SWITCHES:
        assert s.layer in (compat.RCAPI, compat.RCDDK), s
        assert s.test.split("::")[1] in defined, f"{s.name}: no {s.test}"
        assert s.gl and s.vendor
    assert len(compat.BY_NAME) == len(compat.SWITCHES)
    switch_tests = {d for d in defined if d.startswith("test_") and d[5:] in compat.BY_NAME}
    assert len(switch_tests) == len(compat.SWITCHES)


def test_the_rcddk_switches_reach_the_driver_as_fields_not_as_a_profile() -> None:
    """The driver kit never imports the profiles: its switches are fields of the scene it is
    handed (DESIGN 9: each switch applied in one layer)."""
    for path in (ROOT / "rcddk").rglob("*.py"):
        assert "compat" not in path.read_text(), path


def test_the_table_in_docs_api_is_the_declarations() -> None:
    doc = (ROOT / "docs" / "api.md").read_text()
    found = re.search(r"<!-- begin: python -m rcapi.reference compat[^\n]*-->\n(.*?)\n"
                      r"<!-- end: python -m rcapi.reference compat -->", doc, re.S)
    assert found, "docs/api.md lost the switch table (markers around `python -m rcapi.reference compat`)"
    assert found.group(1) == compat.table_markdown(), "docs/api.md's switch table differs: paste " \
        "`python -m rcapi.reference compat`"
