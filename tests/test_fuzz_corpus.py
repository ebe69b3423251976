"""Every case of the fuzzers' kept corpus (tests/corpus/TARGET/, grown by ``make soak``)
through its decoder: no exception other than the decoder's documented ones, no broken
guarantee (each target's ``check`` asserts them), and no hang: each case within
CASE_LIMIT_S."""
from __future__ import annotations

import importlib
import os
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the fuzz package sits beside the SDK's packages, not installed
CORPUS = ROOT / "tests" / "corpus"
TARGETS = ("link", "scene", "stream")
CASE_LIMIT_S = 10.0
"""Seconds one case may take (they take milliseconds; the first scene case loads numba's cache)."""


@pytest.mark.parametrize("target", TARGETS)
def test_every_corpus_case_decodes_within_the_documented_errors(target: str) -> None:
    check = importlib.import_module(f"fuzz.{target}").check
    cases = sorted(p for p in (CORPUS / target).iterdir() if p.is_file())
    assert cases, f"tests/corpus/{target}/ is empty"
    check(cases[0].read_bytes())  # imports and numba's cache loads outside the timed calls
    for path in cases:
        t0 = time.perf_counter()
        check(path.read_bytes())
        assert time.perf_counter() - t0 < CASE_LIMIT_S, os.fspath(path)
