"""Encoders: host descriptions into the hardware's records and register blocks.

Triangles become Wald records (ALGORITHMS.md 3, computed in float64, stored as f24) and
primitive info records; materials, lights and the camera become register blocks
(HARDWARE.md 2). Every layout comes from ``rchal.spec``; nothing here spells a bit offset.

The ``*_f32`` encoders write the simulator's f32 extension format (DESIGN.md 6, variants f32
and f64): the same values from the same float64 computations, rounded once to float32
instead of truncated to f24. The driver sends them only to the device model.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rchal.spec.numformats import f16_encode_array, f24_decode_array, f24_encode_array
from rchal.spec.records import (F24, F32, F32_STATE_BYTES, F32_STATE_FRAME, F32_STATE_LIGHTS,
                                F32_STATE_MATERIALS, FRAME_F32, FRAME_F32_VALUES, GROUP_BOX_F32,
                                INFO_VALUES, LIGHT_F32, LIGHT_F32_VALUES, MATERIAL_COUNT,
                                MATERIAL_F32, MATERIAL_F32_VALUES, PRIMITIVE_INFO,
                                PRIMITIVE_INFO_F32, TRANSMIT, TRI_COEFFICIENTS, TRIANGLE,
                                TRIANGLE_F32, Record)
from rchal.spec.registers import LIGHT, MATERIAL, OPTION
from .scene import DIRECTIONAL, SPOT, Camera, Light, Material, TriangleSet

DEGENERATE = 10000.0
CHUNK = 8192
"""Records encoded at a time, so that the numpy temporaries of a chunk stay in the CPU's cache
(a large scene encoded in one piece is bound by memory traffic)."""


def f24_box_words(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f24 words of a box rounded outward, so the stored box contains the true one.

    f24 encoding truncates toward zero, which moves a negative minimum and a positive
    maximum inward by up to one ULP (1.5 units at 1e5); one step of the pattern (sign-
    magnitude: +1 is one ULP away from zero) puts them back outside.
    """
    lo = np.asarray(lo, dtype=np.float32)
    hi = np.asarray(hi, dtype=np.float32)
    lw, hw = f24_encode_array(lo), f24_encode_array(hi)
    lq, hq = f24_decode_array(lw), f24_decode_array(hw)
    lw = np.where((lq > lo) & (lw & 0x7FFFFF < 0x7FFFFF), np.where(lw == 0, 0x810000, lw + 1), lw)
    hw = np.where((hq < hi) & (hw & 0x7FFFFF < 0x7FFFFF), np.where(hw == 0, 0x010000, hw + 1), hw)
    return lw.astype(np.uint32), hw.astype(np.uint32)


def wald_coefficients(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 9) float64 bd cd bnu bnv cnu cnv nd nu nv and (N,) projection axes k.

    Worked on contiguous columns (one per coordinate, x y z of v0 v1 v2): the cross product
    written out as numpy's np.cross computes it, and the coordinates u = k + 1, w = k + 2
    and k (mod 3) of each vector picked with two selections per vector, in place of strided
    slices and a gather per coordinate (the same float64 operations, 2.7 times faster)."""
    n_tri = len(vertices)
    col = np.ascontiguousarray(np.asarray(vertices).reshape(n_tri, 9).T, dtype=np.float64)
    v0 = (col[0], col[1], col[2])
    b = (col[6] - v0[0], col[7] - v0[1], col[8] - v0[2])
    c = (col[3] - v0[0], col[4] - v0[1], col[5] - v0[2])
    n = (b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0])
    an = (np.abs(n[0]), np.abs(n[1]), np.abs(n[2]))
    k0 = (an[0] > an[1]) & (an[0] > an[2])
    k1 = ~k0 & (an[1] > an[2])
    k = np.where(k0, 0, np.where(k1, 1, 2))

    def axis(vec: tuple[np.ndarray, ...], off: int) -> np.ndarray:
        """Coordinate (k + off) mod 3 of each triangle's vector ``vec``."""
        return np.where(k0, vec[off % 3], np.where(k1, vec[(off + 1) % 3], vec[(off + 2) % 3]))

    v0u, v0w, v0k = axis(v0, 1), axis(v0, 2), axis(v0, 0)
    bu, bw, cu, cw = axis(b, 1), axis(b, 2), axis(c, 1), axis(c, 2)
    nk = axis(n, 0)
    ok = nk != 0
    inv = np.zeros_like(nk)
    with np.errstate(over="ignore"):    # |nk| beyond float32 (vertices near 2^64): 1/inf = 0
        inv[ok] = np.float32(1.0) / nk[ok].astype(np.float32)
    inv = inv.astype(np.float32).astype(np.float64)
    nu = axis(n, 1) * inv
    nv = axis(n, 2) * inv
    nd = v0u * nu + v0w * nv + v0k
    bnu = -bw * inv
    bnv = bu * inv
    bd = -(v0u * bnu + v0w * bnv)
    cnu = cw * inv
    cnv = -cu * inv
    cd = -(v0w * cnv + v0u * cnu)
    coef = np.stack([bd, cd, bnu, bnv, cnu, cnv, nd, nu, nv], axis=1)
    coef[~ok] = 0.0
    coef[~ok, 0] = coef[~ok, 1] = coef[~ok, 6] = DEGENERATE
    return coef, k.astype(np.uint32)


