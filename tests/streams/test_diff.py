"""diff: identical streams are the same; one changed material is found with its call."""
from __future__ import annotations

import json

from . import stream_scene as scene
from rchal.capture.reader import StreamReader
from rcstream.cli import main
from rcstream.diff import diff


def test_same_stream_is_same(captured, tmp_path, capsys):
    path, _ = captured
    other = tmp_path / "again.rcs"
    scene.capture(str(other), 3)
    assert all(fd.same for fd in diff(StreamReader(path), StreamReader(other)))
    assert main(["diff", str(path), str(other)]) == 0


def test_changed_material_is_the_first_divergence(captured, tmp_path, capsys):
    path, _ = captured
    other = tmp_path / "red.rcs"
    scene.capture(str(other), 3, red={1: 0.5})
    fds = list(diff(StreamReader(path), StreamReader(other)))
    assert [fd.same for fd in fds] == [True, False, True]
    first = fds[1].differences[0]
    assert first.key == "MATERIAL[2].diffuse_r"
    assert first.a.label == first.b.label == "set_material"
    assert "(1)" in first.a.shown and "(0.5)" in first.b.shown
    writes = [d.key for d in fds[1].differences if not d.key.startswith("read ")]
    assert writes == ["MATERIAL[2].diffuse_r"]
    assert any(d.key.startswith("read framebuffer") for d in fds[1].differences)
    assert main(["diff", "--json", "--frames", "1", str(path), str(other)]) == 1
    out = json.loads(capsys.readouterr().out.splitlines()[0])
    assert out["frame"] == 1 and out["summary"]["MATERIAL"] == 1


def test_diff_replay_compares_framebuffers(captured, tmp_path, capsys):
    path, images = captured
    other = tmp_path / "red.rcs"
    red = scene.capture(str(other), 3, red={1: 0.5})
    assert main(["diff", "--json", "--replay", "inproc://", "--out", str(tmp_path), str(path), str(other)]) == 1
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines() if '"psnr"' in x]
    assert [x["frame"] for x in lines] == [0, 1, 2]
    assert lines[0]["psnr"] is None and lines[2]["psnr"] is None
    import math
    mse = ((images[1].astype(float) - red[1].astype(float)) ** 2).mean()
    assert math.isclose(lines[1]["psnr"], 10 * math.log10(255 ** 2 / mse))
    assert (tmp_path / "diff_0001.png").exists() and not (tmp_path / "diff_0000.png").exists()
