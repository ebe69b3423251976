"""The byte-stream transports: a ``LinkClient`` over a serial port, TCP, USB or the virtual USB
device, each opened from the parts of its URL (``rchal.url`` parses them).

Every opener names the URL in its errors and says what to check; the LinkClient's options
(``timeout``, ``reply_timeout``, ``retries``, ``max_payload``) come from the URL's query.
"""
from __future__ import annotations

from ..link.host import LinkClient
from ..link.streams import open_serial_stream
from ..spec.link.bytestream import ByteStream
from ..spec.link.errors import StreamClosed, TransportError

DEFAULT_BAUD = 115_200
"""pyserial's default; a pty or a fast USB-UART wants ?baud=3000000 (larger frames)."""


def _client(stream: ByteStream, url: str, **link_options) -> LinkClient:
    try:
        return LinkClient(stream, url=url, **link_options)
    except TransportError as e:
        stream.close()
        raise type(e)(f"{url}: {e}") from e


def open_serial(path: str, url: str, baud: int = DEFAULT_BAUD, **link_options) -> LinkClient:
    """``serial://PATH?baud=N``: a serial port (or a pty a device server made) via pyserial."""
    try:
        stream = open_serial_stream(path, baudrate=baud)
    except StreamClosed as e:
        raise StreamClosed(f"{url}: cannot open serial port {path}: {e.__cause__ or e}") from e
    return _client(stream, url, **link_options)


def open_socket(host_port: str, url: str, **link_options) -> LinkClient:
    """``socket://HOST:PORT``: TCP through pyserial's socket:// handler."""
    try:
        stream = open_serial_stream(f"socket://{host_port}")
    except StreamClosed as e:
        raise StreamClosed(f"{url}: no device server reachable at {host_port} ({e.__cause__ or e}); "
                           f"start one with python -m rcdevice_sim serve --tcp {host_port}") from e
    return _client(stream, url, **link_options)


def open_usb(vid: int, pid: int, url: str, **link_options) -> LinkClient:
    """``usb://VID:PID``: a board's bulk endpoints via pyusb on libusb-1.0."""
    from .usb import open_usb_stream
    return _client(open_usb_stream(vid, pid, what=url), url, **link_options)


def open_usbsim(path: str, url: str, **link_options) -> LinkClient:
    """``usbsim://PATH``: pyusb on the virtual USB device whose cable is the socket at PATH."""
    from .usbsim import open_usbsim_stream
    return _client(open_usbsim_stream(path, what=url), url, **link_options)
