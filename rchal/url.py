"""Device selection by URL (DESIGN.md section 2): ``open_transport("inproc://")`` for one
device, ``open_transports("inproc://,socket://127.0.0.1:5555")`` for several boards.

A URL is ``scheme://rest?name=value&...``. The scheme names a registered ``Scheme``
(``rchal.registry``; README.md lists them, generated from the registry), which parses
``rest`` and opens the transport. Every option in the query must be declared by the scheme,
by an option set it shares (the link client's), by every URL (``precision``, ``compat``) or by a
registered wrapper; it is converted and range-checked before anything is opened. A
malformed URL, an unknown scheme, an unknown option or a bad value is a ``UrlError`` (a
ValueError) that names the offender and ends with the accepted forms.

Several boards (HARDWARE.md 8, the driver's split of the screen) are a list of URLs: a
Python list, or one string of URLs separated by commas (what ``RC_DEVICE`` may hold; a
comma splits only where the next URL's ``scheme://`` follows, so a comma inside a path or a
query value stays). Each URL opens one transport, except a URL whose scheme declares
``opens_many`` (a pool of devices, ``dask://``): its opener returns a list of transports,
each of which gets the URL's wrappers and precision.
"""
from __future__ import annotations

import os
import re
from collections.abc import Sequence
from typing import cast
from urllib.parse import parse_qsl, urlsplit

from .options import UrlError
from .registry import COMPAT, PRECISION, Registry, Scheme, default_registry
from .transport import Transport

DEFAULT_URL = "inproc://"
_LIST_SEPARATOR = re.compile(r",(?=\s*[A-Za-z][A-Za-z0-9+.-]*://)")
"""A comma that begins another URL of a list (a comma inside a path or a value does not)."""


def device_url(url: str | None = None) -> str:
    """The URL to use: the argument, else ``RC_DEVICE``, else ``inproc://``."""
    return url or os.environ.get("RC_DEVICE") or DEFAULT_URL


def split_url(url: str, registry: Registry | None = None) -> tuple[str, str, dict[str, str]]:
    """(scheme, the part after ``//`` up to ``?``, query options as text)."""
    registry = registry or default_registry()
    if "://" not in url:
        raise UrlError(f"device URL {url!r} has no scheme; {registry.forms_text()}")
    parts = urlsplit(url)
    try:
        query = dict(parse_qsl(parts.query, keep_blank_values=True, strict_parsing=bool(parts.query)))
    except ValueError:
        raise UrlError(f"device URL {url!r}: malformed query {parts.query!r}; {registry.forms_text()}") from None
    return parts.scheme, parts.netloc + parts.path, query


def device_urls(urls: str | Sequence[str] | None = None) -> list[str]:
    """The URLs of a device list: a Python list as it is, a string split at the commas that
    begin another ``scheme://``; None: ``RC_DEVICE``, else ``inproc://`` (``device_url``)."""
    if urls is None or isinstance(urls, str):
        found = [u.strip() for u in _LIST_SEPARATOR.split(device_url(urls))]
    else:
        found = [str(u) for u in urls]
        if not found:
            raise UrlError("an empty list of device URLs: expected at least one")
    if not all(found):
        raise UrlError(f"device list {urls!r} holds an empty URL (two commas, or one at an end)")
    return found


def open_transport(url: str | None = None, registry: Registry | None = None) -> Transport:
    """Open the transport a URL names (``registry``: the installed schemes by default).

    One device: a list of URLs, or a scheme that opens several (``opens_many``), is a
    UrlError that points to ``open_transports``."""
    registry = registry or default_registry()
    url = device_url(url)
    if len(device_urls(url)) > 1:
        raise UrlError(f"device URL {url!r} names {len(device_urls(url))} devices; open_transports "
                       f"opens a list (the driver spreads a frame over them)")
    scheme, rest, values, wrappers = _parse(url, registry)
    if scheme.opens_many:
        raise UrlError(f"device URL {url!r}: {scheme.name}:// opens several devices; open them with "
                       f"open_transports")
    return _opened(scheme, url, rest, values, wrappers, registry)[0]


def open_transports(urls: str | Sequence[str] | None = None,
                    registry: Registry | None = None) -> list[Transport]:
    """Open every device of a list (``device_urls``): one transport per URL, several for a
    scheme that declares ``opens_many``; in the order of the list. Every URL is checked before
    any is opened; when one fails to open, those opened are closed and its error raised."""
    registry = registry or default_registry()
    parsed = [(url, *_parse(url, registry)) for url in device_urls(urls)]
    out: list[Transport] = []
    try:
        for url, scheme, rest, values, wrappers in parsed:
            out += _opened(scheme, url, rest, values, wrappers, registry)
    except BaseException:
        for t in out:
            t.close()
        raise
    return out


def _parse(url: str, registry: Registry) -> tuple[Scheme, str, dict, list]:
    """(scheme, rest, the scheme's option values, the wrappers with their values) of one URL,
    every option checked against the declarations."""
    name, rest, query = split_url(url, registry)
    if name not in registry.names:
        raise UrlError(f"unknown device URL scheme {name!r} in {url!r}; {registry.forms_text()}")
    scheme = registry.scheme(name)
    accepted = registry.options_of(scheme)
    values = {}
    for key, text in query.items():
        if key not in accepted:
            raise UrlError(f"device URL {url!r}: unknown option {key!r} for {name}://; accepted options: "
                           f"{', '.join(accepted)}; {registry.forms_text()}")
        try:
            values[key] = accepted[key].parse(text)
        except UrlError as e:
            raise UrlError(f"device URL {url!r}: {e}; {registry.forms_text()}") from None
    wrappers = [(w, values.pop(w.option.name)) for w in registry.wrappers() if w.option.name in values]
    return scheme, rest, values, wrappers


def _opened(scheme: Scheme, url: str, rest: str, values: dict, wrappers: list,
            registry: Registry) -> list[Transport]:
    """Open one URL: its transport (a list for ``opens_many``), each wrapped and given the
    URL's precision and compat."""
    compat = values.pop(COMPAT.name, None)  # for the API above: no opener, no device sees it
    try:
        opened = scheme.open(url, rest, values)
    except UrlError as e:
        raise UrlError(f"device URL {url!r}: {e}; {registry.forms_text()}") from None
    members = list(cast(Sequence[Transport], opened)) if scheme.opens_many else [cast(Transport, opened)]
    out: list[Transport] = []
    try:
        for k, transport in enumerate(members):
            for wrapper, value in wrappers:
                if k and wrapper.member is not None:
                    value = wrapper.member(value, k)
                transport = wrapper.wrap(transport, value, url)
            precision = values.get(PRECISION.name)
            transport.precision = None if precision is None else str(precision)
            transport.compat = None if compat is None else str(compat)
            out.append(transport)
    except BaseException:
        for t in members[len(out):] + out:
            t.close()
        raise
    return out
