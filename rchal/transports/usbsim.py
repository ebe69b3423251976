"""``usbsim://PATH``: a virtual USB device for pyusb whose cable is a unix socket.

``UsbSimBackend`` is a ``usb.backend.IBackend`` with one device on one bus. pyusb drives it
exactly as it drives libusb: ``usb.core.find(idVendor=..., backend=...)`` enumerates it and
reads its descriptors, ``set_configuration``, ``claim_interface``, endpoint ``write``/``read``
with millisecond timeouts (``USBTimeoutError`` when one passes), standard control requests
(GET_DESCRIPTOR of the device, configuration and strings, GET_STATUS, GET_CONFIGURATION).
Opening the device connects to the device server's unix socket at PATH
(``python -m rcdevice_sim serve --usbsim PATH``); bulk OUT on endpoint 0x01 sends bytes to
it, bulk IN on 0x81 returns what the server sent, as soon as any is there (each read ends
like a short packet). The server closing the socket is the device unplugged: transfers then
fail with errno ENODEV, as libusb reports LIBUSB_ERROR_NO_DEVICE.

The descriptors are made up here (no real board has them); docs/link-protocol.md lists them:

- device: USB 2.0, class 0 (per interface), EP0 64 bytes, VID 0x1209 PID 0x0001 (the
  pid.codes test VID:PID, never a product), bcdDevice 1.00, strings 1 "rcsdk", 2 "RayCore
  1000 device model (usbsim)", 3 the socket path; one configuration; high speed;
- configuration 1: one interface, bus-powered, 100 mA;
- interface 0, alternate 0: class 0xFF (vendor), two endpoints;
- endpoint 0x01 bulk OUT and 0x81 bulk IN, 512-byte packets (high-speed bulk).
"""
from __future__ import annotations

import errno
import os
import select
import socket
import stat
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import usb.backend
import usb.core
import usb.util

from ..link.connect import LINK_OPTIONS, open_link
from ..link.host import LinkClient
from ..options import UrlError
from ..registry import Scheme
from ..wire.errors import TransportError
from .usb import UsbStream, _usb_error

VENDOR_ID = 0x1209
PRODUCT_ID = 0x0001
EP_OUT, EP_IN = 0x01, 0x81
PACKET = 512
STRINGS = {1: "rcsdk", 2: "RayCore 1000 device model (usbsim)"}
LANGID_EN_US = 0x0409
GET_STATUS, GET_DESCRIPTOR, GET_CONFIGURATION, SET_CONFIGURATION = 0x00, 0x06, 0x08, 0x09
DT_DEVICE, DT_CONFIG, DT_STRING, DT_INTERFACE, DT_ENDPOINT = 1, 2, 3, 4, 5


@dataclass
class DeviceDescriptor:
    bLength: int = 18
    bDescriptorType: int = DT_DEVICE
    bcdUSB: int = 0x0200
    bDeviceClass: int = 0
    bDeviceSubClass: int = 0
    bDeviceProtocol: int = 0
    bMaxPacketSize0: int = 64
    idVendor: int = VENDOR_ID
    idProduct: int = PRODUCT_ID
    bcdDevice: int = 0x0100
    iManufacturer: int = 1
    iProduct: int = 2
    iSerialNumber: int = 3
    bNumConfigurations: int = 1
    address: int = 1
    bus: int = 1
    port_number: int = 1
    port_numbers: tuple = (1,)
    speed: int = usb.util.SPEED_HIGH

    def pack(self) -> bytes:
        return bytes([self.bLength, self.bDescriptorType]) + self.bcdUSB.to_bytes(2, "little") + bytes(
            [self.bDeviceClass, self.bDeviceSubClass, self.bDeviceProtocol, self.bMaxPacketSize0]) + b"".join(
            v.to_bytes(2, "little") for v in (self.idVendor, self.idProduct, self.bcdDevice)) + bytes(
            [self.iManufacturer, self.iProduct, self.iSerialNumber, self.bNumConfigurations])


