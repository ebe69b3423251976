"""The golden streams: every guide example captured at 64x48 (3 frames) into golden/.

    make golden-streams          # or: python tests/streams/golden_streams.py [NAME ...]

Regenerate only when a change of the driver's stream is intended, and look at the diff
first (``rcstream diff OLD NEW``). ``test_golden.py`` captures each example again and
requires the same decoded stream, and replays each golden stream on the device.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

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


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from examples import EXAMPLES
    GOLDEN.mkdir(exist_ok=True)
    for name in sys.argv[1:] or EXAMPLES:
        capture(name, GOLDEN / f"{name}.rcs")
        print(f"{GOLDEN / name}.rcs: {(GOLDEN / f'{name}.rcs').stat().st_size} bytes")
