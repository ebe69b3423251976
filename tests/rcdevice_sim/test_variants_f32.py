"""The f32 extension format as the device reads it (rcdevice_sim.f32records).

Bounds: the values decoded are the driver's float32 values bit for bit (no f24 step);
a non-finite value in a used record is error 10 and a record outside memory error 1.
"""
import numpy as np
import pytest

from rchal.spec.records import TRIANGLE_F32
from rchal.spec.registers import SIMX
from rcdevice_sim.f32records import F32Decoder
from rcdevice_sim.scene import MalformedImage
from rcddk.driver import Driver
from rcddk.encode import wald_coefficients
from rcddk.scene import Camera, Light, Material, TriangleSet

from .devsim_helpers import device_hal

TRI = np.array([[[0.1, 1.3, -2.0], [-1.7, -1.1, -2.2], [1.9, -1.05, -1.9]]], np.float32)


def f64_driver():
    dev, hal = device_hal(precision="f64")
    d = Driver(hal, 16, 16)
    d.camera = Camera((0.1, 0.2, 3.3), (0, 0, -2), (0, 1, 0), 0.1, 0.11, 0.11)
    d.lights = [Light(position=(0.3, 0.7, 1.1), diffuse=(0.9, 0.1, 0.3))]
    d.set_material(0, Material((0.1, 0.2, 0.3), (0.7, 0.3, 0.1), (0, 0, 0), transmittance=0.3))
    d.set_static(TriangleSet(TRI))
    return dev, d


def test_decoded_values_are_the_drivers_float32_values():
    dev, d = f64_driver()
    d.render(TriangleSet(TRI + np.float32(0.5)))
    v = F32Decoder(dev.mem).decode(dev.regs, 3, np.array([0, 2]))
    coef, _ = wald_coefficients(TRI)
    assert np.array_equal(v.tri[0], coef[0].astype(np.float32))
    assert v.frame["eye_x"] == np.float32(0.1) and v.frame["eye_z"] == np.float32(3.3)
    assert v.frame["min_dist"] == 2.0 ** -15
    assert v.lights[0, 12] == np.float32(0.9) and v.materials[0, 0] == np.float32(0.1)
    f24_groups = dev.decoder.decode(dev.regs).groups
    assert v.groups.shape == (2, 7) and np.array_equal(v.groups[:, 6], f24_groups[:, 6])
    assert v.groups[0, 0] == d._static.tree.box_min[0]             # float32, not rounded outward
    assert np.allclose(v.groups[:, :6], f24_groups[:, :6], rtol=2.0 ** -15, atol=0)


def test_non_finite_values_are_error_10_and_records_outside_memory_error_1():
    dev, d = f64_driver()
    d.render()
    base = d.hal.read_field(SIMX, "f32_primitive")
    dev.mem.words[base // 4 + 6] = 0x7FC00000           # nd = NaN
    with pytest.raises(MalformedImage) as e:
        F32Decoder(dev.mem).decode(dev.regs, 1, np.array([0]))
    assert e.value.code == 10 and e.value.address == 0
    # unused slots may hold anything
    F32Decoder(dev.mem).decode(dev.regs, 1, np.array([], dtype=np.int64))
    d.hal.write32(SIMX.addr("f32_primitive"), dev.mem.size - 8)
    with pytest.raises(MalformedImage) as e:
        F32Decoder(dev.mem).decode(dev.regs, 1, np.array([0]))
    assert e.value.code == 1 and e.value.address == dev.mem.size - 8


def test_decoding_is_cached_until_memory_changes():
    dev, d = f64_driver()
    d.render()
    dec = F32Decoder(dev.mem)
    a = dec.decode(dev.regs, 1, np.array([0]))
    assert dec.decode(dev.regs, 1, np.array([0])).tri is a.tri
    d.set_static(TriangleSet(TRI * np.float32(2)))
    d.render()
    assert dec.decode(dev.regs, 1, np.array([0])).tri is not a.tri
    assert TRIANGLE_F32.dwords == 10
