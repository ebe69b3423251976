"""``usb://VID:PID``: the link protocol over the bulk endpoints of a USB device, through pyusb.

A RayCore board behind a USB bridge (or anything speaking the link protocol on one
vendor-class interface) is found with ``usb.core.find`` on libusb-1.0, configured with its
first configuration, and its first interface's bulk OUT and bulk IN endpoints carry the
frames: the host writes each frame to OUT, and reads IN with the stream's timeout. The same
``UsbStream`` runs over the simulated device of ``usbsim://`` (``rchal.transports.usbsim``),
so the pyusb code path tested there is this one.

A device must end every IN transfer with a short packet (a zero-length packet after a frame
that fills whole packets) so that a read returns when a frame is complete; without one the
read returns at its timeout, which costs latency but not correctness (partial data on a
timeout is kept). ``byte_time`` is 0: a high-speed bulk pipe moves a frame in microseconds.
"""
from __future__ import annotations

import array
import errno
import math
from typing import Any, Mapping

from ..link.connect import LINK_OPTIONS, open_link
from ..link.host import LinkClient
from ..options import UrlError
from ..registry import Scheme
from ..wire.bytestream import ByteStream
from ..wire.errors import LinkTimeout, StreamClosed, TransportError

WRITE_TIMEOUT = 2.0
"""Seconds a bulk OUT transfer may take before the write is LinkTimeout (a stalled device)."""
READ_SIZE = 65536
"""Bytes asked of the IN endpoint per read (a multiple of every bulk packet size)."""


def _usb():
    try:
        import usb.core
        import usb.util
    except ImportError as e:  # pragma: no cover - pyusb is a dependency
        raise TransportError(f"usb:// needs pyusb (pip install pyusb): {e}") from e
    return usb


