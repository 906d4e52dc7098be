"""The text evsim writes for a reader (the reports' and figures' templates in evcli/outputs, the
command line's help and messages in evcli/cli.py) is spelled right: every word of their string
literals is an English word (pyspellchecker's dictionary) or one of the project's words
(tests/spelling_words.txt: units, names, British spellings), and no word is written twice in a
row ("about about")."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import REPO

SOURCES = [*sorted((REPO / "evcli" / "outputs").glob("*.py")), REPO / "evcli" / "cli.py"]
PROJECT_WORDS = REPO / "tests" / "spelling_words.txt"
# a word in lower case or capitalised, standing alone: acronyms, CamelCase, snake_case names and hex
# colours (#bcbd22) are names, not words
WORD = re.compile(r"(?<![A-Za-z0-9_])[A-Za-z][a-z]+(?![A-Za-z0-9_])")
DOUBLED = re.compile(r"\b([A-Za-z]{2,})\s+\1\b", re.IGNORECASE)


def literals(source: str) -> list[str]:
    """The string constants of a Python source (f-strings' literal parts included)."""
    return [node.value for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Constant)
            and isinstance(node.value, str)]  # fmt: skip


def misspelled(texts: list[str], known: set[str]) -> list[str]:
    from spellchecker import SpellChecker

    checker = SpellChecker()
    words = {w.lower().removesuffix("'s") for text in texts for w in WORD.findall(text.replace("'s ", " "))}
    unknown = {w for w in words if w not in known}
    return sorted(unknown - checker.known(unknown))


def doubled(texts: list[str]) -> list[str]:
    return sorted({m.group(0) for text in texts for m in DOUBLED.finditer(text)})


def _project_words() -> set[str]:
    return {line.strip() for line in PROJECT_WORDS.read_text().splitlines() if line.strip() and line[0] != "#"}


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_the_text_evsim_writes_is_spelled_right(path: Path):
    texts = literals(path.read_text())
    assert misspelled(texts, _project_words()) == []
    assert doubled(texts) == []


def test_the_check_sees_a_typo_and_a_doubled_word():
    texts = ["would mean eta_g of about about 91 %", "the energy ledgr closes"]
    assert misspelled(texts, _project_words()) == ["ledgr"]
    assert doubled(texts) == ["about about"]
