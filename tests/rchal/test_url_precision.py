"""?precision= in a device URL: validated, kept on the transport, passed to inproc's device."""
import pytest

from rchal.spec.registers import SIMX
from rchal.url import open_transport


def test_inproc_builds_its_device_with_the_precision():
    t = open_transport("inproc://?precision=f64&memory_mib=16")
    assert t.precision == "f64"
    assert t.device.regs.get(SIMX, "variant") == 1
    assert open_transport("inproc://?memory_mib=16").precision is None


def test_link_urls_take_it_without_passing_it_to_the_link(monkeypatch):
    from rchal.link import connect
    from rchal.transports import socket
    seen = {}

    class Dummy:
        pass

    class Stream:
        def close(self):
            pass

    def fake_stream(target):
        seen["addr"] = target.removeprefix("socket://")
        return Stream()

    def fake_client(stream, url, **kw):
        seen.update(kw)
        return Dummy()
    monkeypatch.setattr(socket, "open_serial_stream", fake_stream)
    monkeypatch.setattr(connect, "LinkClient", fake_client)
    t = open_transport("socket://127.0.0.1:5000?precision=f32&retries=2")
    assert t.precision == "f32" and seen == {"addr": "127.0.0.1:5000", "retries": 2}


def test_an_unknown_precision_names_the_variants():
    with pytest.raises(ValueError, match="expected one of f24, f64, f24x, f32"):
        open_transport("socket://127.0.0.1:5000?precision=f16")
