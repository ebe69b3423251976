"""Which pipeline units a frame uses (SIMX.units_used, DESIGN 6).

The frame runs the top level when there are several trees, the texture unit when a used
material enables a texture, shadow rays when OPTION.shadow is on and some light and some
used material have a diffuse or specular term, secondary rays when ray_bounce > 0 and a
used material reflects or transmits or a used texture has a transparent (alpha 0) texel.
Why: a unit left out costs nothing in the frame (the texture unit is compiled out, the
others are switched off), and the image is the same as with every unit on.
"""
from __future__ import annotations

import numpy as np

from rchal.spec.registers import UNIT_SECONDARY, UNIT_SHADOW, UNIT_TEXTURE, UNIT_TOP_LEVEL
from .abi import L_DIFF, L_SPEC, M_DIFF, M_LEVEL, M_REFL, M_SPEC, M_TRANS, SLOT_DIFFUSE, TT_ENABLE


class UnitSelector:
    """Chooses the SIMX_UNITS bits of a frame; remembers the last texel atlas it scanned."""

    def __init__(self) -> None:
        self._alpha0: tuple[np.ndarray, bool] | None = None

    def units(self, groups: np.ndarray, used: np.ndarray, materials: np.ndarray,
              lights: np.ndarray, tex_table: np.ndarray, tex_data: np.ndarray, opt: dict) -> int:
        """The SIMX_UNITS bits: ``groups`` the frame's group rows, ``used`` its used material
        names, ``materials``/``lights`` the shading tables, ``tex_table``/``tex_data`` the
        texture tables, ``opt`` the unpacked OPTION block."""
        mats = materials[used]
        top = groups.shape[0] > 1
        texture = bool(used.size) and bool(tex_table[used, :, TT_ENABLE].any())
        lit = bool((lights[:, L_DIFF:L_DIFF + 3] != 0).any()
                   or (lights[:, L_SPEC:L_SPEC + 3] != 0).any())
        shaded = texture or bool((mats[:, M_DIFF:M_DIFF + 3] != 0).any()) or bool(
            ((mats[:, M_LEVEL] > 0)[:, None] & (mats[:, M_SPEC:M_SPEC + 3] != 0)).any())
        shadow = bool(opt["shadow"]) and lit and shaded
        secondary = int(opt["ray_bounce"]) > 0 and (
            bool((mats[:, M_REFL] != 0).any() or (mats[:, M_TRANS] != 0).any())
            or (bool(used.size) and bool(tex_table[used, SLOT_DIFFUSE, TT_ENABLE].any())
                and self._has_alpha0(tex_data)))
        return (UNIT_TOP_LEVEL * top | UNIT_TEXTURE * texture | UNIT_SHADOW * shadow
                | UNIT_SECONDARY * secondary)

    def _has_alpha0(self, tex_data: np.ndarray) -> bool:
        """Whether the frame's texel atlas holds a transparent texel (a pass-through ray)."""
        if self._alpha0 is None or self._alpha0[0] is not tex_data:
            self._alpha0 = (tex_data, bool((tex_data[:, 3] == 0).any()))
        return self._alpha0[1]
