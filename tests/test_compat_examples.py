"""Every guide example renders in both convention profiles (rcapi.compat, docs/api.md).

The default profile's images are held to the golden images by test_golden_examples.py. In
the vendor profile each example must render without an API error (the framework stops a
run on one), differ from the default by the vendor's half-pixel of ray offset
(``pixel_corners``: close, PSNR over 20 dB, never identical), and equal the default exactly
once the two switches that move the guide's scenes are taken away (``pixel_corners`` for
every example, ``flat_normal_y`` for the meshes drawn without normals): no other switch
changes a guide example (the table of docs/api.md, ``scripts/compat_psnr.py``).
"""
import numpy as np
import pytest

from examples import EXAMPLES
from examples.make_golden import compare, render_golden

MOVING = ("pixel_corners", "flat_normal_y")


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_renders_in_the_vendor_profile(name):
    gl = render_golden(name, "inproc://?compat=gl")
    vendor = render_golden(name, "inproc://?compat=vendor")
    assert vendor.shape == gl.shape
    psnr, _ = compare(vendor, gl)
    assert 20 < psnr < float("inf"), f"{name}: PSNR {psnr:.1f} dB between the profiles"
    rest = render_golden(name, "inproc://?compat=vendor," + ",".join(f"-{s}" for s in MOVING))
    assert np.array_equal(rest, gl), f"{name}: a switch other than {MOVING} moves it"