def _flag_values(tris: TriangleSet, rows: slice) -> dict[str, np.ndarray]:
    f = tris.flags[rows]
    return dict(mat_index=tris.material[rows], transmittance_shadow=f & 1,
                texture_only=(f >> 1) & 1, texture_alpha_shadow=(f >> 2) & 1)


def _by_chunks(n: int, record: Record, encode) -> np.ndarray:
    """(n, dwords) uint32: ``encode(rows)`` for each slice of CHUNK rows."""
    out = np.empty((n, record.dwords), dtype=np.uint32)
    for s in range(0, n, CHUNK):
        rows = slice(s, min(n, s + CHUNK))
        out[rows] = encode(rows)
    return out


def field_run(record: Record, names: tuple[str, ...]) -> tuple[int, str]:
    """(first DWORD, kind) of the fields ``names`` of ``record``, which must lie back to back
    from a DWORD boundary, all f24 (24 bits each) or all f32 (32 bits)."""
    f0 = record.field(names[0])
    if not (f0.bit % 32 == 0 and f0.kind in (F24, F32) and f0.width in (24, 32)
            and all(record.field(nm).kind == f0.kind for nm in names) and record.is_run(names)):
        raise ValueError(f"{record.name}: fields {', '.join(names)} are not a DWORD-aligned run of "
                         f"equal f24 or f32 fields")
    return f0.bit // 32, f0.kind


