"""Where the bundled resources (characters, sign library, icons) live."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2] / "resources"


def resources_dir() -> Path:
    return ROOT


def characters_dir() -> Path:
    return ROOT / "characters"


def library_dir() -> Path:
    return ROOT / "library"


def icons_dir() -> Path:
    return ROOT / "icons"
