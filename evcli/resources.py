"""Where the bundled cycles and configs live, wherever evsim is run from.

An installed wheel carries them as package data under ``evcli/data/``; an editable install (or a
source checkout) reads them from the repository's top-level ``cycles/`` and ``configs/``.
"""

from pathlib import Path

from evcli.errors import ConfigError

_PACKAGE_DIR = Path(__file__).resolve().parent


def readable(text: str) -> str:
    """A path or name as text that can be written anywhere: bytes of a file name that are not
    UTF-8 (Python carries them as lone surrogates) are shown as ``\\xff`` escapes."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def bundled_dir(kind: str) -> Path:
    """Folder of bundled ``cycles`` or ``configs``."""
    packaged = _PACKAGE_DIR / "data" / kind
    return packaged if packaged.is_dir() else _PACKAGE_DIR.parent / kind


def config_path(name_or_path: str | Path) -> Path:
    """A config file by path, or a bundled config by bare name (``focus``)."""
    text = str(name_or_path)
    path = Path(text)
    if path.exists() or "/" in text or path.suffix:
        return path
    bundled = bundled_dir("configs") / f"{text}.yaml"
    if bundled.exists():
        return bundled
    names = ", ".join(sorted(p.stem for p in bundled_dir("configs").glob("*.yaml")))
    raise ConfigError(f"{text}: config file not found (bundled configs: {names})")
