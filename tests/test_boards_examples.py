"""Every guide example, in every precision variant, renders the same image on 2, 3 and 4
in-process boards as on one, to the bit (HARDWARE.md 8 with the model's SIMX.first_row; the
vendor's f24 start.y is bounded in tests/rcddk/test_boards_driver.py).

Size 64 x 100: 100 lines are padded to 112, seven blocks, so the splits are uneven
([3, 4], [2, 2, 3], [1, 1, 1, 4]) and the last band's padding is rendered and cropped; two
frames, so the second renders on the rebalanced split (and the examples' animation moves).
"""
from __future__ import annotations

import numpy as np
import pytest

from examples import EXAMPLES, example_class

SIZE = (64, 100)
FRAMES = 2
VARIANTS = ("f24", "f24x", "f32", "f64")


def images(name: str, variant: str, boards: int) -> list[np.ndarray]:
    url = f"inproc://?precision={variant}&memory_mib=48"
    app = example_class(name)(width=SIZE[0], height=SIZE[1])
    log = app.run(frames=FRAMES, out_dir=None, device=",".join([url] * boards), log=lambda msg: None,
                  compile_line=False)
    return [f.image for f in log.frames]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", EXAMPLES)
def test_every_example_is_the_one_boards_image_on_2_3_and_4_boards(name: str, variant: str) -> None:
    one = images(name, variant, 1)
    for boards in (2, 3, 4):
        many = images(name, variant, boards)
        for k, (a, b) in enumerate(zip(one, many)):
            assert a.shape == b.shape == (SIZE[1], SIZE[0], 3)
            assert np.array_equal(a, b), f"{name} {variant} frame {k} on {boards} boards: " \
                f"{int((a != b).any(-1).sum())} pixels differ"
