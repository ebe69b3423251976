"""The golden streams (golden.py): today's driver sends the same decoded stream, and each
golden stream replays on the device with every recorded read (framebuffers included) equal."""
from __future__ import annotations

import pytest

from golden import GOLDEN, capture
from rchal.capture.reader import StreamReader
from rcstream.diff import diff
from rcstream.replay import replay

NAMES = sorted(p.stem for p in GOLDEN.glob("*.rcs"))


def test_every_example_has_a_golden_stream():
    from examples import EXAMPLES
    assert NAMES == sorted(EXAMPLES), "run make golden-streams"


@pytest.mark.parametrize("name", NAMES)
def test_driver_sends_the_golden_stream(name, tmp_path):
    now = tmp_path / f"{name}.rcs"
    capture(name, now)
    for fd in diff(StreamReader(GOLDEN / f"{name}.rcs"), StreamReader(now)):
        assert fd.same, (f"{name} frame {fd.number}: " + (f"only in {fd.only}" if fd.only else
                         f"{len(fd.differences)} differ; first: {fd.differences[0].text()}"))


@pytest.mark.parametrize("name", NAMES)
def test_golden_stream_replays_identically(name):
    results = list(replay(StreamReader(GOLDEN / f"{name}.rcs"), "inproc://"))
    assert sum(r.complete for r in results) == 3
    for r in results:
        assert not r.mismatches, f"{name}: {r.mismatches[0].text()}"
