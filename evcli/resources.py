"""Where the bundled cycles and configs live, wherever evsim is run from.

An installed wheel carries them as package data under ``evcli/data/``; an editable install (or a
source checkout) reads them from the repository's top-level ``cycles/`` and ``configs/``.
"""

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def bundled_dir(kind: str) -> Path:
    """Folder of bundled ``cycles`` or ``configs``."""
    packaged = _PACKAGE_DIR / "data" / kind
    return packaged if packaged.is_dir() else _PACKAGE_DIR.parent / kind
