"""The link protocol's wire contract, declared once for both ends (docs/link-protocol.md).

Frames and the streaming decoder (``codec``), the numbers, INFO/WAIT_IRQ payloads and the
calls a device answers (``protocol``), the byte pipe both ends run on (``bytestream``), the
errors either end raises (``errors``) and an in-memory pipe pair for tests (``pipe``). The
host end is ``rchal.link`` (LinkClient); the device end is ``rcdevice_sim.serve``
(LinkServer), which may import ``rchal.spec`` and nothing else of ours.
"""
from .bytestream import ByteStream
from .errors import LinkTimeout, StreamClosed, TransportError
from .pipe import PipeStream, pipe_pair
from .protocol import DeviceModel, LinkInfo

__all__ = ["ByteStream", "DeviceModel", "LinkInfo", "LinkTimeout", "PipeStream", "StreamClosed",
           "TransportError", "pipe_pair"]
