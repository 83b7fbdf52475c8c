"""The docs stay true where a machine can tell: every relative link in the README and docs/ resolves."""

import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
"""A markdown link or image: ``[text](target)``; the target up to the first space (a title may follow)."""
EXTERNAL = re.compile(r"[a-z][a-z0-9+.-]*:|#")
"""A target that is an address (https:, mailto:) or an anchor in the same page."""


def broken_links(page: Path) -> list[str]:
    """``page:line: target`` for every relative link of ``page`` whose file does not exist."""
    broken = []
    for number, line in enumerate(page.read_text().splitlines(), 1):
        for target in LINK.findall(line):
            if not EXTERNAL.match(target) and not (page.parent / target.split("#")[0]).exists():
                broken.append(f"{page.relative_to(ROOT)}:{number}: {target}")
    return broken


def test_every_relative_link_in_the_readme_and_docs_resolves():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    assert [link for page in pages for link in broken_links(page)] == []


def test_a_broken_link_is_found(tmp_path, monkeypatch):
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "here.md").write_text("ok\n")
    page = tmp_path / "docs" / "page.md"
    page.write_text("[fine](here.md) [web](https://example.org) [anchor](#top)\n![gone](../results/gone.png)\n")
    assert broken_links(page) == ["docs/page.md:2: ../results/gone.png"]
