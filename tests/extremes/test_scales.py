"""Extremes of scale and position, in every precision variant: one lit scene (a sphere, a
reflecting box, a floor, one shadowing light; camera and light scaled and moved with it)
at scales 1e-4 to 1e4 and at offsets up to 1e5 from the origin, against the f64 image of
the scene at scale 1 at the origin."""
import numpy as np
import pytest

from rcddk.scene import Light, Material

from .ext_helpers import HARDWARE, VARIANTS, box, icosphere, look, psnr, quad, render, share_off

W, H = 96, 64
BOUND_PSNR, BOUND_SHARE = 30.0, 0.01
"""Bound: PSNR >= 30 dB and at most 1% of the pixels off by more than 8/255 (edge pixels
whose ray lands on the other side of a silhouette, shadow-terminator pixels)."""


def scene(s: float, off: float):
    o = np.array([off, 0.6 * off, -0.8 * off])
    parts = [icosphere(2, (-0.6, 0, 0), 0.5), box((0.2, -0.5, -0.4), (1.0, 0.3, 0.4)),
             quad((0, -0.5, 0), (3, 0, 0), (0, 0, 3))]
    mat = np.r_[np.full(len(parts[0]), 1), np.full(len(parts[1]), 2), [3, 3]]
    tris = np.concatenate(parts) * s + o
    cam = look(np.array((0.4, 1.0, 2.6)) * s + o, np.array((0, -0.1, 0)) * s + o, W, H, near=0.1 * s)
    light = Light(position=tuple(np.array((1.9, 3.0, 3.1)) * s + o), ambient=(0.2,) * 3,
                  diffuse=(0.9,) * 3, specular=(1, 1, 1))
    mats = {1: Material((0.1,) * 3, (0.8, 0.3, 0.2), (1, 1, 1), specular_level=1.0, shininess=30.0),
            2: Material((0.1,) * 3, (0.2, 0.6, 0.9), (0, 0, 0), reflectance=0.3),
            3: Material((0.1,) * 3, (0.7, 0.7, 0.6), (0, 0, 0))}
    return tris, cam, dict(material=mat, materials=mats, lights=[light])


_REF = {}


def reference():
    if "img" not in _REF:
        t, c, kw = scene(1.0, 0.0)
        _REF["img"] = render("f64", t, W, H, c, **kw)[0]
    return _REF["img"]


def measure(variant, s, off):
    t, c, kw = scene(s, off)
    img, _ = render(variant, t, W, H, c, **kw)
    ref = reference()
    return psnr(img, ref), share_off(img, ref, 8)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("s", [1e-4, 1e-2, 1.0, 1e2, 1e4])
def test_scales(variant, s):
    """Bound (all variants): BOUND_PSNR and BOUND_SHARE at every scale 1e-4 .. 1e4 (measured:
    64 dB or more from 1e-2 to 1e4; 36.7 dB at 1e-4 in every variant, where the DDK's minimum
    hit distance AST.min_dist = 2^-15, an absolute 3e-5, is a third of the scene: shadow and
    reflection rays miss the occluders closer than that)."""
    p, share = measure(variant, s, 0.0)
    assert p >= BOUND_PSNR and share <= BOUND_SHARE, (p, share)


OFFSET_BOUND = {1e3: (BOUND_PSNR, BOUND_SHARE), 1e4: (26.0, 0.03), 1e5: (18.0, 0.2)}
"""Bound of f32 and f64 at each offset (measured: 46.3 dB / 0.1%, 28.7 dB / 1.4%,
20.8 dB / 13%)."""
OFFSET_HW = {1e3: (25.0, 0.04), 1e4: (18.0, 0.15), 1e5: (13.0, 0.5)}
"""What the hardware variants reach (measured f24 / f24x: 28.3 / 27.6 dB at 1e3, 21.1 / 20.9
at 1e4, 18.2 / 15.8 at 1e5): documented, not the bound."""


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("off", [1e3, 1e4, 1e5])
def test_offsets(variant, off):
    """Bound: f32 and f64 meet BOUND_PSNR / BOUND_SHARE at 1e3 units from the origin, and the
    weaker OFFSET_BOUND beyond. Two limits that are not the arithmetic's: the kd-tree is built
    on f24-truncated triangle bounds with f24 split planes (rcddk/kdtree/, the vendor's
    builder, shared by every variant), so a triangle may be left out of a leaf it pokes into
    by less than one f24 step -- 0.125 at 1e4, 1.0 at 1e5 --, and at 1e5 float32 itself holds
    a position to 0.008 and the Wald coefficients of these 0.15-unit triangles (around 7e5)
    to 0.06, which moves silhouettes and highlights by pixels.
    The hardware variants (f24, f24x) hold every position in f24 (16 fraction bits: a step
    of 0.016 at 1e3, 0.125 at 1e4, 1.0 at 1e5, against a scene 2 units wide) and miss the
    f32 bound from 1e3 on -- the sphere turns into facets of f24 steps, edges and shadows
    move by pixels: hardware behaviour, held to OFFSET_HW so that a regression still shows."""
    p, share = measure(variant, 1.0, off)
    lo_p, hi_share = OFFSET_BOUND[off]
    if variant in HARDWARE:
        hw_p, hw_share = OFFSET_HW[off]
        assert p >= hw_p and share <= hw_share, (p, share)
        assert not (p >= lo_p and share <= hi_share), "the hardware variant meets the f32 bound now"
    else:
        assert p >= lo_p and share <= hi_share, (p, share)
