"""``serial://PATH[?baud=N]``: the link protocol on a serial port or pty, through pyserial.

The baud rate is the line's: it sets the stream's byte time (10/baud), which caps the frame
payload to the link's wire budget and stretches the reply deadline (docs/link-protocol.md 4).
"""
from __future__ import annotations

from typing import Any, Mapping

from ..link.connect import LINK_OPTIONS, open_link
from ..link.host import LinkClient
from ..link.streams import open_serial_stream
from ..options import Option, UrlError
from ..registry import Scheme
from ..wire.errors import StreamClosed

DEFAULT_BAUD = 115_200
"""pyserial's default; a pty or a fast USB-UART wants ?baud=3000000 (larger frames)."""

BAUD = Option("baud", int, "line rate in bit/s; sets the byte time that caps the frame size", "N",
              DEFAULT_BAUD, exclusive_minimum=0)


def open_serial(url: str, rest: str, options: Mapping[str, Any]) -> LinkClient:
    """A LinkClient on the serial port (or a device server's pty) at ``rest``."""
    if not rest:
        raise UrlError("expected serial://PATH (serial:///dev/ttyUSB0)")
    try:
        stream = open_serial_stream(rest, baudrate=options.get(BAUD.name, DEFAULT_BAUD))
    except StreamClosed as e:
        raise StreamClosed(f"{url}: cannot open serial port {rest}: {e.__cause__ or e}") from e
    return open_link(stream, url, options)


SCHEME = Scheme("serial", "serial://PATH",
                "a board on a serial line (pyserial), e.g. `serial:///dev/ttyUSB0?baud=3000000`; "
                "`python -m rcdevice_sim serve --pty` prints one for the device model",
                open_serial, options=(BAUD,), shared=(LINK_OPTIONS,))
