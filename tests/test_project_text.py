"""The code, tests and docs speak of the project only: no issue numbers, no "owned by" notes."""

from __future__ import annotations

import re
from pathlib import Path

from tests.checkout import ROOT, checkout_files

FORBIDDEN = re.compile(
    r"\(owned by|<!--[^>]*owned by|\bissue\s*#?\s*\d+|\bthe issue's\b|\bissue tracker\b"
    r"|<!--\s*section:",
    re.I,
)


def _files() -> list[Path]:
    keep = (".py", ".md", ".toml", ".cfg", ".txt", ".yml", ".yaml")
    return [ROOT / f for f in checkout_files(ROOT) if f.endswith(keep)]


def test_no_tracker_references_or_ownership_notes() -> None:
    me = Path(__file__).resolve()
    hits = []
    for f in _files():
        if f.resolve() == me or not f.is_file():
            continue
        for no, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if FORBIDDEN.search(line):
                hits.append(f"{f.relative_to(ROOT)}:{no}: {line.strip()[:100]}")
    assert not hits, "\n".join(hits)


def test_the_pattern_catches_what_it_should() -> None:
    for text in ("see issue 14", "Issue #3", "(owned by the sim work)", "<!-- section:io -->"):
        assert FORBIDDEN.search(text), text
    for text in ("tissue 12", "a file owned by someone else", "the issue of noise"):
        assert not FORBIDDEN.search(text), text
