"""docs/registers.md is the generator's output, and the RC_* values match the fact sheet."""
import pathlib
import re

import pytest

from rchal.spec.__main__ import registers_markdown

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONSTANTS_MD = ROOT.parent / "shared" / "spec" / "CONSTANTS.md"


def test_registers_doc_is_current():
    doc = (ROOT / "docs" / "registers.md").read_text()
    assert doc.strip() == registers_markdown().strip(), \
        "docs/registers.md is stale: run python -m rchal.spec --markdown > docs/registers.md"


def test_constants_match_fact_sheet():
    if not CONSTANTS_MD.exists():
        pytest.fail(f"fact sheet not found at {CONSTANTS_MD} (shared/ must sit beside the checkout)")
    import rcapi.constants as c
    rows = re.findall(r"^\|\s*(RC_[A-Z0-9_]+)(?:\s*\(dup\))?\s*\|\s*(0x[0-9A-Fa-f]+|\d+)\s*\|",
                      CONSTANTS_MD.read_text(), re.M)
    assert len(rows) > 400
    for name, value in rows:
        assert getattr(c, name) == int(value, 0), name
