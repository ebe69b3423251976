"""The host end of the link protocol (docs/link-protocol.md): one implementation for every
byte-stream transport.

``LinkClient`` (a ``Transport``) talks framed, checksummed, retransmitted requests over any
``ByteStream``: pyserial ports and ``socket://`` URLs (``SerialStream``), the pyusb stream of
``usb://``/``usbsim://``, or an in-memory pipe. The wire format both ends share is
``rchal.spec.link``; the device end (``LinkServer``) is ``rcdevice_sim.serve``.
"""
from ..spec.link import ByteStream, LinkInfo, PipeStream, StreamClosed, pipe_pair
from .faults import FaultyRelay
from .host import LinkClient, WaitResult
from .streams import SerialStream, open_serial_stream

__all__ = ["ByteStream", "FaultyRelay", "LinkClient", "LinkInfo", "PipeStream", "SerialStream",
           "StreamClosed", "WaitResult", "open_serial_stream", "pipe_pair"]
