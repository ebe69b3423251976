"""Streams captured once per test session from the small scene of stream_scene.py."""
from __future__ import annotations


import pytest

pytest.importorskip("zstandard", reason="command streams need the 'streams' extra (zstandard)")
from . import stream_scene as scene

FRAMES = 3


@pytest.fixture(scope="session")
def captured(tmp_path_factory):
    """(path of a 3-frame stream, the images the driver got back)."""
    path = tmp_path_factory.mktemp("streams") / "scene.rcs"
    images = scene.capture(str(path), FRAMES)
    return path, images
