"""The README's 15-line API example runs and draws the translated yellow triangle."""
import pathlib
import re

import numpy as np

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_renders():
    code = re.search(r"## The API in 15 lines\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert len(code.strip().splitlines()) <= 20
    ns: dict = {}
    from rcapi import Context
    with Context(800, 480):
        exec(compile(code, str(README), "exec"), ns)
    image = ns["image"]
    assert image.shape == (480, 800, 3)
    # triangle (0,1)(-1,-1)(1,-1) moved by (1, 1), seen from z = 4 with a 60 degree view:
    # its centroid (1, 1/3 + 1) projects to x = 400 + 1 / (4 tan 30) * 240, y = 240 - 4/3 / ...
    f = 240 / np.tan(np.radians(30))
    cx, cy = 400 + f * 1 / 4, 240 - f * (4 / 3) / 4
    assert tuple(image[int(cy), int(cx)]) == (255, 255, 0)
    assert tuple(image[400, 100]) == (186, 51, 58)   # clear colour (0.73, 0.2, 0.23) * 256
