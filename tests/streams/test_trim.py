"""trim: the trimmed stream replays alone to the framebuffers of the frames it keeps."""
from __future__ import annotations

import numpy as np
import pytest

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rcstream.cli import main
from rcstream.replay import replay
from rcstream.select import parse
from rcstream.trim import TRIM_LABEL, trim


@pytest.mark.parametrize("sel", ["2", "1-2", "0,2"])
def test_trimmed_frames_replay_to_the_same_framebuffers(captured, tmp_path, sel):
    path, images = captured
    out = tmp_path / "trimmed.rcs"
    kept = trim(StreamReader(path), parse(sel), out)["frames"]
    reader = StreamReader(out)
    assert reader.header["trimmed_frames"] == kept
    first = next(reader.records())
    if kept[0] > 0:   # the state the first kept frame needs comes first
        assert first.label == TRIM_LABEL and first.kind == fmt.REG_WRITE
    results = list(replay(StreamReader(out), "inproc://"))
    assert len(results) == len(kept)
    for res, k in zip(results, kept):
        assert res.mismatches == [] and res.complete
        np.testing.assert_array_equal(res.framebuffer, images[k])


def test_trim_cli(captured, tmp_path, capsys):
    path, _ = captured
    assert main(["trim", str(path), "--frames", "last", "-o", str(tmp_path / "t.rcs")]) == 0
    assert main(["info", str(tmp_path / "t.rcs")]) == 0
    assert "frames  1 (1 complete)" in capsys.readouterr().out
    assert main(["trim", str(path), "--frames", "7", "-o", str(tmp_path / "u.rcs")]) == 2
