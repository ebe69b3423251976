"""``python -m rchal urls``: the device URL tables of README.md, generated from the registry.

The README carries this output between marker comments and a test compares the two, so the
documented schemes and options are the registered ones.
"""
from __future__ import annotations

import argparse
import sys

from .registry import Registry, default_registry


def _cell(value: object) -> str:
    if value is None:
        return ""
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def url_tables_markdown(registry: Registry | None = None) -> str:
    """A table of the URL forms, then one of every option: where it applies, values, default."""
    registry = registry or default_registry()
    schemes = registry.schemes()
    out = ["| URL | device |", "|---|---|"]
    out += [f"| `{s.full_form}` | {s.meaning} |" for s in schemes]
    out += ["", "| option | on | value | default | meaning |", "|---|---|---|---|---|"]
    rows = [(o, "every URL") for o in registry.url_wide()]
    rows += [(o, f"`{s.name}://`") for s in schemes for o in s.options]
    for shared, users in registry.shared_sets():
        rows += [(o, ", ".join(f"`{s.name}://`" for s in users)) for o in shared.options]
    out += [f"| `{o.name}` | {on} | {o.values} | {_cell(o.default)} | {o.meaning} |" for o, on in rows]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rchal", description=__doc__)
    ap.add_argument("what", choices=["urls"], help="urls: the device URL tables (Markdown)")
    ap.parse_args(argv)
    sys.stdout.write(url_tables_markdown() + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