@dataclass
class EndpointDescriptor:
    bEndpointAddress: int
    bLength: int = 7
    bDescriptorType: int = DT_ENDPOINT
    bmAttributes: int = usb.util.ENDPOINT_TYPE_BULK
    wMaxPacketSize: int = PACKET
    bInterval: int = 0
    bRefresh: int = 0
    bSynchAddress: int = 0
    extra_descriptors: list = field(default_factory=list)

    def pack(self) -> bytes:
        return bytes([self.bLength, self.bDescriptorType, self.bEndpointAddress, self.bmAttributes]) + \
            self.wMaxPacketSize.to_bytes(2, "little") + bytes([self.bInterval])


@dataclass
class InterfaceDescriptor:
    bLength: int = 9
    bDescriptorType: int = DT_INTERFACE
    bInterfaceNumber: int = 0
    bAlternateSetting: int = 0
    bNumEndpoints: int = 2
    bInterfaceClass: int = 0xFF
    bInterfaceSubClass: int = 0
    bInterfaceProtocol: int = 0
    iInterface: int = 0
    extra_descriptors: list = field(default_factory=list)

    def pack(self) -> bytes:
        return bytes([self.bLength, self.bDescriptorType, self.bInterfaceNumber, self.bAlternateSetting,
                      self.bNumEndpoints, self.bInterfaceClass, self.bInterfaceSubClass,
                      self.bInterfaceProtocol, self.iInterface])


ENDPOINTS = (EndpointDescriptor(EP_OUT), EndpointDescriptor(EP_IN))
INTERFACE = InterfaceDescriptor()


@dataclass
class ConfigDescriptor:
    bLength: int = 9
    bDescriptorType: int = DT_CONFIG
    wTotalLength: int = 9 + 9 + 7 * len(ENDPOINTS)
    bNumInterfaces: int = 1
    bConfigurationValue: int = 1
    iConfiguration: int = 0
    bmAttributes: int = 0x80  # bus-powered, no remote wakeup
    bMaxPower: int = 50       # 2 mA units: 100 mA
    extra_descriptors: list = field(default_factory=list)

    def pack(self) -> bytes:
        head = bytes([self.bLength, self.bDescriptorType]) + self.wTotalLength.to_bytes(2, "little") + bytes(
            [self.bNumInterfaces, self.bConfigurationValue, self.iConfiguration, self.bmAttributes,
             self.bMaxPower])
        return head + INTERFACE.pack() + b"".join(e.pack() for e in ENDPOINTS)


@dataclass
class SimDevice:
    """What ``enumerate_devices`` yields: the virtual device and where its cable plugs in."""

    path: str
    descriptor: DeviceDescriptor = field(default_factory=DeviceDescriptor)


class _Handle:
    """An opened virtual device: the connected socket and the chosen configuration."""

    def __init__(self, dev: SimDevice) -> None:
        self.dev = dev
        self.config = 0
        self.claimed: set[int] = set()
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self.sock.connect(dev.path)
        except OSError as e:
            self.sock.close()
            raise usb.core.USBError(f"usbsim: no device server on {dev.path}: {e.strerror or e}",
                                    None, errno.ENODEV) from e
        self.sock.setblocking(False)


def _gone(what: str, e: Exception | None = None) -> usb.core.USBError:
    detail = f": {e}" if e else ""
    return usb.core.USBError(f"usbsim: {what}: No such device (it may have been disconnected){detail}",
                             None, errno.ENODEV)


def _timeout_s(ms: int) -> float | None:
    """pyusb's millisecond timeout in seconds; 0 means forever, as in libusb."""
    return None if ms == 0 else ms / 1000


