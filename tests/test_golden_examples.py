"""Every example of the guide against its golden image (frame 0 at 200x120, default device).

Tolerances: PSNR >= 40 dB and at most 0.5% of the pixels with a channel off by more than
8/255. The goldens are regenerated only by ``python -m examples.make_golden`` (after the
new images have been looked at), never by this test; a missing golden fails.
"""
import numpy as np
import pytest
from PIL import Image

from examples import EXAMPLES
from examples.make_golden import GOLDEN_SIZE, compare, golden_path, render_golden

MIN_PSNR = 40.0
MAX_OFF = 0.005
REGENERATE = "python -m examples.make_golden --only {name}"


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_matches_its_golden_image(name):
    path = golden_path(name)
    if not path.exists():
        pytest.fail(f"golden image {path} is missing: render it with `{REGENERATE.format(name=name)}`, "
                    "look at it, and commit it")
    golden = np.asarray(Image.open(path).convert("RGB"))
    assert golden.shape == (GOLDEN_SIZE[1], GOLDEN_SIZE[0], 3), f"{path}: shape {golden.shape}"
    image = render_golden(name)
    psnr, off = compare(image, golden)
    if psnr < MIN_PSNR or off > MAX_OFF:
        out = path.parents[2] / "out" / "golden-failures"
        out.mkdir(parents=True, exist_ok=True)
        Image.fromarray(image).save(out / f"{name}.png")
        pytest.fail(f"{name}: PSNR {psnr:.1f} dB (>= {MIN_PSNR} wanted), {100 * off:.2f}% of the "
                    f"pixels off by more than 8/255 (<= {100 * MAX_OFF}% wanted); the render is "
                    f"in {out / (name + '.png')}; if the change is right, "
                    f"`{REGENERATE.format(name=name)}`")


def test_every_golden_belongs_to_an_example():
    stray = sorted(p.stem for p in golden_path("x").parent.glob("*.png") if p.stem not in EXAMPLES)
    assert not stray, f"golden images without an example: {stray}"
