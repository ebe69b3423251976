"""A stream captured on inproc replays over a link (a TCP device server, the pty serial line
and the virtual USB device of usbsim://) with every recorded read equal and the same
framebuffers, and a stream captured over each link replays on inproc."""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from . import stream_scene as scene
from rchal import TransportError
from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rcstream.replay import replay

pytestmark = pytest.mark.e2e
ROOT = Path(__file__).resolve().parents[2]
URL_WAIT = 180.0
"""Seconds a server may take to print its URL (it imports numba and the device model)."""
RELEASE_WAIT = 10.0
"""Seconds a server may take to release the previous test's host (it answers IN_USE until then)."""


def when_free(run):
    """``run()``, again while the server still answers that the previous host holds it."""
    deadline = time.monotonic() + RELEASE_WAIT
    while True:
        try:
            return run()
        except TransportError as e:
            if "in use" not in str(e) or time.monotonic() > deadline:
                raise
            time.sleep(0.05)


@pytest.fixture(scope="module", params=["tcp", "pty", "usbsim"])
def server_url(request, tmp_path_factory):
    args = {"tcp": ["--tcp", "127.0.0.1:0"], "pty": ["--pty"],
            "usbsim": ["--usbsim", str(tmp_path_factory.mktemp("usbsim") / "rc.sock")]}[request.param]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "rcdevice_sim", "serve", *args],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], URL_WAIT)
        url = proc.stdout.readline().strip() if ready else ""
        if not url:
            raise AssertionError(f"server {args} printed no URL within {URL_WAIT} s")
        assert url.startswith({"tcp": "socket://", "pty": "serial://", "usbsim": "usbsim://"}[request.param]), url
        yield url
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def test_inproc_stream_replays_over_a_link(captured, server_url):
    results = when_free(lambda: list(replay(StreamReader(captured[0]), server_url, timeout=60.0)))
    assert [r.number for r in results] == [0, 1, 2]
    for res, image in zip(results, captured[1]):
        assert res.mismatches == [], res.mismatches[0].text()
        assert (res.framebuffer == image).all()


def test_link_stream_replays_on_inproc(server_url, tmp_path):
    path = tmp_path / "link.rcs"
    images = when_free(lambda: scene.capture(str(path), 2, device=server_url))
    txs = list(StreamReader(path).records())
    assert sum(t.kind == fmt.FRAME_END for t in txs) == 2
    results = list(replay(StreamReader(path), "inproc://"))
    for res, image in zip(results, images):
        assert res.mismatches == [], res.mismatches[0].text()
        assert (res.framebuffer == image).all()