class UsbSimBackend(usb.backend.IBackend):
    """A pyusb backend with one virtual device whose bulk endpoints forward to ``path``.

    The device is listed only while a socket exists at ``path`` (a device server is running),
    so ``usb.core.find`` returns None, as for an unplugged board, when none does.
    """

    def __init__(self, path: str) -> None:
        super().__init__()
        self.path = path
        self.device = SimDevice(path)

    # enumeration and descriptors
    def enumerate_devices(self):
        try:
            present = stat.S_ISSOCK(os.stat(self.path).st_mode)
        except OSError:
            present = False
        return iter([self.device] if present else [])

    def get_parent(self, dev):
        return None

    def get_device_descriptor(self, dev):
        return dev.descriptor

    def get_configuration_descriptor(self, dev, config):
        if config != 0:
            raise IndexError(f"usbsim has 1 configuration; asked for index {config}")
        return ConfigDescriptor()

    def get_interface_descriptor(self, dev, intf, alt, config):
        if (intf, alt, config) != (0, 0, 0):
            raise IndexError(f"usbsim has interface 0 alternate 0 only; asked for {intf}/{alt}")
        return INTERFACE

    def get_endpoint_descriptor(self, dev, ep, intf, alt, config):
        if (intf, alt, config) != (0, 0, 0) or not 0 <= ep < len(ENDPOINTS):
            raise IndexError(f"usbsim interface 0 has endpoints 0..{len(ENDPOINTS) - 1}; asked for {ep}")
        return ENDPOINTS[ep]

    # the device handle
    def open_device(self, dev):
        return _Handle(dev)

    def close_device(self, dev_handle):
        dev_handle.sock.close()

    def set_configuration(self, dev_handle, config_value):
        if config_value not in (0, 1):
            raise usb.core.USBError(f"usbsim: no configuration {config_value}", None, errno.EPIPE)
        dev_handle.config = config_value

    def get_configuration(self, dev_handle):
        return dev_handle.config

    def set_interface_altsetting(self, dev_handle, intf, altsetting):
        if (intf, altsetting) != (0, 0):
            raise usb.core.USBError(f"usbsim: no interface {intf} alternate {altsetting}", None, errno.EPIPE)

    def claim_interface(self, dev_handle, intf):
        if intf != 0:
            raise usb.core.USBError(f"usbsim: no interface {intf}", None, errno.ENOENT)
        dev_handle.claimed.add(intf)

    def release_interface(self, dev_handle, intf):
        dev_handle.claimed.discard(intf)

    def is_kernel_driver_active(self, dev_handle, intf):
        return False

    def detach_kernel_driver(self, dev_handle, intf):
        pass

    def attach_kernel_driver(self, dev_handle, intf):
        pass

    def clear_halt(self, dev_handle, ep):
        pass

    def reset_device(self, dev_handle):
        """A bus reset: the cable is re-plugged (a new session on the server)."""
        dev_handle.sock.close()
        fresh = _Handle(dev_handle.dev)
        dev_handle.sock, dev_handle.config = fresh.sock, 0
        dev_handle.claimed.clear()

    # transfers
    def _check_ready(self, dev_handle, ep, expected: int) -> None:
        if dev_handle.config != 1:
            raise usb.core.USBError("usbsim: device not configured (call set_configuration)", None, errno.EPIPE)
        if ep != expected:
            raise usb.core.USBError(f"usbsim: no bulk endpoint {ep:#04x} in that direction", None, errno.EPIPE)

    def bulk_write(self, dev_handle, ep, intf, data, timeout):
        self._check_ready(dev_handle, ep, EP_OUT)
        view = memoryview(data).cast("B")
        limit = _timeout_s(timeout)
        deadline = None if limit is None else time.monotonic() + limit
        sent = 0
        while sent < len(view):
            try:
                sent += dev_handle.sock.send(view[sent:])
                continue
            except BlockingIOError:
                pass
            except OSError as e:
                raise _gone("bulk OUT", e) from e
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                if sent:
                    return sent  # partial transfer, as libusb reports it
                raise usb.core.USBTimeoutError("usbsim: bulk OUT timed out", None, errno.ETIMEDOUT)
            select.select([], [dev_handle.sock], [], left)
        return sent

    def bulk_read(self, dev_handle, ep, intf, buff, timeout):
        self._check_ready(dev_handle, ep, EP_IN)
        ready, _, _ = select.select([dev_handle.sock], [], [], _timeout_s(timeout))
        if not ready:
            raise usb.core.USBTimeoutError("usbsim: bulk IN timed out", None, errno.ETIMEDOUT)
        out = memoryview(buff).cast("B")
        try:
            n = dev_handle.sock.recv_into(out, len(out))
        except BlockingIOError:
            raise usb.core.USBTimeoutError("usbsim: bulk IN timed out", None, errno.ETIMEDOUT) from None
        except OSError as e:
            raise _gone("bulk IN", e) from e
        if n == 0:
            raise _gone("bulk IN (the device server closed the cable)")
        return n

    def ctrl_transfer(self, dev_handle, bmRequestType, bRequest, wValue, wIndex, data, timeout):
        """The standard device requests a host issues; anything else stalls (EPIPE)."""
        direction_in = bmRequestType & 0x80
        kind = bmRequestType & 0x60
        if kind == 0 and direction_in:
            if bRequest == GET_DESCRIPTOR:
                answer = self._descriptor(wValue >> 8, wValue & 0xFF, wIndex)
            elif bRequest == GET_STATUS:
                answer = bytes(2)
            elif bRequest == GET_CONFIGURATION:
                answer = bytes([dev_handle.config])
            else:
                answer = None
            if answer is not None:
                n = min(len(answer), len(data) * data.itemsize)
                memoryview(data).cast("B")[:n] = answer[:n]
                return n
        elif kind == 0 and bRequest == SET_CONFIGURATION:
            self.set_configuration(dev_handle, wValue)
            return 0
        raise usb.core.USBError(f"usbsim: control request {bmRequestType:#04x}/{bRequest:#04x} not supported "
                                f"(stall)", None, errno.EPIPE)

    def _descriptor(self, kind: int, index: int, langid: int) -> bytes | None:
        if kind == DT_DEVICE:
            return self.device.descriptor.pack()
        if kind == DT_CONFIG and index == 0:
            return ConfigDescriptor().pack()
        if kind == DT_STRING:
            if index == 0:
                return bytes([4, DT_STRING]) + LANGID_EN_US.to_bytes(2, "little")
            text = STRINGS.get(index, self.path if index == 3 else None)
            if text is not None:
                raw = text.encode("utf-16-le")[:252]
                return bytes([2 + len(raw), DT_STRING]) + raw
        return None


