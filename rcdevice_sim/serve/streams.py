"""The device's ByteStreams: an accepted stream socket (TCP for ``socket://``, a unix socket
for ``usbsim://``) and a pseudo-terminal master (``serial://`` on a pty).

``SocketStream`` is the device side of a TCP or unix-socket connection, which pyserial
cannot accept; ``FdStream``/``pty_stream`` the device side of a pseudo-terminal that a host
opens as a serial port. ``listen_tcp``/``listen_unix`` make the listening sockets and
``is_loopback`` tells whether an address keeps the device on this machine.
"""
from __future__ import annotations

import errno
import ipaddress
import os
import select
import socket
import stat
import time
import tty

from rchal.wire.bytestream import ByteStream
from rchal.wire.errors import LinkTimeout, StreamClosed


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


LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
BACKLOG = socket.SOMAXCONN
"""Connections the kernel queues for a listener (capped by net.core.somaxconn): a flood of
connects waits there for the accept loop instead of being dropped into SYN retransmits."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is this machine only (127/8, ::1, localhost)."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def listen_tcp(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (port 0: the system picks one)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    return socket.create_server((host, port), family=family, backlog=BACKLOG)


def listen_unix(path: str) -> socket.socket:
    """A listening unix stream socket at ``path`` (the virtual USB device's cable).

    A socket file left by a server that died is replaced; anything else at ``path``, or a
    live server on it, is an error (OSError naming it).
    """
    if os.path.exists(path):
        if not stat.S_ISSOCK(os.stat(path).st_mode):
            raise OSError(errno.EEXIST, f"{path} exists and is not a socket")
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            probe.connect(path)
        except OSError:
            os.unlink(path)  # stale: nobody listens
        else:
            raise OSError(errno.EADDRINUSE, f"a server already listens on {path}")
        finally:
            probe.close()
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.bind(path)
        sock.listen(BACKLOG)
    except OSError:
        sock.close()
        raise
    return sock
