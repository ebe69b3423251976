"""Regenerate the golden images of tests/test_golden_examples.py (never done by the test).

    python -m examples.make_golden [--only NAME ...] [--device URL]

Renders frame 0 of every example (or of the named ones) at 200x120 on the device and
writes tests/golden/<example>.png, printing how each differs from the golden it replaces.
Look at the new images before committing them: a golden image is a claim that the
picture is right.
"""
from __future__ import annotations

import argparse
import pathlib

import numpy as np

from . import EXAMPLES, example_class

GOLDEN_SIZE = (200, 120)
GOLDEN_DIR = pathlib.Path(__file__).resolve().parents[1] / "tests" / "golden"


def render_golden(name: str, device: str | None = None) -> np.ndarray:
    """Frame 0 of example ``name`` at GOLDEN_SIZE: (120, 200, 3) uint8, row 0 at the top."""
    w, h = GOLDEN_SIZE
    run = example_class(name)(width=w, height=h).run(frames=1, out_dir=None, device=device)
    return run.frames[0].image


def golden_path(name: str) -> pathlib.Path:
    return GOLDEN_DIR / f"{name}.png"


def compare(image: np.ndarray, golden: np.ndarray) -> tuple[float, float]:
    """(PSNR in dB, fraction of pixels whose largest channel difference exceeds 8/255)."""
    if image.shape != golden.shape:
        return 0.0, 1.0
    d = image.astype(np.float64) - golden.astype(np.float64)
    mse = float(np.mean(d * d))
    psnr = float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)
    off = float(np.mean(np.abs(d).max(axis=-1) > 8))
    return psnr, off


def main(argv: list[str] | None = None) -> None:
    from PIL import Image

    p = argparse.ArgumentParser(prog="python -m examples.make_golden", description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="+", metavar="NAME", help="regenerate only these examples")
    p.add_argument("--device", default=None, help="device URL (default RC_DEVICE, else inproc://)")
    a = p.parse_args(argv)
    names = list(a.only) if a.only else list(EXAMPLES)
    for n in names:
        if n not in EXAMPLES:
            p.error(f"unknown example {n!r}; the examples are: {', '.join(EXAMPLES)}")
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    for name in names:
        img = render_golden(name, a.device)
        path = golden_path(name)
        if path.exists():
            psnr, off = compare(img, np.asarray(Image.open(path).convert("RGB")))
            change = "unchanged" if off == 0 and psnr == float("inf") else \
                f"PSNR {psnr:.1f} dB, {100 * off:.2f}% of pixels off by > 8 against the old one"
        else:
            change = "new"
        Image.fromarray(img).save(path)
        print(f"{path.relative_to(GOLDEN_DIR.parents[1])}: {change}")


if __name__ == "__main__":
    main()
