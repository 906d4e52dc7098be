"""The synopsis of docs/cli.md, written from the typer app itself, so that it names every command
and option there is and no other (as docs/config.md is written from the spec).

    python -m evcli.cli_reference docs/cli.md      # rewrites the synopsis block in place

The block lies between the two marker lines below; the prose around it is written by hand.
A required option is written bare, an optional one in brackets, one that may be repeated with
``...``; its value is the option's metavar (its choices joined by ``|``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import typer.main

BEGIN = "<!-- synopsis: written by `python -m evcli.cli_reference docs/cli.md`; do not edit by hand -->"
END = "<!-- end of synopsis -->"


def _option_text(param) -> str:
    name = max(param.opts, key=len)  # the long form
    if getattr(param, "is_flag", False) or getattr(param, "count", False):
        text = name
    else:
        text = f"{name} {_value_text(param)}"
    if param.multiple:
        text += " ..."
    return text if param.required else f"[{text}]"


def _value_text(param) -> str:
    """What an option or argument takes: its metavar, else its choices, else its name."""
    choices = getattr(getattr(param, "type", None), "choices", None)
    return param.metavar or ("|".join(map(str, choices)) if choices else param.name.upper())


def _argument_text(param) -> str:
    metavar = _value_text(param)
    text = f"{metavar}..." if param.nargs == -1 and not metavar.endswith("...") else metavar
    return text if param.required else f"[{text}]"


def _command_lines(prefix: str, command) -> list[str]:
    visible = [p for p in command.params if not getattr(p, "hidden", False)]
    pieces = [_argument_text(p) for p in visible if p.param_type_name == "argument"]
    pieces += [_option_text(p) for p in visible if p.param_type_name == "option" and p.name != "help"]
    lines = [" ".join([prefix, *pieces])]
    if hasattr(command, "commands"):  # a group: its own line, then its commands
        for name, sub in command.commands.items():
            if not sub.hidden:
                lines += _command_lines(f"{prefix} {name}", sub)
    return lines


def synopsis() -> str:
    """Every command of ``evsim`` with its arguments and options, a line each."""
    from evcli.cli import app

    root = typer.main.get_command(app)
    lines = []
    for name, command in root.commands.items():
        if not command.hidden:
            lines += _command_lines(f"evsim {name}", command)
    lines += [f"evsim {max(p.opts, key=len)}" for p in root.params if p.param_type_name == "option" and p.is_eager]
    return "\n".join(lines)


def block(text: str) -> str:
    """The synopsis block of a page: the text between its markers (ValueError: no markers)."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"the page has no synopsis block between {BEGIN!r} and {END!r}")
    return text[start + len(BEGIN) : end]


def rendered() -> str:
    return f"\n```\n{synopsis()}\n```\n"


def with_synopsis(text: str) -> str:
    """The page with its synopsis block written afresh."""
    block(text)  # it has one
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:start] + rendered() + text[end:]


def stale_lines(text: str) -> list[str]:
    """What differs between a page's synopsis and the app's: the lines only one of them has
    ('-' the page's, '+' the app's); empty when the page is current."""
    page, app = block(text).strip().strip("`").strip().splitlines(), synopsis().splitlines()
    return [f"- {line}" for line in page if line not in app] + [f"+ {line}" for line in app if line not in page]


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    page = Path(argv[0])
    page.write_text(with_synopsis(page.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
