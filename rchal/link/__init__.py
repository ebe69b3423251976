"""The link protocol (docs/link-protocol.md): one implementation for every byte-stream transport.

``LinkClient`` (host, a ``Transport``) and ``LinkServer`` (device) talk framed, checksummed,
retransmitted requests over any ``ByteStream``: pyserial ports and ``socket://`` URLs,
accepted sockets, a pty, or an in-memory pipe pair.
"""
from .bytestream import ByteStream, StreamClosed
from .host import LinkClient, WaitResult
from .protocol import LinkInfo
from .server import EndReason, LinkServer
from .streams import FdStream, PipeStream, SerialStream, SocketStream, open_serial_stream, pipe_pair, pty_stream

__all__ = ["ByteStream", "EndReason", "FdStream", "LinkClient", "LinkInfo", "LinkServer", "PipeStream",
           "SerialStream", "SocketStream", "StreamClosed", "WaitResult", "open_serial_stream", "pipe_pair",
           "pty_stream"]