def f24_stream(values: np.ndarray) -> np.ndarray:
    """(N, ceil(3k / 4)) uint32: the f24 words of the k columns of ``values`` packed back to
    back as the records' little-endian bit stream lays them (four fields in three DWORDs)."""
    n, k = values.shape
    groups = -(-k // 4)
    w = np.zeros((n, 4 * groups), dtype=np.uint32)      # f24(0.0) = 0 pads the last group
    w[:, :k] = f24_encode_array(values)
    w = w.reshape(n, groups, 4)
    out = np.empty((n, groups, 3), dtype=np.uint32)
    out[..., 0] = w[..., 0] | (w[..., 1] << 24)
    out[..., 1] = (w[..., 1] >> 8) | (w[..., 2] << 16)
    out[..., 2] = (w[..., 2] >> 16) | (w[..., 3] << 8)
    return out.reshape(n, 3 * groups)[:, :-(-3 * k // 4)]


def run_packer(record: Record, names: tuple[str, ...]) -> Callable[..., np.ndarray]:
    """The packer of ``record``'s fields ``names``, their run checked once (for the chunks of
    one encoder): ``pack(values, **others)`` gives (N, dwords) uint32 records, the fields
    ``names`` from the columns of ``values`` (N, k) floats, the other fields through
    ``record.pack(**others)``.

    A run of equal fields is encoded in one call and laid into whole DWORDs, in place of one
    shift-and-or per field over every record.
    """
    start, kind = field_run(record, names)

    def pack(values: np.ndarray, **others) -> np.ndarray:
        n, k = values.shape
        if k != len(names):
            raise ValueError(f"{record.name}: {k} value columns for {len(names)} fields")
        out = record.pack(n, **others)
        if kind == F24:
            run = f24_stream(values)
        else:
            run = np.ascontiguousarray(values, dtype=np.float32).view(np.uint32)
        out[:, start:start + run.shape[1]] |= run
        return out
    return pack


def triangle_records(tris: TriangleSet, record=TRIANGLE) -> np.ndarray:
    """(N, 8) uint32 triangle records (``record=TRIANGLE_F32``: (N, 10), the f32 format)."""
    pack = run_packer(record, TRI_COEFFICIENTS)

    def encode(rows: slice) -> np.ndarray:
        coef, k = wald_coefficients(tris.vertices[rows])
        return pack(coef.astype(np.float32), axis=k, **_flag_values(tris, rows))
    return _by_chunks(len(tris), record, encode)


def triangle_records_f32(tris: TriangleSet) -> np.ndarray:
    """(N, 10) uint32 triangle_f32 records: the Wald coefficients as float32."""
    return triangle_records(tris, TRIANGLE_F32)


def _info_values(tris: TriangleSet, rows: slice) -> np.ndarray:
    """(R, 16) float32 columns in INFO_VALUES order: normals n{i}_{xyz}, u{i} v{i}, base_lod."""
    nrm, uv = tris.normals[rows], tris.uvs[rows]
    cols = {f"n{i}_{c}": nrm[:, i, j] for i in range(3) for j, c in enumerate("xyz")}
    cols.update({f"{c}{i}": uv[:, i, j] for i in range(3) for j, c in enumerate("uv")})
    cols["base_lod"] = tris.base_lod[rows]
    out = np.empty((len(nrm), len(INFO_VALUES)), dtype=np.float32)
    for j, name in enumerate(INFO_VALUES):
        out[:, j] = cols[name]
    return out


def primitive_info_records(tris: TriangleSet) -> np.ndarray:
    """(N, 16) uint32 primitive info records."""
    pack = run_packer(PRIMITIVE_INFO, INFO_VALUES)
    return _by_chunks(len(tris), PRIMITIVE_INFO,
                      lambda rows: pack(_info_values(tris, rows), **_flag_values(tris, rows)))


def primitive_info_records_f32(tris: TriangleSet) -> np.ndarray:
    """(N, 16) uint32 primitive_info_f32 records (normals, uv, LOD base as float32)."""
    pack = run_packer(PRIMITIVE_INFO_F32, INFO_VALUES)
    return _by_chunks(len(tris), PRIMITIVE_INFO_F32, lambda rows: pack(_info_values(tris, rows)))


def group_records_f32(lo: np.ndarray, hi: np.ndarray, roots: np.ndarray) -> np.ndarray:
    """(G, 10) uint32 group_box_f32 records of boxes lo/hi (G, 3) and root node indices."""
    lo = np.asarray(lo, dtype=np.float32)
    hi = np.asarray(hi, dtype=np.float32)
    return GROUP_BOX_F32.pack(len(lo), min_x=lo[:, 0], min_y=lo[:, 1], min_z=lo[:, 2],
                              max_x=hi[:, 0], max_y=hi[:, 1], max_z=hi[:, 2],
                              root=np.asarray(roots, dtype=np.uint32))


def transmit_values(m: Material) -> np.ndarray:
    """Shadow transmittance per channel (HARDWARE 4.6): t for grey, t^(5 - 4 d) otherwise
    (d: ``m.transmit_diffuse`` when set, else the diffuse colour)."""
    t = float(m.transmittance)
    d = np.asarray(m.diffuse if m.transmit_diffuse is None else m.transmit_diffuse, dtype=np.float64)
    if t <= 0:
        return np.zeros(3)
    if d[0] == d[1] == d[2]:
        return np.full(3, t)
    return t ** (5.0 - 4.0 * d)


def transmit_records(materials: dict[int, Material]) -> np.ndarray:
    """(512, 2) uint32 transmit records; names absent from ``materials`` are opaque."""
    vals = np.zeros((512, 3))
    for i, m in materials.items():
        vals[i] = transmit_values(m)
    h = f16_encode_array(vals).astype(np.uint32)
    return TRANSMIT.pack(512, r=h[:, 0], g=h[:, 1], b=h[:, 2])


def material_values(m: Material) -> dict[str, float]:
    """The f24 fields of a MATERIAL slot as floats (refraction_index is 1 / eta)."""
    eta = float(m.refraction_index)
    vals = {f"{p}_{c}": getattr(m, p)[i] for p in ("ambient", "diffuse", "specular")
            for i, c in enumerate("rgb")}
    vals.update(specular_level=m.specular_level, specular_exponent=m.shininess,
                reflectance=m.reflectance, transmittance=m.transmittance,
                refraction_index=0.0 if eta == 0 else 1.0 / eta)
    return vals


def material_block(m: Material) -> np.ndarray:
    words = MATERIAL.pack(material_values(m))
    words[MATERIAL.field("texture_enable").word] = m.texture
    words[MATERIAL.field("normal_enable").word] = m.normal_map
    return words


def _cos_cone(deg: float) -> float:
    return -1.0 if deg >= 180.0 else math.cos(math.radians(deg))


def light_block(light: Light) -> np.ndarray:
    return LIGHT.pack(light_values(light))


def light_values(light: Light) -> dict[str, float | int]:
    """The fields of a LIGHT slot (floats for the f24 ones, ints for type and atten_enable)."""
    vals = {}
    for p in ("position", "direction"):
        vals.update({f"{p}_{c}": getattr(light, p)[i] for i, c in enumerate("xyz")})
    for p in ("ambient", "diffuse", "specular"):
        vals.update({f"{p}_{c}": getattr(light, p)[i] for i, c in enumerate("rgb")})
    if light.type == SPOT:
        vals.update(cos_in=_cos_cone(light.inner_cone), cos_out=_cos_cone(light.outer_cone),
                    falloff=light.falloff)
    if light.attenuation is not None:
        w = light.attenuation
        vals.update(atten_w0=w[0], atten_w1=w[1], atten_w2=w[2], atten_enable=1,
                    atten_start=light.atten_start, atten_end=light.atten_end)
    vals["type"] = light.type
    if light.type == DIRECTIONAL and light.direction_as_given:
        d = np.asarray(light.direction, dtype=np.float64)
        ln = np.linalg.norm(d)
        vals.update({f"direction_{c}": d[i] / ln if ln > 0 else 0.0 for i, c in enumerate("xyz")})
    elif light.type == DIRECTIONAL:
        d = np.asarray(light.position[:3], dtype=np.float64)
        ln = np.linalg.norm(d)
        # GL: a w = 0 position is the direction *towards* the light; the hardware wants the
        # direction the light travels, and a reference point behind the whole scene.
        dirn = -d / ln if ln > 0 else np.zeros(3)
        vals.update({f"direction_{c}": dirn[i] for i, c in enumerate("xyz")})
        vals.update({f"position_{c}": d[i] / ln * 1e6 if ln > 0 else 0.0 for i, c in enumerate("xyz")})
    return vals


def camera_basis(cam: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal (right, up, backward) as gluLookAt makes them; with ``cam.up_as_given``
    the up vector is ``cam.up`` normalised, as the vendor's rcuLookAt leaves it."""
    eye = np.asarray(cam.eye, dtype=np.float64)
    back = eye - np.asarray(cam.center, dtype=np.float64)
    nb = np.linalg.norm(back)
    if nb == 0:
        raise ValueError(f"camera eye {cam.eye} equals center {cam.center}: no view direction")
    back /= nb
    right = np.cross(np.asarray(cam.up, dtype=np.float64), back)
    nr = np.linalg.norm(right)
    if nr == 0:
        raise ValueError(f"camera up {cam.up} is parallel to the view direction")
    right /= nr
    if cam.up_as_given:
        up = np.asarray(cam.up, dtype=np.float64)
        return right, up / np.linalg.norm(up), back
    up = np.cross(back, right)
    return right, up, back


def camera_option_values(cam: Camera) -> dict[str, float]:
    """OPTION camera fields; basis1 = -up so that row 0 is the top of the image."""
    right, up, back = camera_basis(cam)
    vals = {f"eye_{c}": cam.eye[i] for i, c in enumerate("xyz")}
    for name, vec in (("basis0", right), ("basis1", -up), ("basis2", back)):
        vals.update({f"{name}_{c}": vec[i] for i, c in enumerate("xyz")})
    vals["distance"] = cam.near
    return vals


def pixel_geometry(cam: Camera, width: int, height: int) -> dict[str, float]:
    """CONTROL pixel size and start so that rays pass through pixel centres (through the
    corners with ``cam.through_corners``, as the vendor's driver programs them)."""
    psx = cam.view_width / width
    psy = cam.view_height / height
    half = 0.0 if cam.through_corners else 0.5
    return dict(pixel_size_x=psx, pixel_size_y=psy,
                start_x=-cam.view_width / 2 + half * psx, start_y=-cam.view_height / 2 + half * psy)


def option_words(cam: Camera, opts, light_count: int) -> np.ndarray:
    vals = camera_option_values(cam)
    vals.update(shadow=int(opts.shadow), color_shadow=int(opts.color_shadow), lod=int(opts.lod),
                normal_map=1, light_number=light_count,
                ray_bounce=max(0, min(14, int(opts.ray_bounce))),
                threshold_weight=opts.threshold_weight,
                super_sampling=int(opts.super_sampling), adaptive_render=int(opts.adaptive_render),
                adaptive_size=max(0, min(63, int(opts.adaptive_size))))
    return OPTION.pack(vals)


def frame_values(cam: Camera, opts, width: int, height: int, box_min, box_max,
                 min_dist: float) -> dict[str, float]:
    """Every FRAME_F32 value: the f24 fields of OPTION, CONTROL and AST the driver writes."""
    vals = {k: 0.0 for k in FRAME_F32_VALUES}
    vals.update(camera_option_values(cam))
    vals.update(pixel_geometry(cam, width, height))
    bg = opts.background
    vals.update(background_r=bg[0], background_g=bg[1], background_b=bg[2],
                threshold_weight=opts.threshold_weight, min_dist=min_dist)
    vals.update({f"min_{c}": float(box_min[i]) for i, c in enumerate("xyz")})
    vals.update({f"max_{c}": float(box_max[i]) for i, c in enumerate("xyz")})
    return vals


def f32_state_block(frame: dict[str, float], lights: list[Light],
                    materials: dict[int, Material]) -> np.ndarray:
    """The f32 state block (F32_STATE_BYTES bytes as uint32 words): frame, lights, materials."""
    out = np.zeros(F32_STATE_BYTES // 4, dtype=np.uint32)
    f = FRAME_F32.pack(1, **{k: np.float32(frame[k]) for k in FRAME_F32_VALUES})
    out[F32_STATE_FRAME // 4:F32_STATE_FRAME // 4 + FRAME_F32.dwords] = f[0]
    if lights:
        lv = [light_values(li) for li in lights[:8]]
        rec = LIGHT_F32.pack(len(lv), **{k: np.array([v.get(k, 0.0) for v in lv], dtype=np.float32)
                                         for k in LIGHT_F32_VALUES})
        s = F32_STATE_LIGHTS // 4
        out[s:s + rec.size] = rec.reshape(-1)
    names = sorted(n for n in materials if 0 <= n < MATERIAL_COUNT)
    if names:
        rows = []
        for n in names:
            v = material_values(materials[n])
            t = transmit_values(materials[n])
            v.update(transmit_r=t[0], transmit_g=t[1], transmit_b=t[2])
            rows.append(v)
        rec = MATERIAL_F32.pack(len(rows), **{k: np.array([r[k] for r in rows], dtype=np.float32)
                                              for k in MATERIAL_F32_VALUES})
        mat = out[F32_STATE_MATERIALS // 4:].reshape(MATERIAL_COUNT, MATERIAL_F32.dwords)
        mat[np.array(names)] = rec
    return out