def open_usbsim_stream(path: str, what: str = "") -> UsbStream:
    """A ``UsbStream`` on the virtual device whose server listens at ``path``, found by pyusb."""
    what = what or f"usbsim://{path}"
    backend = UsbSimBackend(path)
    dev = usb.core.find(idVendor=VENDOR_ID, idProduct=PRODUCT_ID, backend=backend)
    if dev is None:
        raise TransportError(f"{what}: no virtual USB device: nothing listens at {path} (start one with "
                             f"python -m rcdevice_sim serve --usbsim {path})")
    try:
        return UsbStream(dev, what)
    except usb.core.USBError as e:
        raise _usb_error(e, what) from e


def open_usbsim(url: str, rest: str, options: Mapping[str, Any]) -> LinkClient:
    """A LinkClient on the virtual USB device whose cable is the device server's socket ``rest``."""
    if not rest:
        raise UrlError("expected usbsim://PATH (the device server's socket)")
    return open_link(open_usbsim_stream(rest, what=url), url, options)


SCHEME = Scheme("usbsim", "usbsim://PATH",
                "the device model behind a virtual USB device: pyusb's real code path "
                "(`python -m rcdevice_sim serve --usbsim /tmp/rc.sock` prints the URL)",
                open_usbsim, shared=(LINK_OPTIONS,))
