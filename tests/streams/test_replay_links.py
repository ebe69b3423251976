"""A stream captured on inproc replays over a link (a TCP device server and the pty serial
line) with every recorded read equal, and a stream captured over TCP replays on inproc."""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from . import stream_scene as scene
from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rcstream.replay import replay

ROOT = Path(__file__).resolve().parents[2]
URL_WAIT = 180.0
"""Seconds a server may take to print its URL (it imports numba and the device model)."""


@pytest.fixture(scope="module", params=["--tcp 127.0.0.1:0", "--pty"])
def server_url(request):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "rcdevice_sim", "serve", *request.param.split()],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], URL_WAIT)
        url = proc.stdout.readline().strip() if ready else ""
        if not url:
            raise AssertionError(f"server {request.param} printed no URL within {URL_WAIT} s")
        yield url
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def test_inproc_stream_replays_over_a_link(captured, server_url):
    results = list(replay(StreamReader(captured[0]), server_url, timeout=60.0))
    assert [r.number for r in results] == [0, 1, 2]
    for res, image in zip(results, captured[1]):
        assert res.mismatches == [], res.mismatches[0].text()
        assert (res.framebuffer == image).all()


def test_link_stream_replays_on_inproc(server_url, tmp_path):
    path = tmp_path / "link.rcs"
    images = scene.capture(str(path), 2, device=server_url)
    txs = list(StreamReader(path).records())
    assert sum(t.kind == fmt.FRAME_END for t in txs) == 2
    results = list(replay(StreamReader(path), "inproc://"))
    for res, image in zip(results, images):
        assert res.mismatches == [], res.mismatches[0].text()
        assert (res.framebuffer == image).all()
