"""The host's ByteStream over pyserial: serial ports and pyserial URLs (``socket://``).

It covers the host side of ``serial://PATH?baud=N`` and ``socket://HOST:PORT`` (pyserial's
URL handlers). The device side of these links (an accepted socket, a pty) is in
``rcdevice_sim.serve.streams``; an in-memory pipe pair for tests is ``rchal.testing``.
"""
from __future__ import annotations

import select
import time

import serial

from ..wire.bytestream import ByteStream
from ..wire.errors import LinkTimeout, StreamClosed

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
            except (serial.SerialException, OSError, ValueError) as e:
                # ValueError: pyserial's socket:// selects on a descriptor another thread
                # closed meanwhile (-1), as the relay's other direction does on a pulled cable
                raise StreamClosed(f"serial port {self.port.name}: {e}") from e
            left = deadline - time.monotonic()
            if data or left <= 0:
                return data
            if self._fd is None:
                time.sleep(min(left, 0.001))
                continue
            try:
                select.select([self._fd], [], [], left)
            except (OSError, ValueError) as e:  # closed by another thread while we waited
                raise StreamClosed(f"serial port {self.port.name}: closed ({e})") from e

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
