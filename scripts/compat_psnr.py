"""Per guide example, how far the vendor profile's image is from the default's, and which
switches move it (rcapi.compat, docs/api.md).

    python scripts/compat_psnr.py [--only NAME ...] [--device URL]

Renders frame 0 of every example at the golden size (200x120) in ``gl``, in ``vendor``,
and with each switch alone added to ``gl`` (``gl,+S``) and taken from ``vendor``
(``vendor,-S``). Prints a Markdown table: the PSNR between the two profiles and the
fraction of pixels off by more than 8/255 (the golden test's measure), the switches that
change the image when added to ``gl`` (with the PSNR of that image against ``gl``), and the
switches whose removal from ``vendor`` changes the vendor image (a switch may act only
with another: ``directional`` needs the vendor's ``light_position`` for a reference point
in front of the scene).
"""
from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from examples import EXAMPLES  # noqa: E402
from examples.make_golden import compare, render_golden  # noqa: E402
from rcapi import compat  # noqa: E402


def _url(device: str, profile: str) -> str:
    return f"{device}{'&' if '?' in device else '?'}compat={profile.replace('+', '%2B')}"


def _psnr(text: float) -> str:
    return "identical" if text == float("inf") else f"{text:.1f} dB"


def rows(names, device: str):
    for name in names:
        gl = render_golden(name, _url(device, "gl"))
        vendor = render_golden(name, _url(device, "vendor"))
        psnr, off = compare(vendor, gl)
        added, removed = [], []
        for s in compat.SWITCHES:
            p, _ = compare(render_golden(name, _url(device, f"gl,+{s.name}")), gl)
            if p != float("inf"):
                added.append(f"`{s.name}` ({_psnr(p)})")
            p, _ = compare(render_golden(name, _url(device, f"vendor,-{s.name}")), vendor)
            if p != float("inf"):
                removed.append(f"`{s.name}`")
        yield name, psnr, off, added, removed


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", metavar="NAME", choices=EXAMPLES, help="these examples only")
    ap.add_argument("--device", default="inproc://", help="device URL (default inproc://)")
    a = ap.parse_args(argv)
    print("| example | PSNR gl / vendor | pixels off > 8 | switches that move it from gl (PSNR vs gl) "
          "| switches whose removal moves vendor |")
    print("|---|---|---|---|---|")
    for name, psnr, off, added, removed in rows(a.only or EXAMPLES, a.device):
        print(f"| `{name}` | {_psnr(psnr)} | {100 * off:.2f}% | {', '.join(added) or 'none'} "
              f"| {', '.join(removed) or 'none'} |", flush=True)


if __name__ == "__main__":
    main()
