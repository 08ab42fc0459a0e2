"""Finding characters by name or file: the bundled six and character files (other files,
such as BVH skeletons, through the format registry :mod:`core.formats`)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from .character import Character, load_character
from ..errors import FormatError
from ..io.resources import characters_dir

STANDARD = "Joe"


def bundled_names() -> list[str]:
    """Names of the bundled characters, the standard first."""
    names = sorted(p.name[: -len(".character.json")] for p in characters_dir().glob("*.character.json"))
    order = ["Joe", "Lisa", "Jali", "YuXin", "Susan", "Lili"]
    return sorted(names, key=lambda n: (order.index(n) if n in order else 99, n))


@lru_cache(maxsize=32)
def _bundled(name: str) -> Character:
    c = load_character(characters_dir() / f"{name}.character.json")
    c.source = "bundled"
    return c


#: reads a character file other than our own JSON (a BVH skeleton, ...): set by
#: :mod:`core.formats` to its registry's dispatch, so the model never imports a reader
_file_reader = None


def set_file_reader(reader) -> None:
    """Let ``reader(path, units)`` read character files (:mod:`core.formats` does, on import)."""
    global _file_reader
    _file_reader = reader


def get_character(spec, units: str | None = None) -> Character:
    """A character from a bundled name (case-insensitive), a character file or (through
    :func:`core.formats.load_character`) any other file the format registry reads, e.g. a
    BVH skeleton.

    Bundled characters are cached; callers must not modify them in place
    (use ``Character.copy``).
    """
    if isinstance(spec, Character):
        return spec
    s = str(spec)
    for n in bundled_names():
        if n.lower() == s.lower():
            return _bundled(n)
    if _file_reader is not None:
        return _file_reader(Path(s), units)
    return load_file(Path(s))


def load_file(p: Path) -> Character:
    """A character from our own character file (``.character.json``)."""
    if p.exists():
        return load_character(p)
    raise FormatError(f"no bundled character named {str(p)!r} and no such file "
                      f"(bundled: {', '.join(bundled_names())})")
