"""Device selection by URL (DESIGN.md section 2): ``open_transport("inproc://")``.

A URL is ``scheme://rest?name=value&...``. The scheme names a registered ``Scheme``
(``rchal.registry``; README.md lists them, generated from the registry), which parses
``rest`` and opens the transport. Every option in the query must be declared by the scheme,
by an option set it shares (the link client's), by every URL (``precision``, ``compat``) or by a
registered wrapper; it is converted and range-checked before anything is opened. A
malformed URL, an unknown scheme, an unknown option or a bad value is a ``UrlError`` (a
ValueError) that names the offender and ends with the accepted forms.
"""
from __future__ import annotations

import os
from urllib.parse import parse_qsl, urlsplit

from .options import UrlError
from .registry import COMPAT, PRECISION, Registry, default_registry
from .transport import Transport

DEFAULT_URL = "inproc://"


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


def open_transport(url: str | None = None, registry: Registry | None = None) -> Transport:
    """Open the transport a URL names (``registry``: the installed schemes by default)."""
    registry = registry or default_registry()
    url = device_url(url)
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
    compat = values.pop(COMPAT.name, None)  # for the API above: no opener, no device sees it
    wrappers = [w for w in registry.wrappers() if w.option.name in values]
    wrapper_values = {w.option.name: values.pop(w.option.name) for w in wrappers}
    try:
        transport = scheme.open(url, rest, values)
    except UrlError as e:
        raise UrlError(f"device URL {url!r}: {e}; {registry.forms_text()}") from None
    try:
        for wrapper in wrappers:
            transport = wrapper.wrap(transport, wrapper_values[wrapper.option.name], url)
    except BaseException:
        transport.close()
        raise
    precision = values.get(PRECISION.name)
    transport.precision = None if precision is None else str(precision)
    transport.compat = None if compat is None else str(compat)
    return transport
