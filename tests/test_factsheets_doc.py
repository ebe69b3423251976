"""docs/factsheets.md describes every fact-sheet section the repository cites.

A citation is a sheet's name with a section number ("HARDWARE.md 4.7", "DESIGN 6",
"ALGORITHMS.md 4, 5, 6", "API.md sections 2 and 3"), in any source or document. Where the
team's fact sheets sit beside the checkout, every section the doc describes must also be
a heading of its sheet; a user's clone has no sheets and skips that check.
"""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "factsheets.md"
SHARED = ROOT.parent / "shared"
SHEETS = {"HARDWARE": "spec/HARDWARE.md", "ALGORITHMS": "spec/ALGORITHMS.md", "API": "spec/API.md",
          "CONSTANTS": "spec/CONSTANTS.md", "DESIGN": "DESIGN.md"}
SOURCES = ("rcapi", "rcddk", "rchal", "rcdevice_sim", "examples", "bench", "scripts", "tests", "docs")

NUMBER = r"\d+(?:\.\d+)*"
CITATION = re.compile(rf"(?<!RayCore )\b({'|'.join(SHEETS)})(?:\.md)?`?,? (?:sections? )?"
                      rf"({NUMBER}(?:(?:, | and |-){NUMBER})*)\b")


def cited_sections(text: str) -> set[tuple[str, str]]:
    """(sheet, section) of every citation in ``text``; a citation may wrap onto a comment line."""
    flat = re.sub(r"\s*\n\s*(?:#+ )?", " ", text)
    return {(m.group(1), n) for m in CITATION.finditer(flat)
            for n in re.split(r", | and |-", m.group(2))}


def repository_citations() -> dict[tuple[str, str], str]:
    """{(sheet, section): a file that cites it} over the repository's sources and docs."""
    files = [ROOT / "README.md"] + [p for d in SOURCES for p in sorted((ROOT / d).rglob("*"))
                                    if p.suffix in (".py", ".md") and p != DOC]
    found: dict[tuple[str, str], str] = {}
    for path in files:
        for cite in cited_sections(path.read_text(encoding="utf-8")):
            found.setdefault(cite, str(path.relative_to(ROOT)))
    return found


def described_sections() -> set[tuple[str, str]]:
    """(sheet, section) of every table row of docs/factsheets.md, by the heading above it."""
    out, sheet = set(), None
    for line in DOC.read_text(encoding="utf-8").splitlines():
        head = re.match(r"## (\w+)\.md", line)
        if head:
            sheet = head.group(1)
        row = re.match(rf"\| ({NUMBER}) \| .+ \|$", line)
        if row and sheet:
            out.add((sheet, row.group(1)))
    return out


def test_the_citation_pattern():
    text = ("(HARDWARE.md 4.7) DESIGN 6. ALGORITHMS.md 4, 5, 6; the mix of DESIGN 5 /\n"
            "# ALGORITHMS 6.5-6.7; DESIGN.md sections 2 and 3; `../shared/DESIGN.md` section 5;\n"
            "API.md 5, 11: names. RayCore API 1.0, OpenGL ES 1.1, HARDWARE.md\n# section 3")
    assert cited_sections(text) == {
        ("HARDWARE", "4.7"), ("DESIGN", "6"), ("ALGORITHMS", "4"), ("ALGORITHMS", "5"),
        ("ALGORITHMS", "6"), ("DESIGN", "5"), ("ALGORITHMS", "6.5"), ("ALGORITHMS", "6.7"),
        ("DESIGN", "2"), ("DESIGN", "3"), ("API", "5"), ("API", "11"), ("HARDWARE", "3")}


def test_every_cited_section_is_described():
    cited = repository_citations()
    assert len(cited) > 50, "the citation scan found almost nothing: is the pattern right?"
    missing = sorted(set(cited) - described_sections())
    assert not missing, "docs/factsheets.md lacks a line for: " + ", ".join(
        f"{sheet} {n} (cited in {cited[sheet, n]})" for sheet, n in missing)


@pytest.mark.skipif(not SHARED.is_dir(),
                    reason=f"no fact sheets at {SHARED}: they sit beside a team checkout, a user's "
                           f"clone has none (docs/factsheets.md)")
def test_described_sections_are_headings_of_their_sheets():
    headings: dict[str, set[str]] = {}
    for sheet, rel in SHEETS.items():
        text = (SHARED / rel).read_text(encoding="utf-8")
        headings[sheet] = set(re.findall(rf"^#+ ({NUMBER})\.? ", text, re.M))
    wrong = sorted((s, n) for s, n in described_sections() if n not in headings[s])
    assert not wrong, f"docs/factsheets.md describes sections its sheets do not have: {wrong}"
