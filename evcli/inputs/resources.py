"""Where the bundled cycles and configs live, wherever evsim is run from.

An installed wheel carries them as package data under ``evcli/data/``; an editable install (or a
source checkout) reads them from the repository's top-level ``cycles/`` and ``configs/``.
"""

import csv
import io
import math
import os
import reprlib
import stat
import unicodedata
from pathlib import Path

from evcli.errors import ConfigError, EvsimError

_PACKAGE_DIR = Path(__file__).resolve().parents[1]  # evcli/


def read_input(path: Path, limit_bytes: int, kind: str, error: type[EvsimError]) -> bytes:
    """The bytes of an input file evsim reads (a config, a sweep, a cycle), at most
    ``limit_bytes``; everything else is ``error`` with one line: a missing file, a folder, a
    device, a pipe or a socket (opened without blocking, refused before any read), a file too
    large, or the OS's reason."""
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise error(f"{path}: {kind} file not found") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder, expected a {kind} file") from None
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror or exc})") from None
    mode = os.fstat(descriptor).st_mode  # before a file object: Python refuses a folder's with its descriptor's number
    if not stat.S_ISREG(mode):
        os.close(descriptor)
        if stat.S_ISDIR(mode):
            raise error(f"{path}: is a folder, expected a {kind} file")
        raise error(f"{path}: is not a regular file (a device, a pipe or a socket); expected a {kind} file")
    with os.fdopen(descriptor, "rb") as file:
        try:
            data = file.read(limit_bytes + 1)
        except OSError as exc:
            raise error(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > limit_bytes:
        raise error(f"{path}: larger than {limit_bytes} bytes; evsim reads {kind} files of at most that")
    return data


def read_text(path: Path, limit_bytes: int, kind: str, error: type[EvsimError], encoding: str = "utf-8") -> str:
    """:func:`read_input`'s bytes as text (``encoding``: utf-8, or utf-8-sig to drop a byte-order
    mark); a file that is not UTF-8 is ``error``, naming the first byte that is not."""
    raw = read_input(path, limit_bytes, kind, error)
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}); expected a {kind} file") from None


def readable(text: str) -> str:
    """A path or name as text that can be written anywhere: bytes of a file name that are not
    UTF-8 (Python carries them as lone surrogates) are shown as ``\\xff`` escapes."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


CONTROL_CATEGORIES = ("Cc", "Cf", "Zl", "Zp")  # Unicode's control, format and line/paragraph separators


def printable(text: str) -> str:
    """:func:`readable`, with control and format characters (a newline, ESC, U+202E) shown as
    escapes: a file name may hold them, and a report or a figure title must not act on them."""
    return "".join(
        char.encode("unicode_escape").decode("ascii") if unicodedata.category(char) in CONTROL_CATEGORIES else char
        for char in readable(text)
    )


def bundled_dir(kind: str) -> Path:
    """Folder of bundled ``cycles`` or ``configs``."""
    packaged = _PACKAGE_DIR / "data" / kind
    return packaged if packaged.is_dir() else _PACKAGE_DIR.parent / kind


def config_path(name_or_path: str | Path) -> Path:
    """A config file by path, or a bundled config by bare name (``focus``)."""
    text = str(name_or_path)
    path = Path(text)
    try:
        exists = path.exists()
    except OSError:  # a name the OS cannot even look up (too long, say): the reader says why
        exists = True
    if exists or "/" in text or path.suffix:
        return path
    bundled = bundled_dir("configs") / f"{text}.yaml"
    if bundled.exists():
        return bundled
    names = ", ".join(sorted(p.stem for p in bundled_dir("configs").glob("*.yaml")))
    raise ConfigError(f"{text}: config file not found (bundled configs: {names})")


def short_repr(value) -> str:
    """repr of a bad value for an error message, bounded (it may be a huge or deeply nested
    structure, or a value expanded from YAML aliases)."""
    short = reprlib.Repr()  # attributes, not keywords: Python 3.11 has no Repr(**limits)
    short.maxlevel, short.maxlist, short.maxdict, short.maxstring, short.maxother = 2, 4, 4, 60, 60
    return short.repr(value)


def csv_rows(path: Path, text: str, error: type[EvsimError]) -> list[tuple[int, list[str]]]:
    """The rows of an input CSV (a cycle, a motor map) with their line numbers; blank lines and
    lines starting with ``#`` (comments) left out. Not CSV: ``error``, one line."""
    try:
        return [
            (number, row)
            for number, row in enumerate(csv.reader(io.StringIO(text)), start=1)
            if row and any(cell.strip() for cell in row) and not row[0].lstrip().startswith("#")
        ]
    except csv.Error as exc:
        raise error(f"{path}: not a readable CSV ({exc})") from None


def finite_number(text: str) -> float:
    """A finite float from text; ValueError says why not ("is not a number", "is not a finite number")."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError("is not a number") from None
    if not math.isfinite(value):
        raise ValueError("is not a finite number")
    return value


def csv_number(path: Path, line: int, column: str, cell: str, error: type[EvsimError]) -> float:
    """A cell of an input CSV as a finite number; else ``error`` naming the file, the row and the column."""
    try:
        return finite_number(cell)
    except ValueError as exc:
        expected = "a finite number" if "finite" in str(exc) else "a number"
        raise error(f"{path}: row {line}: {column}: expected {expected} (got {cell.strip()!r})") from None
