"""rchal: the register map and memory formats (``rchal.spec``), the link's wire contract
(``rchal.wire``), the HAL and the transports, one module per URL scheme (``rchal.transports``,
found through ``rchal.registry``)."""
from collections.abc import Sequence

from .hal import DeviceTimeout, Hal
from .options import UrlError
from .transport import LinkTimeout, Transport, TransportError
from .url import open_transport, open_transports


def open_hal(url: str | None = None, capture: str | None = None) -> Hal:
    """A HAL on the device the URL (or ``RC_DEVICE``, or ``inproc://``) names; ``capture``
    (or ``RC_CAPTURE``) records its command stream into that file."""
    return Hal(open_transport(url), capture=capture)


def open_hals(urls: str | Sequence[str] | None = None, capture: str | None = None) -> list[Hal]:
    """A HAL on every device of a list (``rchal.url.open_transports``: a list of URLs, or a
    string of them separated by commas, or ``RC_DEVICE``); the driver spreads a frame over
    several (HARDWARE.md 8). One device: ``[open_hal(url, capture)]``. A command stream
    records one device: ``capture`` with several is a ValueError (``RC_CAPTURE`` gives each
    board its own file, ``NAME.1.rcs`` ...; ``?capture=PATH`` on a URL records that board)."""
    transports = open_transports(urls)
    if len(transports) > 1 and capture:
        for t in transports:
            t.close()
        raise ValueError(f"capture {str(capture)!r}: a command stream records one device, and the list "
                         f"opened {len(transports)}; put ?capture=PATH on one board's URL, or set "
                         f"RC_CAPTURE (a file per board)")
    return [Hal(t, capture=capture) for t in transports]


__all__ = ["DeviceTimeout", "Hal", "LinkTimeout", "Transport", "TransportError", "UrlError",
           "open_hal", "open_hals", "open_transport", "open_transports"]
