"""What device URLs exist: the schemes and the wrapper options, registered as entry points.

A URL scheme is one module that declares a ``Scheme`` (its name, URL form, options and
opener) and is listed in the ``rcsdk.transports`` entry point group (pyproject.toml), the
way pyserial's ``serial_for_url`` finds a handler module per scheme and Mesa a driver by
name. A transport that wraps whatever the rest of the URL opens (``?capture=PATH``)
declares a ``Wrapper`` and is listed in ``rcsdk.wrappers``; its option is then accepted on
every URL. Another package adds its own schemes and wrappers the same way, without
touching rchal. The accepted-forms text of every URL error and the README's URL tables are
generated from what is registered here, so a new transport is one module and one line.

A scheme's module is imported only when a URL names it (``usb://`` imports pyusb,
``inproc://`` does not) or when an error lists every form; wrapper modules are imported on
the first URL, since any URL may carry their option, so they should import little.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Callable, Iterable, Mapping, Sequence, TypeVar

from .options import Option, OptionSet
from .spec.registers import VARIANTS
from .transport import Transport

_T = TypeVar("_T")

__all__ = ["COMPAT", "PRECISION", "SCHEME_GROUP", "URL_OPTIONS", "WRAPPER_GROUP", "Registry", "Scheme", "Wrapper",
           "default_registry"]

SCHEME_GROUP = "rcsdk.transports"
WRAPPER_GROUP = "rcsdk.wrappers"

Opener = Callable[[str, str, Mapping[str, Any]], "Transport | Sequence[Transport]"]
"""``open(url, rest, options)``: the whole URL (for errors), the part between ``//`` and
``?``, and the parsed values of the options the query carries (the scheme's own, its shared
sets' and ``URL_OPTIONS``); UrlError for a ``rest`` of the wrong form. Returns one
``Transport``, or a list of them for a scheme declared ``opens_many``."""

PRECISION = Option(
    "precision", str, "the device's precision variant (docs/precision.md); the driver writes it to "
    "SIMX.variant, so it travels over any link, and `inproc://` builds its device with it; without it "
    "the device keeps its own (`f24` for the model)", choices=tuple(VARIANTS))
COMPAT = Option(
    "compat", str, "the API's convention profile (docs/api.md, `gl` or `vendor`, single switches as "
    "`vendor,-lookat`): a host option, kept on the transport for the API; the device never sees it",
    placeholder="gl|vendor[,+SWITCH|,-SWITCH...]", default="gl")
URL_OPTIONS = (PRECISION, COMPAT)
"""Options every URL takes, whatever its scheme (kept on the transport as ``transport.precision``
and ``transport.compat``)."""


@dataclass(frozen=True)
class Scheme:
    """One URL scheme: ``form`` is the URL without its query (``serial://PATH``), ``meaning``
    one Markdown line for the README, ``options`` its own query options, ``shared`` the option
    sets it takes with other schemes (the link client's). ``opens_many``: one URL of it is
    several devices (a pool of boards, ``dask://``) and its opener returns a list of
    transports; ``rchal.url.open_transports`` opens it, ``open_transport`` refuses it."""

    name: str
    form: str
    meaning: str
    open: Opener
    options: tuple[Option, ...] = ()
    shared: tuple[OptionSet, ...] = ()
    opens_many: bool = False

    @property
    def full_form(self) -> str:
        """The form with the scheme's own options (``serial://PATH[?baud=N]``)."""
        own = "&".join(o.form for o in self.options)
        return f"{self.form}[?{own}]" if own else self.form


@dataclass(frozen=True)
class Wrapper:
    """A URL option that wraps the transport the rest of the URL opened:
    ``wrap(transport, value, url)`` returns the transport the caller gets. ``member(value, k)``
    gives the value for the k-th of several transports one URL opens (a device pool); None
    wraps each with the same value."""

    option: Option
    wrap: Callable[[Transport, Any, str], Transport]
    member: Callable[[Any, int], Any] | None = None


class Registry:
    """Schemes by name (loaded on first use) and wrappers, with the texts generated from them.

    ``loaders`` maps a scheme name to a function returning its ``Scheme`` (an entry point's
    ``load``); ``Registry.of`` builds one from objects at hand (tests, embedding).
    """

    def __init__(self, loaders: Mapping[str, Callable[[], Scheme]],
                 wrapper_loaders: Mapping[str, Callable[[], Wrapper]] | None = None) -> None:
        self._loaders = dict(sorted(loaders.items()))
        self._wrapper_loaders = dict(sorted((wrapper_loaders or {}).items()))
        self._schemes: dict[str, Scheme] = {}
        self._wrappers: tuple[Wrapper, ...] | None = None

    @classmethod
    def from_entry_points(cls) -> "Registry":
        return cls({ep.name: ep.load for ep in entry_points(group=SCHEME_GROUP)},
                   {ep.name: ep.load for ep in entry_points(group=WRAPPER_GROUP)})

    @classmethod
    def of(cls, schemes: Iterable[Scheme], wrappers: Iterable[Wrapper] = ()) -> "Registry":
        return cls({s.name: _constant(s) for s in schemes}, {w.option.name: _constant(w) for w in wrappers})

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._loaders)

    def scheme(self, name: str) -> Scheme:
        """The scheme registered as ``name`` (KeyError if none is: check ``names`` first)."""
        if name not in self._schemes:
            self._schemes[name] = _checked(self._loaders[name](), Scheme, name, SCHEME_GROUP,
                                           lambda s: s.name)
        return self._schemes[name]

    def schemes(self) -> tuple[Scheme, ...]:
        return tuple(self.scheme(name) for name in self._loaders)

    def wrappers(self) -> tuple[Wrapper, ...]:
        if self._wrappers is None:
            self._wrappers = tuple(_checked(load(), Wrapper, name, WRAPPER_GROUP, lambda w: w.option.name)
                                   for name, load in self._wrapper_loaders.items())
        return self._wrappers

    def url_wide(self) -> tuple[Option, ...]:
        """Options every URL takes: ``URL_OPTIONS`` and the wrappers'."""
        return URL_OPTIONS + tuple(w.option for w in self.wrappers())

    def options_of(self, scheme: Scheme) -> dict[str, Option]:
        """Every option a URL of ``scheme`` accepts, by name: shared sets, its own, URL-wide."""
        found: dict[str, Option] = {}
        for option in [o for s in scheme.shared for o in s.options] + list(scheme.options) + list(self.url_wide()):
            if found.setdefault(option.name, option) is not option:
                raise RuntimeError(f"{scheme.name}:// declares option {option.name!r} twice")
        return found

    def shared_sets(self) -> list[tuple[OptionSet, tuple[Scheme, ...]]]:
        """Each option set schemes share, with the schemes that take it."""
        schemes = self.schemes()
        return [(shared, tuple(s for s in schemes if shared in s.shared))
                for shared in dict.fromkeys(shared for s in schemes for shared in s.shared)]

    def forms_text(self) -> str:
        """The accepted forms, for the end of every URL error."""
        if not self._loaders:
            return (f"no URL scheme is registered in entry point group {SCHEME_GROUP!r}; is the rcsdk "
                    f"package installed (pip install -e .)?")
        parts = ["accepted forms: " + ", ".join(s.full_form for s in self.schemes())]
        for shared, users in self.shared_sets():
            parts.append(f"{shared.what} ({', '.join(f'{s.name}://' for s in users)}) also take "
                         f"?{'&'.join(o.form for o in shared.options)}")
        parts.append(f"every URL takes ?{'&'.join(o.form for o in self.url_wide())}")
        return "; ".join(parts)


def _checked(obj, kind: type, name: str, group: str, name_of: Callable[[Any], str]):
    """``obj`` if it is a ``kind`` registered under its own name; else a TypeError naming the entry."""
    if not isinstance(obj, kind) or name_of(obj) != name:
        raise TypeError(f"entry point {name!r} of group {group!r} gives {obj!r}; expected a "
                        f"{kind.__name__} named {name!r}")
    return obj


@functools.cache
def default_registry() -> Registry:
    """The schemes and wrappers installed packages register (read once per process)."""
    return Registry.from_entry_points()


def _constant(value: _T) -> Callable[[], _T]:
    """A loader that returns an object already at hand."""
    return lambda: value
