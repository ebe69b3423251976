"""Device selection by URL (DESIGN.md section 2): ``open_transport("inproc://")``."""
from __future__ import annotations

import os
from urllib.parse import parse_qsl, urlsplit

from .transport import Transport

DEFAULT_URL = "inproc://"
ACCEPTED_FORMS = ("inproc://[?precision=f24|f64|f24x|f32]",)


def device_url(url: str | None = None) -> str:
    """The URL to use: the argument, else ``RC_DEVICE``, else ``inproc://``."""
    return url or os.environ.get("RC_DEVICE") or DEFAULT_URL


def split_url(url: str) -> tuple[str, str, dict[str, str]]:
    """(scheme, the part after ``//`` up to ``?``, query options)."""
    if "://" not in url:
        raise ValueError(f"device URL {url!r} has no scheme; accepted forms: {', '.join(ACCEPTED_FORMS)}")
    parts = urlsplit(url)
    return parts.scheme, parts.netloc + parts.path, dict(parse_qsl(parts.query, strict_parsing=False))


def open_transport(url: str | None = None) -> Transport:
    """Open the transport a URL names; unknown schemes name the accepted forms."""
    url = device_url(url)
    scheme, rest, options = split_url(url)
    if scheme == "inproc":
        from .transports.inproc import InprocTransport
        if rest:
            raise ValueError(f"device URL {url!r}: inproc:// takes no path; accepted forms: "
                             f"{', '.join(ACCEPTED_FORMS)}")
        return InprocTransport(**options)
    raise ValueError(f"unknown device URL scheme {scheme!r} in {url!r}; accepted forms: "
                     f"{', '.join(ACCEPTED_FORMS)}")
