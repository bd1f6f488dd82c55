"""Every relative link in README.md and docs/ points at a file that is there."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\]\(([^)\s]+)\)")


def broken_links(pages: list[Path], root: Path = ROOT) -> list[str]:
    """``page: target`` for each markdown link whose file is missing (URLs and anchors
    within the page are not checked)."""
    bad = []
    for page in pages:
        for target in LINK.findall(page.read_text()):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            if not (page.parent / target.split("#")[0]).exists():
                bad.append(f"{page.relative_to(root)}: {target}")
    return bad


def test_every_relative_link_resolves():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    assert len(pages) > 10
    assert broken_links(pages) == []


def test_a_missing_target_is_reported(tmp_path):
    (tmp_path / "there.md").write_text("x")
    page = tmp_path / "page.md"
    page.write_text("[a](there.md) [b](gone.md#part) [c](https://x.org/y.md) [d](#top)")
    assert broken_links([page], tmp_path) == ["page.md: gone.md#part"]
