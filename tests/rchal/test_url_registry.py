"""The transport registry: the installed schemes, a new scheme or wrapper as one object, the
option declarations and their errors, and the README's URL tables (generated from it)."""
from __future__ import annotations

import pathlib
import re

import numpy as np
import pytest

from rchal.__main__ import url_tables_markdown
from rchal.options import Option, OptionSet, UrlError
from rchal.registry import Registry, Scheme, Wrapper, default_registry
from rchal.transport import Transport
from rchal.transports.inproc import InprocTransport
from rchal.url import open_transport

ROOT = pathlib.Path(__file__).resolve().parents[2]


# every unknown option is the documented ValueError ------------------------------------------
def test_an_unknown_inproc_option_is_a_value_error_naming_it_and_the_accepted_ones() -> None:
    with pytest.raises(ValueError) as err:
        open_transport("inproc://?bogus=1")
    text = str(err.value)
    assert "unknown option 'bogus' for inproc://" in text
    assert "accepted options: memory_mib, clock_mhz, threads, precision" in text
    forms = text.partition("accepted forms: ")[2]
    assert "inproc://" in forms and "socket://HOST:PORT" in forms


@pytest.mark.parametrize("url, accepted", [
    ("inproc://?speed=1", "memory_mib, clock_mhz, threads, precision, compat, capture"),
    ("serial:///dev/null?speed=1", "timeout, reply_timeout, retries, max_payload, baud, precision, compat, capture"),
    ("socket://127.0.0.1:1?speed=1", "timeout, reply_timeout, retries, max_payload, token, precision, compat, capture"),
    ("usb://1209:0001?speed=1", "timeout, reply_timeout, retries, max_payload, precision, compat, capture"),
    ("usbsim:///tmp/x.sock?speed=1", "timeout, reply_timeout, retries, max_payload, precision, compat, capture"),
])
def test_every_scheme_rejects_an_unknown_option_before_opening_anything(url: str, accepted: str) -> None:
    with pytest.raises(UrlError, match=f"unknown option 'speed' for .*accepted options: {accepted}; accepted forms"):
        open_transport(url)


@pytest.mark.parametrize("url, message", [
    ("socket://127.0.0.1:1?max_payload=100", "option max_payload='100' must be 256..65536"),
    ("socket://127.0.0.1:1?retries=-1", "option retries='-1' must be >= 0"),
    ("socket://127.0.0.1:1?timeout=nan", "option timeout='nan' is not a finite number"),
    ("inproc://?memory_mib=0", "option memory_mib='0' must be positive"),
    ("inproc://?memory_mib=lots", "option memory_mib='lots' is not a whole number"),
])
def test_a_value_out_of_its_declared_range_is_refused_with_the_range(url: str, message: str) -> None:
    with pytest.raises(UrlError, match="accepted forms") as err:
        open_transport(url)
    assert message in str(err.value)


# the installed schemes ----------------------------------------------------------------------
def test_the_installed_registry_holds_the_six_schemes_with_their_forms() -> None:
    registry = default_registry()
    assert registry.names == ("dask", "inproc", "serial", "socket", "usb", "usbsim")
    assert [s.full_form for s in registry.schemes()] == [
        "dask://HOST:PORT[?workers=N&timeout=S&memory_mib=N&clock_mhz=MHZ&threads=N]",
        "inproc://[?memory_mib=N&clock_mhz=MHZ&threads=N]", "serial://PATH[?baud=N]",
        "socket://HOST:PORT[?token=SECRET]", "usb://VID:PID", "usbsim://PATH"]
    assert registry.forms_text().endswith(
        "link URLs (serial://, socket://, usb://, usbsim://) also take "
        "?timeout=S&reply_timeout=S&retries=N&max_payload=N; every URL takes "
        "?precision=f24|f64|f24x|f32&compat=gl|vendor[,+SWITCH|,-SWITCH...]&capture=PATH")


