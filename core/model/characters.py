"""Finding characters by name or file: the bundled six, character files, BVH skeletons."""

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


def get_character(spec, units: str | None = None) -> Character:
    """A character from a bundled name (case-insensitive), a character file or a BVH file.

    Bundled characters are cached; callers must not modify them in place
    (use ``Character.copy``).
    """
    if isinstance(spec, Character):
        return spec
    s = str(spec)
    for n in bundled_names():
        if n.lower() == s.lower():
            return _bundled(n)
    p = Path(s)
    if p.suffix.lower() == ".bvh":
        from ..io.bvh_character import character_from_bvh
        return character_from_bvh(p, units=units)
    if p.exists():
        return load_character(p)
    raise FormatError(f"no bundled character named {s!r} and no such file "
                      f"(bundled: {', '.join(bundled_names())})")
