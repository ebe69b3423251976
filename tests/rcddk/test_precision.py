"""The driver's precision variants: SIMX.variant, the f32 extension records, switching."""
import numpy as np
import pytest

from rchal.hal import Hal
from rchal.spec.records import (F32_STATE_LIGHTS, F32_STATE_MATERIALS, FRAME_F32, LIGHT_F32,
                                MATERIAL_F32, PRIMITIVE_INFO_F32, TRIANGLE_F32)
from rchal.spec.registers import SIMX
from rchal.testing import SilentBoard
from rchal.transports.inproc import InprocTransport
from rcdevice_sim.device import Device
from rcddk.driver import Driver
from rcddk.encode import transmit_values, wald_coefficients
from rcddk.scene import Camera, Light, Material, TriangleSet

TRI = np.array([[[0.1, 1.3, -2.0], [-1.7, -1.1, -2.2], [1.9, -1.05, -1.9]]], np.float32)


def model(precision="f24"):
    dev = Device(memory_bytes=16 << 20, precision=precision)
    return dev, Hal(InprocTransport(dev))


def driver(precision=None, **kw):
    dev, hal = model(**kw)
    d = Driver(hal, 16, 16, precision=precision)
    d.camera = Camera((0.1, 0.2, 3.3), (0, 0, -2), (0, 1, 0), 0.1, 0.11, 0.11)
    return dev, d


def f32_words(dev, addr, record, n=1):
    return dev.mem.words[addr // 4: addr // 4 + n * record.dwords].reshape(n, record.dwords)


def test_set_precision_writes_the_variant_and_keeps_force_full():
    dev, d = driver()
    assert d.precision == "f24" and not d.uses_f32
    d.set_force_full(True)
    for code, name in enumerate(("f24", "f64", "f24x", "f32")):
        d.set_precision(name)
        assert d.hal.read_field(SIMX, "variant") == code and d.precision == name
        assert d.hal.read_field(SIMX, "force_full") == 1
    with pytest.raises(ValueError, match="expected one of f24, f64, f24x, f32"):
        d.set_precision("f16")


def test_the_driver_follows_the_device_variant_and_the_argument():
    assert driver(precision="f64")[1].precision == "f64"
    dev, hal = model("f32")
    assert Driver(hal, 8, 8).precision == "f32"


def test_f24_writes_no_f32_records():
    dev, d = driver()
    d.set_static(TriangleSet(TRI))
    d.render()
    assert d.simx.f32_regions is None and d.hal.read_field(SIMX, "f32_enable") == 0


def test_f32_records_hold_float32_values():
    dev, d = driver("f64")
    d.lights = [Light(position=(0.3, 0.7, 1.1), diffuse=(0.9, 0.1, 0.3))]
    d.set_material(0, Material((0.1, 0.2, 0.3), (0.7, 0.3, 0.1), (0, 0, 0), transmittance=0.3,
                               refraction_index=1.33))
    d.set_static(TriangleSet(TRI))
    d.render()
    simx = d.hal.read_block(SIMX)
    assert simx["f32_enable"] == 1
    tri = TRIANGLE_F32.unpack(f32_words(dev, simx["f32_primitive"], TRIANGLE_F32))
    coef, k = wald_coefficients(TRI)
    for i, name in enumerate(("bd", "cd", "bnu", "bnv", "cnu", "cnv", "nd", "nu", "nv")):
        assert tri[name][0] == np.float32(coef[0, i]), name      # rounded once, not truncated
    assert tri["axis"][0] == k[0]
    info = PRIMITIVE_INFO_F32.unpack(f32_words(dev, simx["f32_primitive_info"], PRIMITIVE_INFO_F32))
    n = np.cross(TRI[0, 2] - TRI[0, 0], TRI[0, 1] - TRI[0, 0]).astype(np.float64)
    assert abs(info["n0_z"][0] - (np.cross(TRI[0, 1] - TRI[0, 0], TRI[0, 2] - TRI[0, 0]) /
                                  np.linalg.norm(n))[2]) < 1e-6
    st = simx["f32_state"]
    frame = FRAME_F32.unpack(f32_words(dev, st, FRAME_F32))
    assert frame["eye_x"][0] == np.float32(0.1) and frame["eye_z"][0] == np.float32(3.3)
    assert frame["min_dist"][0] == 2.0 ** -15
    light = LIGHT_F32.unpack(f32_words(dev, st + F32_STATE_LIGHTS, LIGHT_F32))
    assert light["diffuse_r"][0] == np.float32(0.9) and light["position_y"][0] == np.float32(0.7)
    mat = MATERIAL_F32.unpack(f32_words(dev, st + F32_STATE_MATERIALS, MATERIAL_F32))
    assert mat["ambient_r"][0] == np.float32(0.1)
    assert mat["refraction_index"][0] == np.float32(1 / 1.33)
    assert mat["transmit_g"][0] == np.float32(transmit_values(d.materials[0])[1])


def test_switching_variant_needs_no_new_upload_from_the_application():
    dev, d = driver()
    d.set_static(TriangleSet(np.repeat(TRI, 50, axis=0) + np.arange(50)[:, None, None] * 0.01))
    d.render()
    uploads = d.static_uploads
    d.set_precision("f64")
    sent = {k: r.bytes_written for k, r in d.simx.f32_regions.items()}
    assert sent["primitive_f32"] >= 50 * TRIANGLE_F32.size
    d.render()
    d.set_precision("f24")
    d.render()
    d.set_precision("f64")              # the device still holds the static f32 records
    d.render()
    assert d.simx.f32_regions["primitive_f32"].bytes_written == sent["primitive_f32"]
    assert d.static_uploads == uploads


def test_dynamic_and_group_boxes_in_f32():
    dev, d = driver("f64")
    d.set_static(TriangleSet(TRI))
    d.render(TriangleSet(TRI + np.float32(0.5)))
    simx = d.hal.read_block(SIMX)
    recs = f32_words(dev, simx["f32_primitive"], TRIANGLE_F32, 6)
    assert TRIANGLE_F32.unpack(recs[2:3])["nd"][0] != 0     # the dynamic triangle (slots even)
    from rchal.spec.records import GROUP_BOX_F32
    box = GROUP_BOX_F32.unpack(recs[4:6])
    assert box["type"].tolist() == [1, 1]
    assert box["min_x"][1] <= TRI[0, :, 0].min() + 0.5 and box["max_y"][0] >= TRI[0, :, 1].max()




def test_a_real_board_only_takes_f24():
    d = Driver(Hal(SilentBoard()), 8, 8)
    assert not d.is_model and d.precision == "f24"
    d.set_precision("f24")
    with pytest.raises(ValueError, match="real board"):
        d.set_precision("f64")
    with pytest.raises(ValueError, match="real board"):
        Driver(Hal(SilentBoard()), 8, 8, precision="f32")


def test_the_transport_names_the_precision():
    dev, hal = model()
    hal.transport.precision = "f32"
    assert Driver(hal, 8, 8).precision == "f32"
    assert hal.read_field(SIMX, "variant") == 3


def test_huge_triangles_encode_without_overflow_warnings():
    import warnings
    tris = TriangleSet(TRI * np.float32(2.0 ** 64))
    from rcddk.encode import triangle_records, triangle_records_f32
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = triangle_records(tris)
        b = triangle_records_f32(tris)
    assert a.shape == (1, 8) and b.shape == (1, 10)
