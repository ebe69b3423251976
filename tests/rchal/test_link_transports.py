"""Device URLs for the link transports, the virtual USB device seen through pyusb, and the HAL's
device-side wait; all in this process (the server processes are tests/test_transports_e2e.py)."""
from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest
import usb.core
import usb.util

from rcdevice_sim.serve.server import LinkServer
from rcdevice_sim.serve.streams import SocketStream, listen_unix
from rchal.hal import DeviceTimeout, Hal
from rchal.link.host import LinkClient
from rchal.registry import default_registry
from rchal.spec.registers import CONTROL
from rchal.testing import pipe_pair
from rchal.transport import StreamClosed, TransportError
from rchal.transports import usbsim
from rchal.transports.usb import UsbStream
from rchal.url import open_transport

ACCEPTED_FORMS = tuple(scheme.full_form for scheme in default_registry().schemes())


# URLs -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("url, message", [
    ("gpu://0", "unknown device URL scheme 'gpu'"),
    ("no-scheme", "has no scheme"),
    ("socket://127.0.0.1", "expected socket://HOST:PORT"),
    ("socket://127.0.0.1:notaport", "expected socket://HOST:PORT"),
    ("socket://:5555", "expected socket://HOST:PORT"),
    ("usb://1209", "expected usb://VID:PID"),
    ("usb://xyz:0001", "expected usb://VID:PID"),
    ("usb://12345:0001", "expected usb://VID:PID"),
    ("serial://", "expected serial://PATH"),
    ("usbsim://", "expected usbsim://PATH"),
    ("serial:///dev/null?speed=9600", "unknown option 'speed' for serial://; accepted options: timeout, "
                                      "reply_timeout, retries, max_payload, baud"),
    ("socket://127.0.0.1:1?baud=9600", "unknown option 'baud' for socket://"),
    ("socket://127.0.0.1:1?timeout=soon", "option timeout='soon' is not a number"),
    ("socket://127.0.0.1:1?timeout=-1", "must be positive"),
    ("serial:///dev/null?baud=fast", "option baud='fast' is not a whole number"),
    ("inproc:///x", "inproc:// takes no path"),
])
def test_malformed_urls_name_the_accepted_forms(url: str, message: str) -> None:
    with pytest.raises(ValueError, match="accepted forms") as err:
        open_transport(url)
    assert message in str(err.value)
    assert all(form in str(err.value) for form in ACCEPTED_FORMS)


def test_socket_url_with_no_server_says_what_to_start() -> None:
    with pytest.raises(StreamClosed, match=r"socket://127.0.0.1:9: no device server reachable at "
                                           r"127.0.0.1:9 .*python -m rcdevice_sim serve --tcp 127.0.0.1:9"):
        open_transport("socket://127.0.0.1:9")


def test_serial_url_on_a_missing_port_names_it() -> None:
    with pytest.raises(StreamClosed, match=r"serial:///dev/rc-none\?baud=115200: "
                                           r"cannot open serial port /dev/rc-none: .*No such file"):
        open_transport("serial:///dev/rc-none?baud=115200")


def test_usbsim_url_with_no_server_says_what_to_start(tmp_path) -> None:
    path = tmp_path / "none.sock"
    with pytest.raises(TransportError, match=f"no virtual USB device: nothing listens at {path} .*"
                                             f"serve --usbsim {path}"):
        open_transport(f"usbsim://{path}")


def test_usb_url_names_libusb_or_the_device_it_looked_for() -> None:
    import usb.backend.libusb1 as libusb1
    if libusb1.get_backend() is None:
        expected = "usb://1209:0001: pyusb found no libusb-1.0 library .*apt-get install libusb-1.0-0"
    else:
        expected = "usb://1209:0001: no USB device with VID:PID 1209:0001 is attached"
    with pytest.raises(TransportError, match=expected):
        open_transport("usb://1209:0001")


def test_a_socket_closed_by_another_thread_is_a_closed_stream_not_a_crash() -> None:
    """The relay's race (a pulled cable): one direction's thread closes the socket that the
    other's read is selecting on; pyserial's socket:// then raises ValueError (fd -1), which
    the stream reports as StreamClosed, the end of that direction."""
    import socket

    import serial

    from rchal.link.streams import SerialStream
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen(1)
        port = serial.serial_for_url(f"socket://127.0.0.1:{srv.getsockname()[1]}", timeout=0)
        peer, _ = srv.accept()
        with peer:
            stream = SerialStream(port)
            port._socket.close()              # what the other thread's close does underneath
            with pytest.raises(StreamClosed):
                stream.read(16, 0.05)


def test_link_options_reach_the_client(tmp_path) -> None:
    with usbsim_server(tmp_path) as path:
        client = open_transport(f"usbsim://{path}?timeout=7.5&reply_timeout=0.2&retries=2&max_payload=1024")
        try:
            assert (client.timeout, client.reply_timeout, client.retries, client.payload) == (7.5, 0.2, 2, 1024)
            assert client.url == f"usbsim://{path}?timeout=7.5&reply_timeout=0.2&retries=2&max_payload=1024"
        finally:
            client.close()


