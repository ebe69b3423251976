"""The errors of a link, raised by both ends: part of the wire contract, so declared here.

``rchal.transport`` re-exports ``TransportError`` and ``LinkTimeout`` for the host side.
"""
from __future__ import annotations


class TransportError(RuntimeError):
    """A transport could not carry out a request (the link, not the device, failed)."""


class LinkTimeout(TransportError):
    """No answer within the timeout: the device or the link stalled."""


class StreamClosed(TransportError):
    """The other end of a byte stream is gone (EOF, closed pipe, unplugged port)."""
