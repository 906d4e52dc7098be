"""Every document the project cites exists in the project: the files named in the code, the
configs and the docs, and every relative link of the README and docs/."""

from __future__ import annotations

import re

import pytest

from tests.conftest import REPO

CITED = re.compile(r"\bdocs/[\w./-]+\.md\b")
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
SOURCES = [
    *sorted((REPO / "evcli").rglob("*.py")),
    *sorted((REPO / "configs").glob("*.yaml")),
    *sorted((REPO / "benchmarks").glob("*.py")),
    REPO / "README.md",
    *sorted((REPO / "docs").glob("*.md")),
]


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_cited_document_exists(source):
    text = source.read_text()
    missing = [name for name in CITED.findall(text) if not (REPO / name).is_file()]
    if source.suffix == ".md":
        links = [link for link in LINK.findall(text) if "://" not in link]
        missing += [link for link in links if not (source.parent / link).exists()]
    assert missing == []
