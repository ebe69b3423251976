"""The golden streams: every guide example captured at 64x48 (3 frames) into golden/, and
the framebuffers each stream renders in every precision variant of the device model.

    make golden-streams          # or: python tests/streams/golden_streams.py [NAME ...]
    python tests/streams/golden_streams.py --framebuffers [NAME ...]   # keep the streams

Regenerate only when a change of the driver's stream (or of the device model's arithmetic)
is intended, and look at the diff first (``rcstream diff OLD NEW``). ``test_golden.py``
captures each example again and requires the same decoded stream, and replays each golden
stream in every variant against ``NAME.npz``: one compressed array ``VARIANT`` of shape
(frames, 48, 64, 3) uint8 per variant of ``rchal.spec.registers.VARIANTS``.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).parent / "golden"
SIZE = (64, 48)


def capture(name: str, path: Path) -> None:
    """Run example ``name`` in test mode at SIZE with its stream captured into ``path``."""
    from examples import example_class
    os.environ["RC_CAPTURE"] = str(path)
    try:
        example_class(name)(width=SIZE[0], height=SIZE[1]).run(out_dir=None, keep_images=False,
                                                               log=lambda msg: None)
    finally:
        del os.environ["RC_CAPTURE"]


def render(stream: Path, precision: str) -> np.ndarray:
    """The framebuffers of every complete frame of ``stream`` replayed on inproc:// in ``precision``."""
    from rchal.capture.reader import StreamReader
    from rcstream.replay import replay
    frames = [r.framebuffer for r in replay(StreamReader(stream), "inproc://", precision) if r.complete]
    if not frames or any(f is None for f in frames):
        raise ValueError(f"{stream}: no frames, or a complete frame without a framebuffer")
    return np.stack(frames)


def framebuffers(name: str) -> Path:
    """Write golden/NAME.npz: the framebuffers of golden/NAME.rcs in every variant."""
    from rchal.spec.registers import VARIANTS
    out = GOLDEN / f"{name}.npz"
    np.savez_compressed(out, **{v: render(GOLDEN / f"{name}.rcs", v) for v in VARIANTS})
    return out


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from examples import EXAMPLES
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    GOLDEN.mkdir(exist_ok=True)
    for name in args or EXAMPLES:
        if "--framebuffers" not in sys.argv:
            capture(name, GOLDEN / f"{name}.rcs")
            print(f"{GOLDEN / name}.rcs: {(GOLDEN / f'{name}.rcs').stat().st_size} bytes")
        print(f"{framebuffers(name)}: {(GOLDEN / f'{name}.npz').stat().st_size} bytes", flush=True)
