"""``make demo``: every example of the guide through the whole stack on the default device.

Each example runs in the framework's test mode (3 frames) at 800x480 and writes
out/<example>_<frame>.png; the demo then writes out/contact_sheet.png (frame 0 of every
example, labelled) and prints a table of the triangles and the frame times, the total
time and the time of the first frame (which includes compiling or loading the numba
kernels of the kd-tree builder and of the device). The frames' progress is a tqdm bar; while
kernels compile, the bar's line says so (rcsdk.jitnotice).

    python -m examples.demo [--size 800x480] [--out out] [--device URL] [--only NAME ...]

Columns (milliseconds): ``init`` = on_initialize (textures, the static scene's kd tree);
``frame 0`` = the first frame; the others are the mean over the later frames: ``frame``
= on_draw + rcFinish + rcReadPixels, ``api`` = the API's share (on_draw's primitive
assembly, rcFinish's state hand-over), then the driver's FrameTimes: ``build`` (dynamic
kd tree and encoding), ``upload`` (memory and registers), ``render`` (the device),
``readback`` (the framebuffer to the host), and ``rcReadPixels`` (the API's copy out).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
from tqdm import tqdm

from . import EXAMPLES, example_class

def compile_line(bar):
    """``show(text, final)`` of the compile line (rcsdk.jitnotice) for a tqdm bar: the bar's
    description while the kernels compile, a line above the bar when they are done; where
    the bar is off (not a terminal) the plain stderr line."""
    from rcsdk.jitnotice import terminal_writer

    plain = terminal_writer(sys.stderr)
    label = {"name": ""}

    def show(text: str, final: bool) -> None:
        if bar.disable:
            plain(text, final)
        elif final:
            bar.set_description_str(label["name"])
            bar.write(text, file=bar.fp)
        else:
            bar.set_description_str(text)

    def example(name: str) -> None:
        label["name"] = name
        bar.set_description_str(name)

    return show, example


def contact_sheet(images: list[tuple[str, np.ndarray]], columns: int = 4, width: int = 266):
    """A labelled grid of images (PIL.Image): each scaled to ``width`` pixels wide."""
    from PIL import Image, ImageDraw

    pad, label_h = 6, 16
    tiles = []
    for name, img in images:
        im = Image.fromarray(img)
        h = max(1, round(im.height * width / im.width))
        tiles.append((name, im.resize((width, h), Image.LANCZOS)))
    th = max(t.height for _, t in tiles) if tiles else 1
    rows = (len(tiles) + columns - 1) // columns
    sheet = Image.new("RGB", (pad + columns * (width + pad), pad + rows * (th + label_h + pad)),
                      (24, 24, 28))
    draw = ImageDraw.Draw(sheet)
    for k, (name, tile) in enumerate(tiles):
        x = pad + (k % columns) * (width + pad)
        y = pad + (k // columns) * (th + label_h + pad)
        draw.text((x + 2, y + 2), name, fill=(235, 235, 235))
        sheet.paste(tile, (x, y + label_h))
    return sheet


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.1f}"


def table(runs) -> str:
    """The markdown table of the runs' triangles and times."""
    head = ["example", "triangles", "init", "frame 0", "frame", "api", "build", "upload",
            "render", "readback", "rcReadPixels"]
    rows = []
    for r in runs:
        later = r.frames[1:] or r.frames
        keys = ("total", "api", "build", "upload", "render", "readback", "pixels")
        mean = {k: float(np.mean([getattr(f, k) for f in later])) if later else 0.0 for k in keys}
        rows.append([r.name, str(r.triangles), _ms(r.init),
                     _ms(r.frames[0].total) if r.frames else "-",
                     *(_ms(mean[k]) for k in keys)])
    widths = [max(len(row[i]) for row in [head] + rows) for i in range(len(head))]

    def fmt(row):
        cells = [c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))]
        return "| " + " | ".join(cells) + " |"

    sep = "|" + "|".join(("-" * (w + 1) + ":") if i else ("-" * (w + 2))
                         for i, w in enumerate(widths)) + "|"
    return "\n".join([fmt(head), sep] + [fmt(r) for r in rows])


def main(argv: list[str] | None = None):
    p = argparse.ArgumentParser(prog="python -m examples.demo", description=__doc__.splitlines()[0])
    p.add_argument("--size", default="800x480", help="WIDTHxHEIGHT of every example (default 800x480)")
    p.add_argument("--out", default="out", help="folder of the PNGs (default out/)")
    p.add_argument("--device", default=None, help="device URL (default RC_DEVICE, else inproc://)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="run only these examples")
    a = p.parse_args(argv)
    try:
        width, height = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        p.error(f"--size {a.size!r}: expected WIDTHxHEIGHT")
    names = list(a.only) if a.only else list(EXAMPLES)
    for n in names:
        if n not in EXAMPLES:
            p.error(f"unknown example {n!r}; the examples are: {', '.join(EXAMPLES)}")
    device = a.device or os.environ.get("RC_DEVICE") or "inproc://"
    print(f"rendering {len(names)} examples of the Programming Guide, 3 frames each at "
          f"{width}x{height} on {device} into {a.out}/")
    t0 = time.perf_counter()
    runs, first = [], None
    with tqdm(total=3 * len(names), unit="frame", file=sys.stderr, disable=None,
              dynamic_ncols=True) as bar:
        show, example = compile_line(bar)
        for name in names:
            example(name)
            app = example_class(name)(width=width, height=height)
            run = app.run(out_dir=a.out, device=a.device, progress=lambda f: bar.update(),
                          log=lambda msg: bar.write(msg, file=sys.stderr), compile_line=show)
            runs.append(run)
            if first is None and run.frames:
                first = run.init + run.frames[0].total
    sheet = contact_sheet([(r.name, r.frames[0].image) for r in runs if r.frames])
    os.makedirs(a.out, exist_ok=True)
    sheet_path = os.path.join(a.out, "contact_sheet.png")
    sheet.save(sheet_path)
    total = time.perf_counter() - t0
    print()
    print(table(runs))
    print()
    print(f"{sum(len(r.frames) for r in runs)} frames of {len(runs)} examples in {total:.1f} s; "
          f"first frame {first:.1f} s (compiling or loading the numba kernels: the first "
          f"example's on_initialize and frame 0)")
    print(f"wrote {a.out}/<example>_<frame>.png and {sheet_path}")
    return runs


if __name__ == "__main__":
    main()
