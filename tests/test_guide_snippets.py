"""Every ```python block of docs/guide.md runs, in order, in one namespace (as the guide says
at its top), and every frame it renders shows something.

After each block, every RGB image it left in the namespace (a new or changed (H, W, 3) uint8
array, or a list of them) must not be blank: at least MIN_SHARE of its pixels differ from
its most common colour (the background) by more than STEP.
The PNG files the guide writes are checked the same way, and its links must stay inside the
repository (a user's clone has nothing beside it).
"""
from __future__ import annotations

import os
import re

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GUIDE = os.path.join(ROOT, "docs", "guide.md")
MIN_SHARE = 0.02     # of the pixels: something covers at least this much of a frame
STEP = 8             # a channel difference that counts as "different from the background"


def python_blocks() -> list[tuple[int, str]]:
    """(line of the opening fence, code) of every ```python block, in order."""
    text = open(GUIDE, encoding="utf-8").read()
    out = []
    for m in re.finditer(r"^```python\n(.*?)^```", text, re.S | re.M):
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1)))
    return out


def blank_reason(image: np.ndarray) -> str | None:
    """None when ``image`` shows something, else why it does not."""
    px = image.reshape(-1, 3).astype(np.int16)
    colours, counts = np.unique(px, axis=0, return_counts=True)
    background = colours[np.argmax(counts)]
    share = float((np.abs(px - background).max(axis=1) > STEP).mean())
    if share < MIN_SHARE:
        return f"only {100 * share:.2f}% of the pixels differ from the background {background}"
    return None


def rgb_images(value) -> list[np.ndarray]:
    items = value if isinstance(value, (list, tuple)) else [value]
    return [v for v in items if isinstance(v, np.ndarray) and v.dtype == np.uint8
            and v.ndim == 3 and v.shape[2] == 3]


def test_guide_has_blocks():
    blocks = python_blocks()
    assert len(blocks) >= 10
    assert all(code.strip() for _, code in blocks)


def test_guide_links_stay_in_the_repository():
    text = open(GUIDE, encoding="utf-8").read()
    assert "shared/" not in text and "spec/" not in text
    for target in re.findall(r"\]\(([^)#]+)\)", text):
        assert not re.match(r"[a-z]+://", target), f"{target}: the guide links outside"
        assert os.path.exists(os.path.join(ROOT, "docs", target)), f"{target}: no such file"


@pytest.mark.slow
def test_guide_snippets_run_and_render(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("RC_DEVICE", raising=False)
    monkeypatch.delenv("RC_PRECISION", raising=False)
    ns: dict = {"__name__": "guide"}
    seen: dict[str, list[np.ndarray]] = {}
    checked = 0
    try:
        for line, code in python_blocks():
            where = f"docs/guide.md, the block at line {line}"
            exec(compile(code, where, "exec"), ns)  # noqa: S102 (the guide's own code)
            for name, value in list(ns.items()):
                images = rgb_images(value)
                if not images or name.startswith("_"):
                    continue
                before = seen.get(name)
                if before is not None and len(before) == len(images) and all(
                        a.shape == b.shape and np.array_equal(a, b)
                        for a, b in zip(before, images, strict=True)):
                    continue
                for img in images:
                    why = blank_reason(img)
                    assert why is None, f"{where}: {name} is blank: {why}"
                    checked += 1
                seen[name] = [img.copy() for img in images]
    finally:
        ctx = ns.get("ctx")
        if ctx is not None:
            ctx.close()
    assert checked >= 8, f"only {checked} frames checked"
    from PIL import Image
    pngs = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.png"))
    assert len(pngs) >= 5, pngs
    for p in pngs:
        why = blank_reason(np.asarray(Image.open(tmp_path / p).convert("RGB")))
        assert why is None, f"{p} is blank: {why}"


@pytest.mark.parametrize("image, blank", [
    (np.zeros((20, 30, 3), np.uint8), True),
    (np.dstack([np.tile(np.arange(30, dtype=np.uint8) * 8, (20, 1))] * 3), False),
])
def test_blank_detector(image, blank):
    assert (blank_reason(image) is not None) == blank
