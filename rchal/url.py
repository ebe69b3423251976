"""Device selection by URL (DESIGN.md section 2): ``open_transport("inproc://")``.

| URL | transport |
|---|---|
| ``inproc://[?precision=P&memory_mib=N]`` | the device model in this process |
| ``serial://PATH[?baud=N]`` | the link protocol on a serial port or pty (pyserial) |
| ``socket://HOST:PORT`` | the link protocol on TCP (pyserial's socket:// handler) |
| ``usb://VID:PID`` | the link protocol on a USB board's bulk endpoints (pyusb, libusb-1.0), hex ids |
| ``usbsim://PATH`` | the same pyusb code on a virtual USB device wired to a device server's socket |

Every link URL also takes the LinkClient's options: ``timeout=S`` (seconds one request may
take, keepalives included), ``reply_timeout=S`` (per transmission), ``retries=N`` and
``max_payload=N``. Every URL takes ``precision=f24|f64|f24x|f32`` (DESIGN 6): it is kept on
the transport as ``transport.precision`` (None when absent) and the driver writes it to the
device's SIMX.variant, so it travels over any link; inproc:// also builds its device with
it. A malformed URL, an unknown scheme or an unknown option is a ValueError
that names the accepted forms.
"""
from __future__ import annotations

import os
from urllib.parse import parse_qsl, urlsplit

from .spec.registers import VARIANTS
from .transport import Transport

DEFAULT_URL = "inproc://"
ACCEPTED_FORMS = (
    "inproc://[?precision=f24|f64|f24x|f32&memory_mib=N]",
    "serial://PATH[?baud=N]",
    "socket://HOST:PORT",
    "usb://VID:PID (hex, e.g. usb://1209:0001)",
    "usbsim://PATH",
)
LINK_OPTIONS = {"timeout": float, "reply_timeout": float, "retries": int, "max_payload": int}
"""Query options every link URL accepts, passed to LinkClient."""
SCHEME_OPTIONS = {"serial": {"baud": int}, "socket": {}, "usb": {}, "usbsim": {}}


def _forms() -> str:
    return "accepted forms: " + ", ".join(ACCEPTED_FORMS) + \
        "; link URLs also take ?timeout=S&reply_timeout=S&retries=N&max_payload=N" \
        "; every URL takes ?precision=f24|f64|f24x|f32"


def device_url(url: str | None = None) -> str:
    """The URL to use: the argument, else ``RC_DEVICE``, else ``inproc://``."""
    return url or os.environ.get("RC_DEVICE") or DEFAULT_URL


def split_url(url: str) -> tuple[str, str, dict[str, str]]:
    """(scheme, the part after ``//`` up to ``?``, query options)."""
    if "://" not in url:
        raise ValueError(f"device URL {url!r} has no scheme; {_forms()}")
    parts = urlsplit(url)
    try:
        query = dict(parse_qsl(parts.query, keep_blank_values=True, strict_parsing=bool(parts.query)))
    except ValueError:
        raise ValueError(f"device URL {url!r}: malformed query {parts.query!r}; {_forms()}") from None
    return parts.scheme, parts.netloc + parts.path, query


def _link_options(url: str, scheme: str, options: dict[str, str]) -> dict:
    """The query converted to keyword arguments; ValueError for unknown or malformed ones."""
    known = {**LINK_OPTIONS, **SCHEME_OPTIONS[scheme]}
    out = {}
    for key, text in options.items():
        if key not in known:
            raise ValueError(f"device URL {url!r}: unknown option {key!r} for {scheme}://; accepted "
                             f"options: {', '.join(known)}; {_forms()}")
        try:
            value = known[key](text)
        except ValueError:
            raise ValueError(f"device URL {url!r}: option {key}={text!r} is not a "
                             f"{'number' if known[key] is float else 'whole number'}; {_forms()}") from None
        if value <= 0 and key != "retries" or value < 0:
            raise ValueError(f"device URL {url!r}: option {key}={text!r} must be positive; {_forms()}")
        out[key] = value
    return out


def _host_port(url: str, rest: str) -> str:
    parts = urlsplit("//" + rest)
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None or parts.path:
        raise ValueError(f"device URL {url!r}: expected socket://HOST:PORT; {_forms()}")
    return rest


def _vid_pid(url: str, rest: str) -> tuple[int, int]:
    vid, sep, pid = rest.partition(":")
    try:
        ids = int(vid, 16), int(pid, 16)
    except ValueError:
        ids = None
    if not sep or ids is None or not all(0 <= i <= 0xFFFF for i in ids):
        raise ValueError(f"device URL {url!r}: expected usb://VID:PID with 16-bit hex ids; {_forms()}")
    return ids


def open_transport(url: str | None = None) -> Transport:
    """Open the transport a URL names; unknown schemes name the accepted forms."""
    url = device_url(url)
    scheme, rest, options = split_url(url)
    precision = options.get("precision") if scheme == "inproc" else options.pop("precision", None)
    if precision is not None and precision not in VARIANTS:
        raise ValueError(f"device URL {url!r}: precision={precision!r}, expected one of "
                         f"{', '.join(VARIANTS)}; {_forms()}")
    transport = _open(url, scheme, rest, options)
    transport.precision = precision
    return transport


def _open(url: str, scheme: str, rest: str, options: dict[str, str]) -> Transport:
    if scheme == "inproc":
        from .transports.inproc import InprocTransport
        if rest:
            raise ValueError(f"device URL {url!r}: inproc:// takes no path; {_forms()}")
        return InprocTransport(**options)
    if scheme not in SCHEME_OPTIONS:
        raise ValueError(f"unknown device URL scheme {scheme!r} in {url!r}; {_forms()}")
    kwargs = _link_options(url, scheme, options)
    from .transports import links
    if scheme == "serial":
        if not rest:
            raise ValueError(f"device URL {url!r}: expected serial://PATH (serial:///dev/ttyUSB0); {_forms()}")
        return links.open_serial(rest, url, **kwargs)
    if scheme == "socket":
        return links.open_socket(_host_port(url, rest), url, **kwargs)
    if scheme == "usb":
        vid, pid = _vid_pid(url, rest)
        return links.open_usb(vid, pid, url, **kwargs)
    if not rest:
        raise ValueError(f"device URL {url!r}: expected usbsim://PATH (the device server's socket); {_forms()}")
    return links.open_usbsim(rest, url, **kwargs)
