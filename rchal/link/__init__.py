"""The host end of the link protocol (docs/link-protocol.md): one implementation for every
byte-stream transport.

``LinkClient`` (a ``Transport``) talks framed, checksummed, retransmitted requests over any
``ByteStream``: pyserial ports and ``socket://`` URLs (``SerialStream``), the pyusb stream of
``usb://``/``usbsim://``, or an in-memory pipe (``rchal.testing``). ``LINK_OPTIONS`` are its
URL options and ``open_link`` puts it on a stream a scheme opened. The wire format both ends
share is ``rchal.wire``; the device end (``LinkServer``) is ``rcdevice_sim.serve``.
"""
from .connect import LINK_OPTIONS, open_link
from .host import LinkClient, WaitResult
from .streams import SerialStream, open_serial_stream

__all__ = ["LINK_OPTIONS", "LinkClient", "SerialStream", "WaitResult", "open_link", "open_serial_stream"]
