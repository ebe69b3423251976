"""What a driver user hands the driver kit: triangles, materials, lights, camera, options.

These are plain host-side descriptions in world space; ``rcddk.encode`` turns them into the
hardware's records and register blocks. rcapi fills them from API state, and a driver
developer can fill them by hand (docs/ddk.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np

from rchal.spec.numformats import F24_MAX, F24_MIN_POSITIVE, f24_decode, f24_encode

FLAG_TRANSMITTANCE_SHADOW, FLAG_TEXTURE_ONLY, FLAG_TEXTURE_ALPHA_SHADOW = 1, 2, 4


class TriangleSet:
    """N world-space triangles with their per-vertex attributes.

    vertices (N, 3, 3); normals (N, 3, 3) or None for face normals; uvs (N, 3, 2) or None;
    material (N,) material names 0..511; flags (N,) FLAG_* bits; base_lod (N,) or None (1.0).
    Every attribute is an array once constructed: None takes its default.
    """

    def __init__(self, vertices: np.ndarray, material: np.ndarray | int | None = None,
                 normals: np.ndarray | None = None, uvs: np.ndarray | None = None,
                 flags: np.ndarray | int | None = None,
                 base_lod: np.ndarray | float | None = None) -> None:
        v = np.asarray(vertices, dtype=np.float32)
        if v.ndim != 3 or v.shape[1:] != (3, 3):
            raise ValueError(f"vertices of shape {v.shape}: expected (N, 3, 3)")
        self.vertices: np.ndarray = np.ascontiguousarray(v)
        n = len(v)
        self.material: np.ndarray = self._per_tri(material, n, np.uint32, "material", 0)
        if np.any(self.material > 511):
            raise ValueError(f"material name {int(self.material.max())}: expected 0..511")
        self.flags: np.ndarray = self._per_tri(flags, n, np.uint32, "flags", 0)
        self.base_lod: np.ndarray = self._per_tri(base_lod, n, np.float32, "base_lod", 1.0)
        if normals is None:
            normals = np.repeat(face_normals(self.vertices)[:, None, :], 3, axis=1)
        self.normals: np.ndarray = self._attr(normals, (n, 3, 3), "normals")
        self.uvs: np.ndarray = self._attr(np.zeros((n, 3, 2)) if uvs is None else uvs, (n, 3, 2), "uvs")

    @staticmethod
    def _per_tri(a, n, dtype, name, default):
        if a is None:
            return np.full(n, default, dtype=dtype)
        a = np.asarray(a)
        if a.ndim == 0:
            a = np.full(n, a)
        if a.shape != (n,):
            raise ValueError(f"{name} of shape {a.shape}: expected ({n},)")
        if dtype is np.uint32 and a.size and a.min() < 0:
            raise ValueError(f"{name} value {int(a.min())}: expected a non-negative integer")
        return np.ascontiguousarray(a.astype(dtype))

    @staticmethod
    def _attr(a, shape, name):
        a = np.asarray(a, dtype=np.float32)
        if a.shape != shape:
            raise ValueError(f"{name} of shape {a.shape}: expected {shape}")
        return np.ascontiguousarray(a)

    def __len__(self) -> int:
        return len(self.vertices)

    @staticmethod
    def concat(sets: list["TriangleSet"]) -> "TriangleSet":
        sets = [s for s in sets if len(s)]
        if not sets:
            return TriangleSet(np.zeros((0, 3, 3), np.float32))
        return TriangleSet(*(np.concatenate([getattr(s, k) for s in sets]) for k in
                             ("vertices", "material", "normals", "uvs", "flags", "base_lod")))


def face_normals(vertices: np.ndarray) -> np.ndarray:
    """Unit normals (v1 - v0) x (v2 - v0); zero for degenerate triangles."""
    v = np.asarray(vertices, dtype=np.float64)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, ln, out=np.zeros_like(n), where=ln > 0).astype(np.float32)


@dataclass
class Material:
    """A material slot (HARDWARE 2.8); refraction_index is eta (the driver sends 1/eta)."""

    ambient: tuple[float, float, float] = (0.2, 0.2, 0.2)
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    specular_level: float = 0.0
    shininess: float = 0.0
    reflectance: float = 0.0
    transmittance: float = 0.0
    refraction_index: float = 1.0
    texture: int = 0x0C000000
    normal_map: int = 0x0C000000
    transmit_diffuse: tuple[float, float, float] | None = None
    """The diffuse colour the shadow-transmit record is computed from when it is not
    ``diffuse`` (the vendor's stale copy after RC_AMBIENT_AND_DIFFUSE); None: ``diffuse``."""


POINT, DIRECTIONAL, SPOT = 0, 1, 2


@dataclass
class Light:
    """A light in world space (HARDWARE 2.7). Cones are half-angles in degrees."""

    type: int = POINT
    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    direction: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ambient: tuple[float, float, float] = (0.0, 0.0, 0.0)
    diffuse: tuple[float, float, float] = (1.0, 1.0, 1.0)
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inner_cone: float = 180.0
    outer_cone: float = 180.0
    falloff: float = 0.0
    attenuation: tuple[float, float, float] | None = None
    atten_start: float = 0.0
    atten_end: float = 0.0
    direction_as_given: bool = False
    """DIRECTIONAL only. False (GL): ``position`` is the direction towards the light, and the
    driver programs the direction the light travels and a reference point behind the scene
    from it. True (the vendor's convention): the direction register is ``direction``
    normalised (zero stays zero) and the position register ``position``, a plane behind
    which nothing is lit (ALGORITHMS.md 6.2)."""


DEFAULT_LIGHT = Light(POINT, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.1, 0.1, 0.1),
                      (0.0, 0.0, 0.0))
