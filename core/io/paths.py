"""Paths named inside data files: contained, regular, never a device or FIFO.

A data file (a clip naming its character, a library index naming its clips, a
BVH header naming a character) must not make the program open an arbitrary
path: :func:`contained_file` resolves such a reference against the folder of
the file that holds it, follows symlinks, and accepts it only when the result
lies inside one of the allowed folders and, if it exists, is a regular file.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import FormatError

#: the longest path accepted from a data file
MAX_REFERENCE_CHARS = 4096


def inside(p: Path, root: Path) -> bool:
    """True when ``p`` (already resolved) is ``root`` (resolved here) or below it."""
    try:
        p.relative_to(Path(root).resolve())
        return True
    except ValueError:
        return False


def resolve_reference(ref: str, base) -> Path:
    """``ref`` as an absolute path with symlinks followed (relative to ``base``).

    Raises ValueError for a reference that is no usable path (NUL, too long,
    not encodable).
    """
    if not ref or len(ref) > MAX_REFERENCE_CHARS or "\x00" in ref:
        raise ValueError("not a usable path")
    try:
        os.fsencode(ref)
        return (Path(base) / ref).resolve()
    except (UnicodeError, OSError, RuntimeError) as e:   # RuntimeError: symlink loop (3.11)
        raise ValueError(f"not a usable path ({e})") from None


def contained_file(ref: str, base, roots, path=None, what: str = "file", field: str = "",
                   must_exist: bool = False) -> Path:
    """Check a path named by a data file; returns it resolved.

    Parameters
    ----------
    ref : the path as written in the data file
    base : folder that relative paths are taken from (the data file's folder)
    roots : folders the resolved path must lie in (or None: anywhere)
    path, what, field : the data file, what it is and the field, for the message
    must_exist : refuse a path that does not exist

    Raises
    ------
    FormatError
        ``<path>: <what>: <field>: <problem>`` when the reference is no usable
        path, leaves the allowed folders, or is not a regular file.
    """
    def bad(problem):
        return FormatError(f"{what}: {field + ': ' if field else ''}{problem}", path)

    try:
        p = resolve_reference(ref, base)
    except ValueError as e:
        raise bad(f"{str(ref)[:80]!r} is {e}") from None
    if roots is not None and not any(inside(p, r) for r in roots):
        raise bad(f"{str(ref)[:80]!r} points outside the allowed folders "
                  f"({', '.join(str(r) for r in roots)})")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if must_exist:
            raise bad(f"{str(ref)[:80]!r} does not exist") from None
        return p
    except OSError as e:
        raise bad(f"{str(ref)[:80]!r} cannot be used ({e.strerror or e})") from None
    if not stat.S_ISREG(st.st_mode):
        raise bad(f"{str(ref)[:80]!r} is not a regular file (a device, FIFO or folder)")
    return p
