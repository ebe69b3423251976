"""ByteStream carriers: pyserial ports (serial and ``socket://`` URLs), plain sockets, and an
in-memory pipe pair for tests.

The pyserial wrapper covers the host side of ``serial://PATH?baud=N`` and
``socket://HOST:PORT`` (pyserial's URL handlers); ``SocketStream`` is the device side of a
TCP connection, which pyserial cannot accept, and ``FdStream``/``pty_stream`` the device
side of a pseudo-terminal that a host opens as a serial port.
"""
from __future__ import annotations

import errno
import os
import select
import socket
import threading
import time
import tty

import serial

from ..transport import LinkTimeout
from .bytestream import ByteStream, StreamClosed

BITS_PER_BYTE = 10
"""8N1 framing: start bit, 8 data bits, stop bit."""


class SerialStream(ByteStream):
    """A pyserial port (``serial.Serial`` or anything ``serial_for_url`` returns).

    The port is switched to non-blocking reads; waiting is done with ``select`` on the
    port's file descriptor where it has one. ``byte_time`` defaults to 10/baud for a real
    serial port and 0 for URL handlers (``socket://``, ``loop://``) whose baud rate means
    nothing. ``write_timeout`` bounds a write stuck on flow control (LinkTimeout).
    """

    def __init__(self, port: serial.SerialBase, byte_time: float | None = None,
                 write_timeout: float | None = 2.0) -> None:
        self.port = port
        port.timeout = 0
        port.write_timeout = write_timeout
        if byte_time is None:
            byte_time = BITS_PER_BYTE / port.baudrate if isinstance(port, serial.Serial) else 0.0
        self.byte_time = byte_time
        try:
            self._fd: int | None = port.fileno()
        except (AttributeError, NotImplementedError, serial.SerialException):
            self._fd = None

    def write(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except serial.SerialTimeoutException as e:
            raise LinkTimeout(f"serial write of {len(data)} bytes to {self.port.name} "
                              f"did not complete within {self.port.write_timeout} s") from e
        except (serial.SerialException, OSError) as e:
            raise StreamClosed(f"serial port {self.port.name}: {e}") from e

    def read(self, max_bytes: int, timeout: float) -> bytes:
        deadline = time.monotonic() + timeout
        while True:
            try:
                data = self.port.read(max_bytes)
            except (serial.SerialException, OSError) as e:
                raise StreamClosed(f"serial port {self.port.name}: {e}") from e
            left = deadline - time.monotonic()
            if data or left <= 0:
                return data
            if self._fd is None:
                time.sleep(min(left, 0.001))
            else:
                select.select([self._fd], [], [], left)

    def close(self) -> None:
        self.port.close()


def open_serial_stream(target: str, baudrate: int = 115200, **kwargs) -> SerialStream:
    """A SerialStream on a device path (``/dev/ttyUSB0``) or a pyserial URL (``socket://H:P``).

    ``kwargs`` go to SerialStream (``byte_time``, ``write_timeout``).
    """
    try:
        port = serial.serial_for_url(target, baudrate=baudrate, timeout=0)
    except (serial.SerialException, OSError, ValueError) as e:
        raise StreamClosed(f"cannot open {target!r}: {e}") from e
    return SerialStream(port, **kwargs)


class SocketStream(ByteStream):
    """A connected stream socket (the device server's side of ``socket://``).

    A write the peer does not drain within ``write_timeout`` seconds is LinkTimeout.
    """

    def __init__(self, sock: socket.socket, write_timeout: float = 2.0) -> None:
        self.sock = sock
        self.write_timeout = write_timeout
        sock.setblocking(False)
        if sock.family in (socket.AF_INET, socket.AF_INET6):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        deadline = time.monotonic() + self.write_timeout
        while view:
            try:
                view = view[self.sock.send(view):]
                continue
            except BlockingIOError:
                pass
            except OSError as e:
                raise StreamClosed(f"socket {self._peer()}: {e}") from e
            left = deadline - time.monotonic()
            if left <= 0:
                raise LinkTimeout(f"socket {self._peer()}: {len(view)} of {len(data)} bytes not taken "
                                  f"by the peer within {self.write_timeout} s")
            select.select([], [self.sock], [], left)

    def read(self, max_bytes: int, timeout: float) -> bytes:
        ready, _, _ = select.select([self.sock], [], [], max(timeout, 0.0))
        if not ready:
            return b""
        try:
            data = self.sock.recv(max_bytes)
        except BlockingIOError:
            return b""
        except OSError as e:
            raise StreamClosed(f"socket {self._peer()}: {e}") from e
        if not data:
            raise StreamClosed(f"socket {self._peer()}: closed by the peer")
        return data

    def _peer(self) -> str:
        try:
            return str(self.sock.getpeername())
        except OSError:
            return "(disconnected)"

    def close(self) -> None:
        self.sock.close()


class FdStream(ByteStream):
    """A non-blocking file descriptor (a pty master); closes ``also_close`` with it.

    EOF or EIO (every slave descriptor closed) is StreamClosed; a write the peer does not
    drain within ``write_timeout`` seconds is LinkTimeout.
    """

    def __init__(self, fd: int, also_close: tuple[int, ...] = (), write_timeout: float = 2.0) -> None:
        self.fd = fd
        self.also_close = also_close
        self.write_timeout = write_timeout
        os.set_blocking(fd, False)

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        deadline = time.monotonic() + self.write_timeout
        while view:
            try:
                view = view[os.write(self.fd, view):]
                continue
            except BlockingIOError:
                pass
            except OSError as e:
                raise StreamClosed(f"fd {self.fd}: {e}") from e
            left = deadline - time.monotonic()
            if left <= 0:
                raise LinkTimeout(f"fd {self.fd}: {len(view)} of {len(data)} bytes not taken by the "
                                  f"peer within {self.write_timeout} s")
            select.select([], [self.fd], [], left)

    def read(self, max_bytes: int, timeout: float) -> bytes:
        ready, _, _ = select.select([self.fd], [], [], max(timeout, 0.0))
        if not ready:
            return b""
        try:
            data = os.read(self.fd, max_bytes)
        except BlockingIOError:
            return b""
        except OSError as e:
            kind = "the peer closed it" if e.errno == errno.EIO else str(e)
            raise StreamClosed(f"fd {self.fd}: {kind}") from e
        if not data:
            raise StreamClosed(f"fd {self.fd}: end of file")
        return data

    def close(self) -> None:
        for fd in (self.fd, *self.also_close):
            try:
                os.close(fd)
            except OSError:
                pass  # already closed: closing is idempotent


def pty_stream() -> tuple[FdStream, str]:
    """A pseudo-terminal: (the device's stream on the master, the path a host opens).

    The slave is set raw (no echo, no line editing) and kept open by the stream, so a host
    closing the port is silence, as on a real serial line, not an error: the next host to
    open the path is served by the same LinkServer.
    """
    master, slave = os.openpty()
    tty.setraw(slave)
    return FdStream(master, also_close=(slave,)), os.ttyname(slave)


class _PipeState:
    """The shared buffers of a pipe pair: one per direction, one lock for both."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.buffers = (bytearray(), bytearray())
        self.closed = False


class PipeStream(ByteStream):
    """One end of an in-memory pipe pair (thread-safe; ``read`` honours its timeout)."""

    def __init__(self, state: _PipeState, side: int, byte_time: float = 0.0) -> None:
        self._state = state
        self._inbox = state.buffers[side]
        self._outbox = state.buffers[1 - side]
        self.byte_time = byte_time

    def write(self, data: bytes) -> None:
        with self._state.cond:
            if self._state.closed:
                raise StreamClosed("pipe closed")
            self._outbox += data
            self._state.cond.notify_all()

    def read(self, max_bytes: int, timeout: float) -> bytes:
        deadline = time.monotonic() + timeout
        with self._state.cond:
            while not self._inbox:
                if self._state.closed:
                    raise StreamClosed("pipe closed")
                left = deadline - time.monotonic()
                if left <= 0:
                    return b""
                self._state.cond.wait(left)
            data = bytes(self._inbox[:max_bytes])
            del self._inbox[:max_bytes]
            return data

    def close(self) -> None:
        with self._state.cond:
            self._state.closed = True
            self._state.cond.notify_all()


def pipe_pair(byte_time: float = 0.0) -> tuple[PipeStream, PipeStream]:
    """Two connected ends; closing either closes both (the peer reads what is left, then
    StreamClosed)."""
    state = _PipeState()
    return PipeStream(state, 0, byte_time), PipeStream(state, 1, byte_time)
