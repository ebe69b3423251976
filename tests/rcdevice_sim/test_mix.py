"""The mix of DESIGN 5 / ALGORITHMS 6.5-6.6 on hand-computed pixels, through rcddk.Driver.

Lighting is one light with ambient 1 and no diffuse or specular, so a hit contributes its
material ambient A: pixel = W (1 - refr) A + (children), a secondary miss adds W * background.
Columns of the view: reflective (x in [-1.5, -0.5]), transmissive (-0.5 .. 0.5), both
(0.5 .. 1.5) at z = -2, an opaque green quad behind the right column at z = -3.
"""
from __future__ import annotations

import numpy as np
import pytest

from rchal.spec.numformats import f24_quantize
from rcddk.driver import Driver
from rcddk.scene import Light, Material, TriangleSet

from .devsim_helpers import camera, device_hal, project, quad, set_variant

W, H = 96, 48
BG = (0.5, 0.5, 0.5)
A_REFL, SPEC = (0.25, 0.125, 0.0625), (1.0, 0.5, 0.25)
A_TRANS = (0.5, 0.25, 0.75)
A_BOTH = (0.4, 0.4, 0.4)
GREEN = (0.0, 1.0, 0.0)


def q(v):
    return np.array([f24_quantize(x) for x in v])


def render(bounce: int, variant: int = 0) -> tuple[np.ndarray, object]:
    dev, hal = device_hal()
    set_variant(hal, variant)
    d = Driver(hal, W, H)
    d.camera = camera((0, 0, 0), (0, 0, -1), W, H, fov_y=40.0)
    d.options.background = BG
    d.options.ray_bounce = bounce
    d.lights = [Light(position=(0, 0, 10), ambient=(1, 1, 1), diffuse=(0, 0, 0))]
    d.set_material(1, Material(A_REFL, (0, 0, 0), SPEC, reflectance=0.5))
    d.set_material(2, Material(A_TRANS, (0, 0, 0), (0, 0, 0), transmittance=0.5, refraction_index=1.0))
    d.set_material(3, Material(A_BOTH, (0, 0, 0), (1, 1, 1), reflectance=0.5, transmittance=0.25,
                               refraction_index=1.0))
    d.set_material(4, Material(GREEN, (0, 0, 0), (0, 0, 0)))
    tris = np.concatenate([quad((-1, 0, -2), (0.5, 0, 0), (0, 0.6, 0)),
                           quad((0, 0, -2), (0.5, 0, 0), (0, 0.6, 0)),
                           quad((1, 0, -2), (0.5, 0, 0), (0, 0.6, 0)),
                           quad((2, 0, -3), (1.0, 0, 0), (0, 1.0, 0))])
    d.set_static(TriangleSet(tris, material=np.repeat([1, 2, 3, 4], 2)))
    img = d.render()
    return img, d


def expect_bytes(c):
    return np.floor(np.clip(c, 0, 0.99999237) * 256).astype(int)


def probe(img, d, p):
    x, y = project(d.camera, W, H, p)
    return img[y, x].astype(int)


# points on the quads away from their diagonals
P_REFL, P_TRANS, P_BOTH = (-0.8, -0.3, -2), (0.2, -0.3, -2), (1.0, 0.3, -2)


@pytest.mark.parametrize("variant", [0, 1])
def test_mix_with_secondary_rays(variant):
    img, d = render(bounce=10, variant=variant)
    bg = q(BG)
    refl = 0.5 * q(SPEC)
    want_refl = q(A_REFL) + refl * bg                       # reflection misses: W * background
    want_trans = (1 - 0.5) * q(A_TRANS) + 0.5 * bg          # straight through, then a miss
    want_both = (1 - 0.25) * q(A_BOTH) + 0.5 * bg + 0.25 * q(GREEN)  # refraction hits the green quad
    for p, want in ((P_REFL, want_refl), (P_TRANS, want_trans), (P_BOTH, want_both)):
        got = probe(img, d, p)
        assert np.all(np.abs(got - expect_bytes(want)) <= 1), (p, got, expect_bytes(want))
    rep = d.report()
    assert rep["ray_count_2"] > 0 and rep["ray_count_3"] > 0 and rep["secondary_rays"] > 0


def test_mix_without_bounces_shows_the_local_colour_only():
    img, d = render(bounce=0)
    for p, a in ((P_REFL, A_REFL), (P_TRANS, A_TRANS), (P_BOTH, A_BOTH)):
        got = probe(img, d, p)
        assert np.all(np.abs(got - expect_bytes(q(a))) <= 1), (p, got)
    assert d.report()["secondary_rays"] == 0
