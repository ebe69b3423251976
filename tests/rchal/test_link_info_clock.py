"""The INFO answer's clock (a compatible addition to link version 1): announced after the
name behind a NUL, read back by a host; absent from an older device's answer; shown as the
tail of the name by a host that predates it."""
from __future__ import annotations

from rchal.wire.protocol import INFO_FORMAT, LinkInfo


def test_the_clock_travels_after_the_name() -> None:
    info = LinkInfo(1, 16384, 256 << 20, 0.1, "rcdevice", 84)
    assert info.pack().endswith(b"rcdevice\0clock_mhz=84")
    assert LinkInfo.unpack(info.pack()) == info


def test_an_older_devices_answer_has_no_clock() -> None:
    old = INFO_FORMAT.pack(1, 16384, 1 << 20, 100) + b"rcdevice"
    assert LinkInfo.unpack(old).clock_mhz is None and LinkInfo.unpack(old).name == "rcdevice"
    assert LinkInfo(1, 16384, 1 << 20, 0.1, "rcdevice").pack() == old


def test_an_older_host_reads_the_extension_as_the_tail_of_the_name() -> None:
    payload = LinkInfo(1, 16384, 1 << 20, 0.1, "rcdevice", 100).pack()
    version, max_payload, mem, keepalive = INFO_FORMAT.unpack_from(payload)
    assert (version, max_payload, mem, keepalive) == (1, 16384, 1 << 20, 100)
    assert payload[INFO_FORMAT.size:].decode() == "rcdevice\0clock_mhz=100"


def test_a_malformed_clock_is_no_clock() -> None:
    for ext in (b"clock_mhz=", b"clock_mhz=fast", b"clock_mhz=0", b"other=1"):
        payload = INFO_FORMAT.pack(1, 256, 1, 100) + b"dev\0" + ext
        assert LinkInfo.unpack(payload).clock_mhz is None