# the virtual USB device -----------------------------------------------------------------------
class _Device:
    """Enough of a device model for the link: registers and a little memory."""

    def __init__(self) -> None:
        self.regs = np.zeros(0x10000, np.uint32)
        self.mem = np.zeros(1 << 20, np.uint8)

    def reg_read(self, addr, count):
        return self.regs[addr // 4:addr // 4 + count].copy()

    def reg_write(self, addr, words):
        self.regs[addr // 4:addr // 4 + len(words)] = words

    def mem_read(self, addr, nbytes):
        return self.mem[addr:addr + nbytes].copy()

    def mem_write(self, addr, data):
        self.mem[addr:addr + len(data)] = data

    def mem_size(self):
        return self.mem.size


class usbsim_server:
    """A LinkServer thread behind a unix socket, as ``serve --usbsim`` runs one."""

    def __init__(self, tmp_path, device=None) -> None:
        self.path = str(tmp_path / "dev.sock")
        self.device = device or _Device()
        self.stop = threading.Event()

    def __enter__(self) -> str:
        self.listener = listen_unix(self.path)
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()
        return self.path

    def _serve(self) -> None:
        self.listener.settimeout(0.1)
        while not self.stop.is_set():
            try:
                conn, _ = self.listener.accept()
            except OSError:
                continue
            stream = SocketStream(conn)
            LinkServer(self.device, stream).serve_forever(self.stop)
            stream.close()

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join(5)
        self.listener.close()
        os.unlink(self.path)


def test_pyusb_enumerates_the_virtual_device_with_its_documented_descriptors(tmp_path) -> None:
    with usbsim_server(tmp_path) as path:
        backend = usbsim.UsbSimBackend(path)
        dev = usb.core.find(idVendor=0x1209, idProduct=0x0001, backend=backend)
        assert dev is not None and (dev.bcdUSB, dev.bDeviceClass, dev.bMaxPacketSize0) == (0x0200, 0, 64)
        assert dev.speed == usb.util.SPEED_HIGH and dev.bNumConfigurations == 1
        assert (dev.manufacturer, dev.product, dev.serial_number) == \
            ("rcsdk", "RayCore 1000 device model (usbsim)", path)
        cfg = dev[0]
        assert (cfg.bConfigurationValue, cfg.bNumInterfaces, cfg.wTotalLength) == (1, 1, 32)
        intf = cfg[(0, 0)]
        assert (intf.bInterfaceNumber, intf.bInterfaceClass, intf.bNumEndpoints) == (0, 0xFF, 2)
        eps = [(e.bEndpointAddress, usb.util.endpoint_type(e.bmAttributes), e.wMaxPacketSize) for e in intf]
        assert eps == [(0x01, usb.util.ENDPOINT_TYPE_BULK, 512), (0x81, usb.util.ENDPOINT_TYPE_BULK, 512)]
        # the packed descriptors agree with the fields pyusb read
        raw = usb.control.get_descriptor(dev, 18, usb.util.DESC_TYPE_DEVICE, 0)
        assert bytes(raw) == bytes.fromhex("12010002000000400912010000010102 0301".replace(" ", ""))
        full = usb.control.get_descriptor(dev, 32, usb.util.DESC_TYPE_CONFIG, 0)
        assert len(full) == 32 and bytes(full[9:11]) == bytes([9, 4]) and bytes(full[18:22]) == bytes([7, 5, 1, 2])
        usb.util.dispose_resources(dev)


def test_bulk_transfers_time_out_and_a_closed_cable_is_a_device_gone(tmp_path) -> None:
    with usbsim_server(tmp_path) as path:
        dev = usb.core.find(idVendor=0x1209, idProduct=0x0001, backend=usbsim.UsbSimBackend(path))
        stream = UsbStream(dev, "usbsim-test")
        t0 = time.monotonic()
        assert stream.read(100, 0.05) == b""  # nothing sent: a timeout is an empty read
        assert 0.04 < time.monotonic() - t0 < 0.5
        with pytest.raises(usb.core.USBTimeoutError):
            dev.read(0x81, 512, timeout=10)
        with pytest.raises(usb.core.USBError):
            dev.write(0x81, b"x")  # not an OUT endpoint of this interface
        stream.close()
    # the server and its socket are gone: the device is no longer listed
    assert usb.core.find(idVendor=0x1209, backend=usbsim.UsbSimBackend(path)) is None


def test_the_link_over_pyusb_moves_registers_memory_and_waits(tmp_path) -> None:
    with usbsim_server(tmp_path) as path:
        client = open_transport(f"usbsim://{path}")
        try:
            assert client.payload == 16384 and client.info.name == "rcdevice"
            blob = np.random.default_rng(2).integers(0, 256, 100_000, dtype=np.uint8)
            seen = []
            Hal(client).write_mem(512, blob, progress=lambda done, total: seen.append(done))
            assert np.array_equal(client.read_mem(512, blob.size), blob)
            assert seen[-1] == blob.size and len(seen) == 7
            client.write_regs(0x40, np.arange(8, dtype=np.uint32))
            assert list(client.read_regs(0x40, 8)) == list(range(8))
        finally:
            client.close()


# the HAL waits on the device when the transport can ---------------------------------------------
def test_wait_for_is_one_device_side_wait_on_a_link() -> None:
    device = _Device()
    host_end, device_end = pipe_pair()
    server = LinkServer(device, device_end)
    stop = threading.Event()
    thread = threading.Thread(target=server.serve_forever, args=(stop,), daemon=True)
    thread.start()
    try:
        client = LinkClient(host_end)
        hal = Hal(client)
        end = CONTROL.field("end")
        addr = CONTROL.offset() + end.offset
        threading.Timer(0.3, lambda: device.regs.__setitem__(addr // 4, 1 << end.lsb)).start()
        before = client.stats["requests"]
        waited = hal.wait_for(CONTROL, "end", 1, timeout=5.0)
        assert 0.2 < waited < 2.0
        assert client.stats["requests"] - before == 1, "one WAIT_IRQ, not a REG_READ per poll"
        assert server.ops["WAIT_IRQ"] == 1 and server.ops["REG_READ"] == 0
        with pytest.raises(DeviceTimeout, match=r"waiting for CONTROL.end .* to become 0; it is 1"):
            hal.wait_for(CONTROL, "end", 0, timeout=0.2)
        client.close()
    finally:
        stop.set()
        thread.join(5)
