"""Device lists (several boards, HARDWARE.md 8): ``open_transports`` of a comma-separated
string, of a Python list and of ``RC_DEVICE``; a scheme that opens several (``opens_many``);
``open_transport`` refusing both; every URL checked before any is opened."""
from __future__ import annotations

import numpy as np
import pytest

from rchal import open_hals
from rchal.options import Option, UrlError
from rchal.registry import Registry, Scheme, Wrapper
from rchal.transport import Transport
from rchal.url import device_urls, open_transport, open_transports


class Board(Transport):
    """A transport that remembers its URL's rest and whether it was closed."""

    def __init__(self, rest: str) -> None:
        self.rest, self.closed = rest, False

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        return np.zeros(count, np.uint32)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        pass

    def read_mem(self, addr: int, nbytes: int, progress=None) -> np.ndarray:
        return np.zeros(nbytes, np.uint8)

    def write_mem(self, addr: int, data: np.ndarray, progress=None) -> None:
        pass

    def mem_size(self) -> int:
        return 1 << 20

    def close(self) -> None:
        self.closed = True


class Wrapped(Board):
    def __init__(self, inner: Board, tag: str) -> None:
        super().__init__(inner.rest)
        self.inner, self.tag = inner, tag


opened: list[Board] = []


def _one(url, rest, options):
    if rest == "fail":
        raise OSError("no such board")
    opened.append(Board(rest))
    return opened[-1]


def _pool(url, rest, options):
    members = [Board(f"{rest}#{i}") for i in range(int(options.get("n", 2)))]
    opened.extend(members)
    return members


REGISTRY = Registry.of(
    [Scheme("one", "one://NAME", "one board", _one),
     Scheme("pool", "pool://NAME", "several boards", _pool, options=(Option("n", int, "boards", "N"),),
            opens_many=True)],
    [Wrapper(Option("tag", str, "a tag", "T"), lambda t, v, url: Wrapped(t, v))])


@pytest.fixture(autouse=True)
def _fresh() -> None:
    opened.clear()


def test_a_comma_separated_string_opens_one_transport_per_url_in_order() -> None:
    ts = open_transports("one://a,one://b?precision=f64,one://c", REGISTRY)
    assert [t.rest for t in ts] == ["a", "b", "c"]
    assert [t.precision for t in ts] == [None, "f64", None]


def test_a_python_list_is_taken_as_it_is_even_with_commas_inside_a_url() -> None:
    ts = open_transports(["one://a,b", "one://c"], REGISTRY)
    assert [t.rest for t in ts] == ["a,b", "c"]


def test_a_comma_splits_only_where_another_scheme_follows() -> None:
    assert device_urls("one://a,b?tag=x,y,pool://p") == ["one://a,b?tag=x,y", "pool://p"]


def test_rc_device_may_hold_a_list(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RC_DEVICE", "one://a, one://b")
    assert [t.rest for t in open_transports(None, REGISTRY)] == ["a", "b"]


def test_a_scheme_that_opens_many_gives_each_member_the_wrappers_and_precision() -> None:
    ts = open_transports("one://a,pool://p?n=3&tag=t&precision=f32", REGISTRY)
    assert [t.rest for t in ts] == ["a", "p#0", "p#1", "p#2"]
    assert [type(t).__name__ for t in ts] == ["Board"] + ["Wrapped"] * 3
    assert all(t.tag == "t" and t.precision == "f32" for t in ts[1:])


def test_a_wrapper_with_a_member_rule_gives_each_member_of_a_pool_its_own_value() -> None:
    """?capture=PATH on a pool URL once wrapped every board with the same file (both recorders
    wrote one stream); a wrapper's member rule now names the boards after the first."""
    registry = Registry.of(REGISTRY.schemes(),
                           [Wrapper(Option("tag", str, "a tag", "T"), lambda t, v, url: Wrapped(t, v),
                                    lambda v, k: f"{v}.{k}")])
    ts = open_transports("pool://p?n=3&tag=t,one://a?tag=u", registry)
    assert [t.tag for t in ts] == ["t", "t.1", "t.2", "u"]


def test_the_capture_wrapper_names_a_pools_boards_after_the_first() -> None:
    from rchal.capture.option import WRAPPER
    assert [WRAPPER.member(f"/tmp/run{ext}", k) for k, ext in ((1, ".rcs"), (2, ".rcs"), (1, ""))] == \
        ["/tmp/run.1.rcs", "/tmp/run.2.rcs", "/tmp/run.1"]


def test_open_transport_refuses_a_list_and_a_pool_naming_open_transports() -> None:
    with pytest.raises(UrlError, match="names 2 devices; open_transports"):
        open_transport("one://a,one://b", REGISTRY)
    with pytest.raises(UrlError, match="pool:// opens several devices; open them with open_transports"):
        open_transport("pool://p", REGISTRY)


def test_every_url_is_checked_before_any_is_opened() -> None:
    with pytest.raises(UrlError, match="unknown option 'bogus' for one://"):
        open_transports("one://a,one://b?bogus=1", REGISTRY)
    assert opened == []


def test_a_url_that_fails_to_open_closes_those_already_open() -> None:
    with pytest.raises(OSError, match="no such board"):
        open_transports("one://a,pool://p,one://fail", REGISTRY)
    assert len(opened) == 3 and all(t.closed for t in opened)


@pytest.mark.parametrize("urls, message", [([], "an empty list"), (["one://a", ""], "holds an empty URL")])
def test_an_empty_member_or_list_is_a_url_error(urls, message) -> None:
    with pytest.raises(UrlError, match=message):
        open_transports(urls, REGISTRY)


def test_open_hals_opens_inproc_boards_and_refuses_one_capture_file_for_several(tmp_path) -> None:
    hals = open_hals("inproc://,inproc://?memory_mib=64")
    try:
        assert len(hals) == 2 and hals[1].mem_size() == 64 << 20
        assert hals[0].transport.device is not hals[1].transport.device
    finally:
        for h in hals:
            h.close()
    with pytest.raises(ValueError, match="a command stream records one device"):
        open_hals("inproc://,inproc://", capture=str(tmp_path / "x.rcs"))
