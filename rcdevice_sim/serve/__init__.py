"""The device end of the link protocol: ``LinkServer`` and the device's byte streams.

It speaks the wire format of ``rchal.wire`` (with ``rchal.spec`` the only parts of rchal the
device may import) and serves any ``DeviceModel``; ``python -m rcdevice_sim serve`` puts the device
model on a pty, a TCP port or the unix socket of a virtual USB device; on a listener the
``Gate`` runs every connection's handshake (and the token's) before a LinkServer serves it.
"""
from .gate import Gate
from .server import EndReason, LinkServer
from .streams import FdStream, SocketStream, pty_stream

__all__ = ["EndReason", "FdStream", "Gate", "LinkServer", "SocketStream", "pty_stream"]
