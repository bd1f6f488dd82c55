"""The generated reference pages (docs/cli.md, docs/study-config.md) match the code."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from visreward import cli, docgen

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("page", sorted(docgen.PAGES))
def test_generated_page_is_current(page: str) -> None:
    committed = (ROOT / page).read_text()
    assert committed == docgen.PAGES[page](), (
        f"{page} is out of date: run `python -m visreward.docgen` and commit it")


def test_a_new_option_makes_cli_page_stale(monkeypatch: pytest.MonkeyPatch) -> None:
    """The staleness check sees an option added without regenerating the page."""
    build = cli.build_parser

    def with_extra() -> argparse.ArgumentParser:
        parser = build()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices["train"].add_argument("--brand-new-flag", help="not in the page yet")
        return parser

    monkeypatch.setattr(cli, "build_parser", with_extra)
    rendered = docgen.render_cli()
    assert "--brand-new-flag" in rendered
    assert rendered != (ROOT / "docs/cli.md").read_text()


def test_study_page_describes_every_key() -> None:
    text = docgen.render_study_config()
    from dataclasses import fields

    from visreward.study.config import StudyConfig

    for f in fields(StudyConfig):
        assert f"| `{f.name}` |" in text


def test_undocumented_study_key_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    from visreward.study.config import StudyConfig

    doc = (StudyConfig.__doc__ or "").replace("        queries:", "        queriez:")
    monkeypatch.setattr(StudyConfig, "__doc__", doc)
    with pytest.raises(ValueError, match="queries"):
        docgen.render_study_config()


def test_write_pages(tmp_path: Path) -> None:
    written = docgen.write_pages(tmp_path)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in written) == sorted(docgen.PAGES)
    assert (tmp_path / "docs/cli.md").read_text() == docgen.render_cli()
