"""The link protocol's wire contract, declared once for both ends (docs/link-protocol.md).

Frames and the streaming decoder (``codec``), the numbers, INFO/WAIT_IRQ payloads and the
calls a device answers (``protocol``), the byte pipe both ends run on (``bytestream``) and
the errors either end raises (``errors``). It is not part of the register map, and it imports
nothing of ours outside itself, so the device end can share it: the host end is
``rchal.link`` (LinkClient), the device end ``rcdevice_sim.serve`` (LinkServer), which may
import ``rchal.spec`` and ``rchal.wire`` and nothing else of rchal.
"""
from .bytestream import ByteStream
from .errors import LinkTimeout, StreamClosed, TransportError
from .protocol import DeviceModel, LinkInfo

__all__ = ["ByteStream", "DeviceModel", "LinkInfo", "LinkTimeout", "StreamClosed", "TransportError"]
