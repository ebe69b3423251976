"""docs/registers.md is the generator's output, and the RC_* values match the fact sheet.

The fact sheet is the team's CONSTANTS.md beside the checkout (``../shared/spec/``); a
user's clone has none, and the comparison is skipped there (docs/factsheets.md).
"""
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


@pytest.mark.skipif(not CONSTANTS_MD.is_file(),
                    reason=f"no fact sheet at {CONSTANTS_MD}: the team's fact sheets sit beside a "
                           f"team checkout, a user's clone has none (docs/factsheets.md)")
def test_constants_match_fact_sheet():
    import rcapi.constants as c
    rows = re.findall(r"^\|\s*(RC_[A-Z0-9_]+)(?:\s*\(dup\))?\s*\|\s*(0x[0-9A-Fa-f]+|\d+)\s*\|",
                      CONSTANTS_MD.read_text(), re.M)
    assert len(rows) > 400
    for name, value in rows:
        assert getattr(c, name) == int(value, 0), name