"""The light the device sees when lighting is off or no light is enabled (DESIGN 5)."""


@dataclass
class Camera:
    """Look-at and a symmetric frustum: the hardware has no projection matrix."""

    eye: tuple[float, float, float] = (0.0, 0.0, 0.0)
    center: tuple[float, float, float] = (0.0, 0.0, -1.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    near: float = 1.0
    view_width: float = 1.104569600  # image-plane extents at ``near`` (vendor initial state)
    view_height: float = 0.828427200
    through_corners: bool = False
    """Rays through pixel corners (the vendor's CONTROL.start), not through pixel centres."""
    up_as_given: bool = False
    """basis1 is ``up`` normalised (the vendor's rcuLookAt, skewed when ``up`` is not
    perpendicular to the view), not made orthonormal as gluLookAt does."""


MIN_DIST_DEFAULT = 2.0 ** -15
"""The minimum hit distance the vendor's DDK programs at creation (AST.min_dist 0x300000)."""
MIN_DIST_RANGE = (F24_MIN_POSITIVE, F24_MAX)
"""The distances AST.min_dist can hold: the positive f24 range."""
F24_EXPONENT_BITS = 0x7F0000


def min_dist_word(d: float) -> int:
    """The AST.min_dist word for a minimum hit distance ``d``.

    The register's header says only the exponent field (bits 22:16) counts, so the word
    keeps the exponent alone: ``d`` rounded down to a power of two. ``d`` must be a finite
    number in the f24 range [2^-62, F24_MAX]."""
    if not (math.isfinite(d) and MIN_DIST_RANGE[0] <= d <= MIN_DIST_RANGE[1]):
        raise ValueError(f"min_dist {d}: expected a finite distance in the f24 range "
                         f"[2^-62, {F24_MAX:g}]")
    return f24_encode(d) & F24_EXPONENT_BITS


def programmed_min_dist(d: float) -> float:
    """The minimum hit distance the device uses for ``d``: the power of two that
    ``min_dist_word`` keeps."""
    return f24_decode(min_dist_word(d))


@dataclass
class Options:
    """Render options (OPTION register; ``min_dist`` goes to AST.min_dist, rounded down to a
    power of two by ``min_dist_word``)."""

    shadow: bool = True
    color_shadow: bool = True
    lod: bool = True
    ray_bounce: int = 10
    threshold_weight: float = 0.0
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)
    super_sampling: bool = False
    adaptive_render: bool = False
    adaptive_size: int = 0
    min_dist: float = MIN_DIST_DEFAULT
    extra: dict = field(default_factory=dict)
