"""Every guide example renders in the four variants, and f32 agrees with f64 within 50 dB.

Bound: PSNR(f32, f64) >= 50 dB on each example's first frame at 160 x 96 (measured at
800 x 480 by bench/precision.py: 85 dB or more); f24 and f24x frames finish without a
device error (their distance to f64 is the benchmark's business).
"""
import math

import numpy as np
import pytest

from examples import EXAMPLES, example_class

SIZE = (160, 96)


def frame(name, variant):
    app = example_class(name)(width=SIZE[0], height=SIZE[1])
    log = app.run(frames=1, out_dir=None, device=f"inproc://?precision={variant}&memory_mib=64",
                  log=lambda msg: None)
    return log.frames[-1].image


def psnr(a, b):
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_in_every_variant(name):
    images = {v: frame(name, v) for v in ("f24", "f24x", "f32", "f64")}
    assert all(img.shape == (SIZE[1], SIZE[0], 3) for img in images.values())
    assert psnr(images["f32"], images["f64"]) >= 50.0
