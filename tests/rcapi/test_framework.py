"""rcapi.RCFramework: the vendor sample framework's loop, test mode, PNGs, times, options."""
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from rcapi import *  # noqa: F401,F403
from rcapi import RCFramework
from rcapi.framework import RCFrameworkError, window_unavailable

TRI = np.array([[0, 1, 0], [-1, -1, 0], [1, -1, 0]], np.float32)


class Counting(RCFramework):
    title, width, height = "counting", 32, 24

    def __init__(self, *a, guide_counter=False, **k):
        super().__init__(*a, **k)
        self.calls = {"init": 0, "draw": 0, "release": 0}
        self.guide_counter = guide_counter
        self.i = 0
        self.modes = []

    def on_initialize(self):
        self.calls["init"] += 1
        rcClearColor(0.5, 0.25, 0.0, 1.0)
        rcuPerspective(60.0, self.Width() / self.Height(), 0.1, 100.0)
        rcuLookAt(0, 0, 4, 0, 0, 0, 0, 1, 0)
        return True

    def on_draw(self):
        self.calls["draw"] += 1
        self.modes.append(self.is_test_mode())
        self.i += 1
        if self.guide_counter and self.is_test_mode() and self.i > 3:
            return False
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, TRI * (0.5 if self.i % 2 else 1.0))
        for _ in range(self.i):  # frame k draws k + 1 triangles
            rcDrawArrays(RC_TRIANGLES, 0, 3)
        return True

    def on_release(self):
        self.calls["release"] += 1


def test_test_mode_draws_three_frames_and_finishes_each(tmp_path):
    app = Counting()
    run = app.run(out_dir=str(tmp_path))
    assert [f.index for f in run.frames] == [0, 1, 2]
    assert app.calls == {"init": 1, "draw": 3, "release": 1} and all(app.modes)
    # rcFinish after every on_draw: each frame carries its own dynamic triangles
    assert [f.triangles for f in run.frames] == [1, 2, 3]
    assert [f.dynamic_triangles for f in run.frames] == [1, 2, 3]
    for f in run.frames:
        assert f.path == str(tmp_path / f"test_framework_{f.index}.png")
        png = np.asarray(Image.open(f.path))
        np.testing.assert_array_equal(png, f.image)
        assert f.image.shape == (24, 32, 3)
        parts = (f.api, f.build, f.upload, f.render, f.readback, f.pixels)
        assert min(parts) >= 0 and f.total == pytest.approx(sum(parts), rel=0.02, abs=1e-3)
    # the background is the clear colour, the triangle yellow-less white default material
    assert tuple(run.frames[0].image[0, 0]) == (128, 64, 0)
    assert not np.array_equal(run.frames[0].image, run.frames[1].image)  # sizes alternate


def test_guide_counter_stops_the_loop():
    app = Counting(guide_counter=True)
    run = app.run(frames=None, out_dir=None)
    assert len(run.frames) == 3 and app.calls["draw"] == 3  # the framework's limit comes first
    app = Counting(guide_counter=True)
    app._test_mode = True
    run = app.run(frames=10, out_dir=None)  # frames=N: test mode off, the counter never stops
    assert len(run.frames) == 10 and not any(app.modes)
    assert all(f.path is None for f in run.frames)


def test_on_draw_false_and_on_initialize_false():
    class Stop(Counting):
        def on_draw(self):
            super().on_draw()
            return self.i < 2
    run = Stop().run(frames=5, out_dir=None)
    assert len(run.frames) == 1

    class NoInit(Counting):
        def on_initialize(self):
            super().on_initialize()
            return False
    msgs = []
    app = NoInit()
    run = app.run(out_dir=None, log=msgs.append)
    assert run.frames == [] and app.calls["draw"] == 0 and app.calls["release"] == 1
    assert any("on_initialize returned False" in m for m in msgs)


