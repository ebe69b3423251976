"""The link client's URL options, declared once for every link scheme, and the step every
link scheme ends with: a ``LinkClient`` on the stream it opened.

The options are ``LinkClient``'s keyword arguments; their defaults are the constants the
client itself uses, so the README's table shows what a URL without them gets.
"""
from __future__ import annotations

import re
from typing import Any, Mapping

from ..options import Option, OptionSet
from ..transport import DEFAULT_TIMEOUT
from ..wire.bytestream import ByteStream
from ..wire.codec import MIN_PAYLOAD, PAYLOAD_LIMIT
from ..wire.errors import TransportError
from ..wire.protocol import HOST_MAX_PAYLOAD, REPLY_TIMEOUT, RETRIES
from .host import LinkClient

LINK_OPTIONS = OptionSet("link URLs", (
    Option("timeout", float, "seconds one request may take, keepalives included", "S", DEFAULT_TIMEOUT,
           exclusive_minimum=0),
    Option("reply_timeout", float, "seconds one transmission waits for an answer or a keepalive", "S",
           REPLY_TIMEOUT, exclusive_minimum=0),
    Option("retries", int, "retransmissions of a request before LinkTimeout", "N", RETRIES, minimum=0),
    Option("max_payload", int, "largest frame payload (bytes) the host accepts; the link uses the smaller "
           "of the host's and the device's", "N", HOST_MAX_PAYLOAD, minimum=MIN_PAYLOAD, maximum=PAYLOAD_LIMIT),
))


def open_link(stream: ByteStream, url: str, options: Mapping[str, Any], token: str | None = None) -> LinkClient:
    """A LinkClient on ``stream`` with the link options found in ``options`` (others are the
    scheme's) and the scheme's ``token``; on failure the stream is closed and the error names
    ``url`` (without the token)."""
    kwargs = {o.name: options[o.name] for o in LINK_OPTIONS.options if o.name in options}
    url = _without_token(url)
    try:
        if token is not None:
            kwargs["token"] = token
        return LinkClient(stream, url=url, **kwargs)
    except TransportError as e:
        stream.close()
        raise type(e)(f"{url}: {e}") from e


def _without_token(url: str) -> str:
    """``url`` with the value of a ``token`` option hidden, for messages and logs."""
    return re.sub(r"([?&]token=)[^&]*", r"\1***", url)
