"""Every example the README shows runs as it is written: each fenced shell line through the command
line (in-process, in a fresh folder that holds the repository's configs and test fixtures, in
the README's order, so that a later line finds what an earlier one made), the Python block
through the interpreter. Figures are left off (``--no-plots``: test_plots draws and checks them).
A line the tests cannot run says so on the line itself, with its reason:
``# (not run by the tests: ...)``; the quickstart's two set-up lines are the ones CI runs."""

from __future__ import annotations

import glob
import re
import shlex

import pytest

from tests.conftest import REPO, invoke

NOT_RUN = "(not run by the tests:"
SET_UP = ("pip install -e . && evsim run configs/focus.yaml --cycle udds", "pip install -e '.[test]' && pytest")


def fenced_blocks(text: str) -> list[tuple[str, str]]:
    """(language, body) of every fenced block of a markdown page, in order."""
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M)]


def shell_lines(body: str) -> list[str]:
    """The command lines of a shell block: continuations joined, comments (two spaces and '#')
    kept apart from the command."""
    return [line.strip() for line in body.replace("\\\n", " ").splitlines() if line.strip()]


def _arguments(command: str) -> list[str]:
    """The arguments after ``evsim``, globs expanded as a shell would (sorted)."""
    arguments = []
    for word in shlex.split(command)[1:]:
        arguments += sorted(glob.glob(word)) if "*" in word else [word]
    return arguments


def _workspace(tmp_path, monkeypatch):
    (tmp_path / "configs").symlink_to(REPO / "configs")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "fixtures").symlink_to(REPO / "tests" / "fixtures")
    monkeypatch.chdir(tmp_path)


def run_examples(text: str, source: str, shell: str = "") -> tuple[list[str], list[str], list[dict]]:
    """Run every example of a markdown page in the current folder: (commands run, commands marked
    not run, the namespace each Python block left). The README's examples are its plain blocks (``shell`` "") and
    its Python block; a docs page's are its ``sh`` blocks (its plain blocks are printed output and
    synopses). An example that fails raises AssertionError naming it."""
    ran, marked, python_blocks = [], [], []
    for language, body in fenced_blocks(text):
        if language == "python" and shell == "":
            namespace: dict = {}
            exec(compile(body, f"{source} (Python)", "exec"), namespace)  # the page's own example
            python_blocks.append(namespace)
            continue
        if shell != "" and language != shell:
            continue
        assert language == shell, f"{source}: a block in {language!r}: the test runs shell and Python blocks"
        for line in shell_lines(body):
            command, _, comment = line.partition("  #")
            command = command.strip()
            if command in SET_UP:
                continue  # the set-up: CI runs these two lines on a fresh clone
            if NOT_RUN in comment:
                marked.append(command)
                continue
            assert command.startswith("evsim "), f"{source}: a line the test cannot run: {line!r}"
            result = invoke(*_arguments(command))
            assert result.exit_code == 0, f"{source}: {command}: exit {result.exit_code}: {result.stderr}"
            ran.append(command)
    return ran, marked, python_blocks


def test_every_readme_example_runs(tmp_path, monkeypatch):
    _workspace(tmp_path, monkeypatch)
    ran, marked, python_blocks = run_examples((REPO / "README.md").read_text(), "README.md")
    print(f"README: {len(ran)} commands and {len(python_blocks)} Python block run, {len(marked)} marked not run")
    (namespace,) = python_blocks  # what the Python example shows is what it says
    assert namespace["result"].valid and list(namespace["table"].index) == ["backward", "forward"]
    assert namespace["trace"].index.name == "time_s" and "speed_mps" in namespace["trace"].columns
    assert len(namespace["both"]) == 2 and namespace["empty"]["backward"]["range_km"] > 0.0
    assert sorted(p.name for p in (tmp_path / "outputs" / "heavy-udds-figures").glob("*.png"))[0] == "current.png"
    assert marked == [
        "evsim sweep focus --cycle udds --vary body.mass_kg=1400:2000:1000 --executor dask --scheduler tcp://host:8786"
    ]
    assert len(ran) == sum(
        1 for _, body in fenced_blocks((REPO / "README.md").read_text()) for line in shell_lines(body)
        if line.startswith("evsim ") and NOT_RUN not in line
    )  # fmt: skip


def test_every_docs_example_runs(tmp_path, monkeypatch):
    """Every sh block of docs/*.md, page by page, each in a fresh folder."""
    counts = {}
    for page in sorted((REPO / "docs").glob("*.md")):
        folder = tmp_path / page.stem
        folder.mkdir()
        _workspace(folder, monkeypatch)
        ran, marked, _ = run_examples(page.read_text(), f"docs/{page.name}", shell="sh")
        if ran or marked:
            counts[page.name] = (len(ran), len(marked))
    print(f"docs: {counts}")
    assert counts == {"cluster.md": (0, 4), "measured-drives.md": (3, 0), "routes.md": (2, 1)}


def test_the_check_fails_on_an_example_that_does_not_run(tmp_path, monkeypatch):
    """A page with a line whose config does not exist, or a line that is not an evsim command,
    fails the check, which names the line; one marked not run, with its reason, is counted."""
    _workspace(tmp_path, monkeypatch)
    page = "```\nevsim validate configs/focus.yaml\nevsim run configs/no-such-car.yaml --cycle udds\n```\n"
    with pytest.raises(AssertionError, match=re.escape("no-such-car.yaml --cycle udds: exit 2")):
        run_examples(page, "page.md")
    with pytest.raises(AssertionError, match="a line the test cannot run: 'make all'"):
        run_examples("```\nmake all\n```\n", "page.md")
    marked = "```\nevsim sweep x --executor dask  # (not run by the tests: needs a scheduler)\n```\n"
    assert run_examples(marked, "page.md") == ([], ["evsim sweep x --executor dask"], [])
