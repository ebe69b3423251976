"""The Programming Guide's programs in Python, one module per example of the guide.

``EXAMPLES`` lists them in the guide's order; each module has a ``Tutorial`` class (an
``rcapi.RCFramework``) and runs with ``python -m examples.<name>``. ``examples.demo``
renders them all (``make demo``), ``examples.make_golden`` regenerates the golden images
of ``tests/test_golden_examples.py``. ``examples.assets`` makes their meshes and textures.
"""
from __future__ import annotations

import importlib

EXAMPLES = (
    "guide_2_5_frustum_fov",
    "guide_2_5_frustum_values",
    "guide_2_5_viewpoint",
    "guide_3_2_translate",
    "guide_3_2_rotate",
    "guide_3_2_scale",
    "guide_3_2_mixed_rotate_translate",
    "guide_3_2_mixed_translate_rotate",
    "guide_4_2_light_rotation",
    "guide_6_5_phong",
    "guide_6_5_reflection",
    "guide_6_5_refraction",
    "guide_9_4_cornell_box",
    "guide_b_cube_indexed",
    "guide_b_cube_sequential",
    "guide_c_earth",
)


def example_class(name: str):
    """The RCFramework subclass of example ``name`` (a name of EXAMPLES)."""
    if name not in EXAMPLES:
        raise KeyError(f"unknown example {name!r}; the examples are: {', '.join(EXAMPLES)}")
    return importlib.import_module(f"{__name__}.{name}").Tutorial
