"""docs/cli.md's synopsis is the typer app's (evcli.cli_reference), and the check sees a stale one."""

from evcli import cli_reference
from tests.conftest import REPO


def test_the_cli_synopsis_is_the_apps():
    """Every command and option the app has, and no other (python -m evcli.cli_reference docs/cli.md)."""
    assert cli_reference.stale_lines((REPO / "docs" / "cli.md").read_text()) == []


def test_the_check_sees_a_stale_synopsis():
    """A page whose synopsis lacks an option the app has (range --full), or names one it does not
    have, is stale, and the lines say which; written afresh, it is current."""
    page = (REPO / "docs" / "cli.md").read_text()
    stale = page.replace(" [--full]", "").replace("evsim validate CONFIG... [--quiet]", "evsim validate CONFIG...")
    stale = stale.replace("evsim diff A B", "evsim diff A B [--old-option X]")
    found = cli_reference.stale_lines(stale)
    assert any(line.startswith("+ evsim range") and "[--full]" in line for line in found)
    assert "+ evsim validate CONFIG... [--quiet]" in found and "- evsim validate CONFIG..." in found
    assert any(line.startswith("- evsim diff A B [--old-option X]") for line in found)
    assert cli_reference.stale_lines(cli_reference.with_synopsis(stale)) == []


def test_every_command_the_app_has_is_in_the_synopsis():
    import typer.main

    from evcli.cli import app

    text = cli_reference.synopsis()
    for name, command in typer.main.get_command(app).commands.items():
        assert f"evsim {name}" in text
        for param in command.params:
            if param.param_type_name == "option" and param.name != "help":
                assert max(param.opts, key=len) in text, (name, param.opts)
