"""rchal: the register map and memory formats (``rchal.spec``), the HAL and the transports."""
from .hal import DeviceTimeout, Hal
from .transport import LinkTimeout, Transport, TransportError
from .url import open_transport


def open_hal(url: str | None = None) -> Hal:
    """A HAL on the device the URL (or ``RC_DEVICE``, or ``inproc://``) names."""
    return Hal(open_transport(url))


__all__ = ["DeviceTimeout", "Hal", "LinkTimeout", "Transport", "TransportError",
           "open_hal", "open_transport"]
