"""rchal: the register map and memory formats (``rchal.spec``), the link's wire contract
(``rchal.wire``), the HAL and the transports, one module per URL scheme (``rchal.transports``,
found through ``rchal.registry``)."""
from .hal import DeviceTimeout, Hal
from .options import UrlError
from .transport import LinkTimeout, Transport, TransportError
from .url import open_transport


def open_hal(url: str | None = None, capture: str | None = None) -> Hal:
    """A HAL on the device the URL (or ``RC_DEVICE``, or ``inproc://``) names; ``capture``
    (or ``RC_CAPTURE``) records its command stream into that file."""
    return Hal(open_transport(url), capture=capture)


__all__ = ["DeviceTimeout", "Hal", "LinkTimeout", "Transport", "TransportError", "UrlError",
           "open_hal", "open_transport"]
