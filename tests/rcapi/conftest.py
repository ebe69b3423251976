"""Fixtures of the rcapi tests: contexts without a device (most tests check the state and
the world-space triangles handed to the driver, not pixels)."""
import pytest

from rcapi import Context


@pytest.fixture
def ctx():
    with Context(64, 48, render=False) as c:
        yield c