def test_a_scheme_module_is_imported_only_when_a_url_names_it() -> None:
    loaded = []

    def loader(name: str):
        def load() -> Scheme:
            loaded.append(name)
            return default_registry().scheme(name)
        return load
    registry = Registry({name: loader(name) for name in ("inproc", "usb")})
    t = open_transport("inproc://?memory_mib=1", registry)
    assert isinstance(t, InprocTransport) and t.mem_size() == 1 << 20
    assert loaded == ["inproc"]


# a new transport is one object ---------------------------------------------------------------
class _Loop(Transport):
    """Registers and memory in two arrays: enough of a device to open through a URL."""

    def __init__(self, words: int, url: str) -> None:
        self.regs = np.zeros(words, np.uint32)
        self.mem = np.zeros(4096, np.uint8)
        self.url = url

    def read_regs(self, addr, count):
        return self.regs[addr // 4:addr // 4 + count].copy()

    def write_regs(self, addr, words):
        self.regs[addr // 4:addr // 4 + len(words)] = words

    def read_mem(self, addr, nbytes, progress=None):
        return self.mem[addr:addr + nbytes].copy()

    def write_mem(self, addr, data, progress=None):
        self.mem[addr:addr + len(data)] = data

    def mem_size(self):
        return self.mem.size


def _open_loop(url, rest, options):
    if rest != "here":
        raise UrlError("expected loop://here")
    return _Loop(options.get("words", 16), url)


SHARED = OptionSet("loop URLs", (Option("flavour", str, "a shared option", choices=("a", "b")),))
LOOP = Scheme("loop", "loop://here", "registers in an array", _open_loop,
              options=(Option("words", int, "register words", "N", 16, minimum=1, maximum=1024),), shared=(SHARED,))


class _Counting(Transport):
    """A wrapper that counts the register writes of the transport it wraps."""

    def __init__(self, inner: Transport, label: str) -> None:
        self.inner, self.label, self.writes = inner, label, 0

    def read_regs(self, addr, count):
        return self.inner.read_regs(addr, count)

    def write_regs(self, addr, words):
        self.writes += 1
        self.inner.write_regs(addr, words)

    def read_mem(self, addr, nbytes, progress=None):
        return self.inner.read_mem(addr, nbytes, progress)

    def write_mem(self, addr, data, progress=None):
        self.inner.write_mem(addr, data, progress)

    def mem_size(self):
        return self.inner.mem_size()


COUNT = Wrapper(Option("count", str, "count register writes under a label", "LABEL"),
                lambda transport, label, url: _Counting(transport, label))


def test_a_new_scheme_is_one_declaration_with_its_options_parsed_and_listed() -> None:
    registry = Registry.of([LOOP])
    t = open_transport("loop://here?words=8&flavour=b", registry)
    assert isinstance(t, _Loop) and t.regs.size == 8 and t.url == "loop://here?words=8&flavour=b"
    assert registry.forms_text() == ("accepted forms: loop://here[?words=N]; loop URLs (loop://) also take "
                                     "?flavour=a|b; every URL takes ?precision=f24|f64|f24x|f32"
                                     "&compat=gl|vendor[,+SWITCH|,-SWITCH...]")
    with pytest.raises(UrlError, match=r"'loop://there': expected loop://here; accepted forms: loop://here"):
        open_transport("loop://there", registry)
    with pytest.raises(UrlError, match=r"option words='0' must be 1..1024"):
        open_transport("loop://here?words=0", registry)
    with pytest.raises(UrlError, match=r"option flavour='c': expected one of a, b"):
        open_transport("loop://here?flavour=c", registry)


def test_a_wrapper_option_is_accepted_on_every_url_and_wraps_what_it_opened() -> None:
    registry = Registry.of([LOOP, default_registry().scheme("inproc")], [COUNT])
    t = open_transport("loop://here?count=frames&precision=f64", registry)
    assert isinstance(t, _Counting) and isinstance(t.inner, _Loop) and t.label == "frames"
    assert t.precision == "f64", "the URL-wide precision lands on the transport the caller gets"
    t.write_regs(4, np.array([7, 8], np.uint32))
    assert t.writes == 1 and list(t.read_regs(4, 2)) == [7, 8]
    assert open_transport("loop://here", registry).__class__ is _Loop
    with pytest.raises(UrlError, match="accepted options: memory_mib, clock_mhz, threads, precision, compat, count;"):
        open_transport("inproc://?bogus=1", registry)
    assert registry.forms_text().endswith("every URL takes ?precision=f24|f64|f24x|f32"
                                          "&compat=gl|vendor[,+SWITCH|,-SWITCH...]&count=LABEL")


def test_a_wrapper_that_fails_closes_the_transport_it_was_given() -> None:
    closed = []

    class Closing(_Loop):
        def close(self):
            closed.append(True)

    def refuse(transport, value, url):
        raise OSError(f"cannot record to {value}")
    scheme = Scheme("loop", "loop://here", "", lambda url, rest, options: Closing(4, url))
    registry = Registry.of([scheme], [Wrapper(Option("capture", str, "record", "PATH"), refuse)])
    with pytest.raises(OSError, match="cannot record to /nowhere"):
        open_transport("loop://here?capture=/nowhere", registry)
    assert closed == [True]


def test_an_entry_point_must_give_a_scheme_of_its_own_name() -> None:
    registry = Registry({"loop": lambda: LOOP, "other": lambda: LOOP, "junk": lambda: 42})
    with pytest.raises(TypeError, match="entry point 'other' of group 'rcsdk.transports' gives .*expected a "
                                        "Scheme named 'other'"):
        registry.scheme("other")
    with pytest.raises(TypeError, match="entry point 'junk'"):
        registry.schemes()


def test_a_scheme_may_not_declare_an_option_twice() -> None:
    twice = Scheme("loop", "loop://here", "", _open_loop, options=(Option("precision", str, "again"),))
    with pytest.raises(RuntimeError, match="loop:// declares option 'precision' twice"):
        open_transport("loop://here", Registry.of([twice]))


def test_an_empty_registry_says_that_nothing_is_installed() -> None:
    with pytest.raises(UrlError, match="unknown device URL scheme 'inproc' .*no URL scheme is registered in "
                                       r"entry point group 'rcsdk.transports'; is the rcsdk package installed"):
        open_transport("inproc://", Registry({}))


# the README -----------------------------------------------------------------------------------
def test_the_readme_url_tables_are_the_registry_s() -> None:
    readme = (ROOT / "README.md").read_text()
    found = re.search(r"<!-- begin: python -m rchal urls[^\n]*-->\n(.*?)\n<!-- end: python -m rchal urls -->",
                      readme, re.S)
    assert found, "README.md lost its generated URL tables (markers around `python -m rchal urls` output)"
    assert found.group(1) == url_tables_markdown(), "README.md's URL tables differ: paste `python -m rchal urls`"


def test_the_url_tables_list_every_scheme_and_option() -> None:
    tables = url_tables_markdown()
    for form in ("`inproc://[?memory_mib=N&clock_mhz=MHZ&threads=N]`", "`serial://PATH[?baud=N]`",
                 "`socket://HOST:PORT[?token=SECRET]`", "`usb://VID:PID`", "`usbsim://PATH`"):
        assert f"| {form} |" in tables
    for row in ("| `precision` | every URL | `f24`, `f64`, `f24x`, `f32` |",
                "| `baud` | `serial://` | whole number > 0 | 115200 |",
                "| `timeout` | `serial://`, `socket://`, `usb://`, `usbsim://` | number > 0 | 10 |",
                "| `max_payload` | `serial://`, `socket://`, `usb://`, `usbsim://` | whole number 256..65536 "
                "| 16384 |"):
        assert row in tables