def test_api_errors_stop_the_run_with_their_name():
    class Bad(Counting):
        def on_draw(self):
            rcMatrixMode(12345)
            return True
    with pytest.raises(RCFrameworkError, match=r"RC_INVALID_ENUM in frame 0"):
        Bad().run(out_dir=None)
    msgs = []
    run = Bad().run(out_dir=None, strict=False, log=msgs.append)
    assert len(run.frames) == 3 and len(msgs) == 3 and "RC_INVALID_ENUM" in msgs[0]


def test_window_without_display_says_why_and_renders_headless(monkeypatch, tmp_path):
    monkeypatch.delenv("DISPLAY", raising=False)
    if sys.platform.startswith("linux"):
        assert window_unavailable() is not None
    msgs = []
    run = Counting().run(out_dir=str(tmp_path), window=True, log=msgs.append)
    if sys.platform.startswith("linux"):
        assert len(msgs) == 1 and "no window" in msgs[0] and "headless" in msgs[0]
    assert len(run.frames) == 3 and (tmp_path / "test_framework_2.png").exists()


def test_main_parses_the_command_line(tmp_path, capsys):
    run = Counting.main(["--size", "40x16", "--frames", "2", "--out", str(tmp_path)])
    assert (run.width, run.height, len(run.frames)) == (40, 16, 2)
    assert run.frames[0].image.shape == (16, 40, 3)
    assert "frame 1: 2 triangles" in capsys.readouterr().out
    run = Counting.main(["--no-png", "--quiet"])
    assert (run.width, run.height) == (32, 24) and run.frames[0].path is None
    assert capsys.readouterr().out == ""
    with pytest.raises(SystemExit):
        Counting.main(["--size", "40by16"])


def test_an_example_runs_as_a_module(tmp_path):
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = subprocess.run([sys.executable, "-m", "examples.guide_3_2_translate", "--size", "40x24",
                          "--out", str(tmp_path)], cwd=root, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        f"guide_3_2_translate_{k}.png" for k in range(3)]
    assert "guide_3_2_translate: 'Programming Guide - Translate' 40x24" in out.stdout


class FakeTk:
    """Just enough of tkinter for the framework's window: it records what it is shown."""

    class TclError(Exception):
        pass

    def __init__(self, close_after):
        self.shown, self.close_after, self.module = [], close_after, self
        fake = self

        class Tk:
            def __init__(self):
                self.protocols = {}
                fake.root = self

            def title(self, t):
                fake.title = t

            def protocol(self, name, fn):
                self.protocols[name] = fn

            def update(self):
                if len(fake.shown) >= fake.close_after:
                    self.protocols["WM_DELETE_WINDOW"]()  # the user closes the window

            def destroy(self):
                fake.destroyed = True

        class PhotoImage:
            def __init__(self, width=None, height=None, data=None, format=None):
                if data is not None:
                    head, _, rest = data.partition(b"\n")
                    w, h = (int(v) for v in head.split()[1:3])
                    fake.shown.append(np.frombuffer(rest, np.uint8).reshape(h, w, 3))

        class Label:
            def __init__(self, root, image=None):
                pass

            def pack(self):
                pass

            def configure(self, image=None):
                pass

        self.Tk, self.PhotoImage, self.Label = Tk, PhotoImage, Label


def test_window_shows_every_frame_and_runs_until_closed(monkeypatch):
    fake = FakeTk(close_after=5)
    monkeypatch.setitem(sys.modules, "tkinter", fake)
    monkeypatch.setenv("DISPLAY", ":99")
    assert window_unavailable() is None
    app = Counting()
    run = app.run(out_dir=None, window=True)  # no frame count: until the window is closed
    assert len(run.frames) == 5 and not any(app.modes)  # a window run is not the test mode
    assert fake.title == "counting" and fake.destroyed
    for f, shown in zip(run.frames, fake.shown):
        np.testing.assert_array_equal(shown, f.image)
