"""Precision variants and unit selection at the device: what each variant reads, what the
frame's kernel contains (SIMX.units_used), and that force_full changes nothing but counters."""
import numpy as np
import pytest

from rchal.spec.registers import (SIMX, UNIT_SECONDARY, UNIT_SHADOW, UNIT_TEXTURE,
                                  UNIT_TOP_LEVEL)
from rcddk.driver import Driver
from rcddk.scene import Light, Material, TriangleSet
from rcddk.textures import texture_word, upload_texture

from .devsim_helpers import camera, device_hal, quad

W, H = 32, 24


def scene(precision="f24", lights=None, material=None, texture=False, shadow=True, bounce=2):
    dev, hal = device_hal(precision=precision)
    d = Driver(hal, W, H)
    d.camera = camera((0, 0, 2), (0, 0, 0), W, H)
    d.options.shadow = shadow
    d.options.ray_bounce = bounce
    m = material or Material((0.2, 0.2, 0.2), (0.7, 0.5, 0.3), (0, 0, 0))
    if texture:
        rgba = np.zeros((16, 16, 4), np.uint8)
        rgba[..., 0] = np.arange(16)[None, :] * 16
        rgba[..., 3] = 255
        m = Material(m.ambient, m.diffuse, m.specular, texture=texture_word(upload_texture(d, [rgba]), enable=True))
    d.set_material(1, m)
    d.lights = lights if lights is not None else [Light(position=(0.5, 0.5, 3))]
    tris = np.concatenate([quad((0, 0, 0), (0.6, 0, 0), (0, 0.5, 0)), quad((0.3, 0.1, 0.4), (0.1, 0, 0), (0, 0.1, 0))])
    uv = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]] * 2, np.float32)
    d.set_static(TriangleSet(tris.astype(np.float32), material=np.ones(4, int), uvs=uv))
    return d


def units(d, dynamic=None):
    img = d.render(dynamic)
    return img, d.report()


def test_units_follow_the_frame():
    img, r = units(scene())
    assert r["units_used"] == UNIT_SHADOW and r["shadow_rays"] > 0 and r["secondary_rays"] == 0
    _, r = units(scene(shadow=False))
    assert r["units_used"] == 0 and r["shadow_rays"] == 0
    _, r = units(scene(lights=[Light(position=(0, 0, 3), ambient=(1, 1, 1), diffuse=(0, 0, 0))]))
    assert r["units_used"] == 0 and r["shadow_rays"] == 0        # no light term to shadow
    _, r = units(scene(material=Material((0.2,) * 3, (0.5,) * 3, (1, 1, 1), reflectance=0.5)))
    assert r["units_used"] == UNIT_SHADOW | UNIT_SECONDARY and r["secondary_rays"] > 0
    _, r = units(scene(material=Material((0.2,) * 3, (0.5,) * 3, (1, 1, 1), reflectance=0.5), bounce=0))
    assert r["units_used"] == UNIT_SHADOW
    _, r = units(scene(texture=True))
    assert r["units_used"] == UNIT_SHADOW | UNIT_TEXTURE and r["texel_fetches"] > 0
    d = scene()
    _, r = units(d, TriangleSet(quad((0, 0, -0.5), (2, 0, 0), (0, 2, 0)).astype(np.float32)))
    assert r["units_used"] == UNIT_SHADOW | UNIT_TOP_LEVEL


@pytest.mark.parametrize("precision", ["f24", "f64", "f24x", "f32"])
def test_force_full_changes_no_pixel(precision):
    for kw in ({}, {"texture": True}, {"shadow": False},
               {"material": Material((0.2,) * 3, (0.5,) * 3, (1, 1, 1), transmittance=0.5, refraction_index=1.2)}):
        d = scene(precision, **kw)
        lean, r_lean = units(d)
        d.set_force_full(True)
        full, r_full = units(d)
        assert r_full["units_used"] == 15
        assert np.array_equal(lean, full), kw
        assert r_full["ray_count_0"] == r_lean["ray_count_0"]


def test_f32_reads_the_extension_records_and_f24_does_not():
    from rchal.spec.registers import CONTROL
    d = scene("f24")
    f24, _ = units(d)
    d.set_precision("f32")
    f32, _ = units(d)
    d.set_precision("f64")
    f64, _ = units(d)
    assert d.hal.read_field(SIMX, "f32_enable") == 1
    assert np.abs(f32.astype(int) - f64.astype(int)).max() <= 1
    # the same frame with the extension records switched off: f32 computes on the f24 values
    d.set_precision("f32")
    d.hal.write32(SIMX.addr("f32_enable"), 0)
    d.hal.write_block(CONTROL, d._control_words())
    d.hal.wait_for(CONTROL, "end", 1, 10.0)
    assert np.array_equal(d.read_framebuffer(), f24)


def test_f24x_rounds_and_stays_close():
    f24 = units(scene("f24"))[0].astype(int)
    f24x = units(scene("f24x"))[0].astype(int)
    assert np.abs(f24 - f24x).max() <= 2