class UsbStream(ByteStream):
    """The bulk OUT/IN endpoint pair of interface 0 of an opened pyusb ``Device``.

    ``what`` names the device in errors (the URL). Timeouts are LinkTimeout (write) or an
    empty read; a device gone (unplugged, the simulated cable closed) is StreamClosed.
    """

    byte_time = 0.0

    def __init__(self, dev, what: str) -> None:
        usb = _usb()
        self.dev, self.what = dev, what
        self._pending = b""
        try:
            dev.set_configuration()
            intf = dev.get_active_configuration()[(0, 0)]
            self._detach_kernel_driver(intf.bInterfaceNumber)
            usb.util.claim_interface(dev, intf)
        except usb.core.USBError as e:
            raise _usb_error(e, f"{what}: cannot configure the device") from e
        self.ep_out = self._endpoint(intf, usb.util.ENDPOINT_OUT)
        self.ep_in = self._endpoint(intf, usb.util.ENDPOINT_IN)
        self.packet = int(self.ep_in.wMaxPacketSize) or 512

    def _detach_kernel_driver(self, number: int) -> None:
        try:
            if self.dev.is_kernel_driver_active(number):
                self.dev.detach_kernel_driver(number)
        except (NotImplementedError, _usb().core.USBError):
            pass  # backends without kernel drivers (usbsim, some platforms)

    def _endpoint(self, intf, direction: int):
        usb = _usb()
        ep = usb.util.find_descriptor(
            intf, custom_match=lambda e: usb.util.endpoint_direction(e.bEndpointAddress) == direction
            and usb.util.endpoint_type(e.bmAttributes) == usb.util.ENDPOINT_TYPE_BULK)
        if ep is None:
            kind = "OUT" if direction == usb.util.ENDPOINT_OUT else "IN"
            raise TransportError(f"{self.what}: interface {intf.bInterfaceNumber} has no bulk {kind} "
                                 f"endpoint; expected a bulk OUT/IN pair carrying the link protocol")
        return ep

    def write(self, data: bytes) -> None:
        usb = _usb()
        view = memoryview(data)
        while view:
            chunk = array.array("B")
            chunk.frombytes(view)
            try:
                n = self.ep_out.write(chunk, timeout=max(1, round(WRITE_TIMEOUT * 1000)))
            except usb.core.USBTimeoutError as e:
                raise LinkTimeout(f"{self.what}: bulk OUT of {len(view)} bytes not taken by the device "
                                  f"within {WRITE_TIMEOUT} s") from e
            except usb.core.USBError as e:
                raise _usb_error(e, f"{self.what}: bulk OUT") from e
            view = view[n:]

    def read(self, max_bytes: int, timeout: float) -> bytes:
        usb = _usb()
        if not self._pending:
            size = max(self.packet, READ_SIZE // self.packet * self.packet)
            buf = usb.util.create_buffer(size)
            # pyusb/libusb take a timeout of 0 as "forever": never ask for less than 1 ms
            ms = max(1, math.ceil(max(timeout, 0.0) * 1000))
            try:
                n = self.ep_in.read(buf, timeout=ms)
            except usb.core.USBTimeoutError:
                return b""
            except usb.core.USBError as e:
                raise _usb_error(e, f"{self.what}: bulk IN") from e
            self._pending = buf[:n].tobytes()
        data, self._pending = self._pending[:max_bytes], self._pending[max_bytes:]
        return data

    def close(self) -> None:
        try:
            _usb().util.dispose_resources(self.dev)
        except Exception:  # noqa: BLE001 - closing a device that is gone is not an error
            pass


def _usb_error(e: Exception, context: str) -> TransportError:
    """StreamClosed for a device that is gone, TransportError for anything else."""
    code = getattr(e, "errno", None)
    if code in (errno.ENODEV, errno.EPIPE, errno.ESHUTDOWN, errno.EIO, errno.ENOENT):
        return StreamClosed(f"{context}: {e} (device gone?)")
    if code == errno.EACCES:
        return TransportError(f"{context}: {e}: no permission on the USB device node "
                              f"(run as root or add a udev rule for the VID:PID)")
    return TransportError(f"{context}: {e}")


def find_usb(vid: int, pid: int, backend=None, what: str = ""):
    """The pyusb ``Device`` with this VID:PID on ``backend`` (default: libusb-1.0)."""
    usb = _usb()
    what = what or f"usb://{vid:04x}:{pid:04x}"
    if backend is None:
        import usb.backend.libusb1 as libusb1
        backend = libusb1.get_backend()
        if backend is None:
            raise TransportError(f"{what}: pyusb found no libusb-1.0 library (Debian: apt-get install "
                                 f"libusb-1.0-0); the simulated device needs none: usbsim://PATH")
    try:
        dev = usb.core.find(idVendor=vid, idProduct=pid, backend=backend)
    except usb.core.USBError as e:
        raise _usb_error(e, f"{what}: enumerating USB devices") from e
    if dev is None:
        raise TransportError(f"{what}: no USB device with VID:PID {vid:04x}:{pid:04x} is attached "
                             f"(lsusb lists what is)")
    return dev


def open_usb_stream(vid: int, pid: int, backend=None, what: str = "") -> UsbStream:
    """A UsbStream on the device with this VID:PID (see ``find_usb``)."""
    what = what or f"usb://{vid:04x}:{pid:04x}"
    return UsbStream(find_usb(vid, pid, backend, what), what)


def vid_pid(rest: str) -> tuple[int, int]:
    """The (VID, PID) of ``rest`` = ``VID:PID``, 16-bit hex ids."""
    vid, sep, pid = rest.partition(":")
    try:
        ids = int(vid, 16), int(pid, 16)
    except ValueError:
        ids = None
    if not sep or ids is None or not all(0 <= i <= 0xFFFF for i in ids):
        raise UrlError("expected usb://VID:PID with 16-bit hex ids")
    return ids


def open_usb(url: str, rest: str, options: Mapping[str, Any]) -> LinkClient:
    """A LinkClient on the bulk endpoints of the attached board with this VID:PID."""
    vid, pid = vid_pid(rest)
    return open_link(open_usb_stream(vid, pid, what=url), url, options)


SCHEME = Scheme("usb", "usb://VID:PID",
                "a board on USB bulk endpoints through pyusb and libusb-1.0 (hex ids, e.g. `usb://1209:0001`; "
                "Debian package `libusb-1.0-0`)",
                open_usb, shared=(LINK_OPTIONS,))
