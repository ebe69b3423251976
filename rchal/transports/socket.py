"""``socket://HOST:PORT[?token=SECRET]``: the link protocol on TCP, through pyserial's
socket:// handler; ``token`` is the shared secret of a server that requires one (proved in the
handshake, never sent)."""
from __future__ import annotations

from typing import Any, Mapping

from ..link.connect import LINK_OPTIONS, open_link
from ..link.host import LinkClient
from ..link.streams import open_serial_stream
from ..options import Option, host_port
from ..registry import Scheme
from ..wire.errors import StreamClosed


TOKEN = (
    Option("token", str, "the shared secret of a server that requires one (`serve --allow-remote` prints "
           "it in the URL); proved by an HMAC challenge, never sent", "SECRET")
)


def open_socket(url: str, rest: str, options: Mapping[str, Any]) -> LinkClient:
    """A LinkClient on a TCP connection to the device server at ``rest``."""
    address = host_port(rest, "socket://HOST:PORT")
    try:
        stream = open_serial_stream(f"socket://{address}")
    except StreamClosed as e:
        raise StreamClosed(f"{url}: no device server reachable at {address} ({e.__cause__ or e}); "
                           f"start one with python -m rcdevice_sim serve --tcp {address}") from e
    return open_link(stream, url, options, token=options.get("token"))


SCHEME = Scheme("socket", "socket://HOST:PORT",
                "a device server over TCP (`python -m rcdevice_sim serve --tcp 127.0.0.1:0` prints the URL)",
                open_socket, (TOKEN,), shared=(LINK_OPTIONS,))
