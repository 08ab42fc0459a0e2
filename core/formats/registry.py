"""The one registry of file formats: which module reads or writes a file, found by its
suffix and, where the suffix is missing or ambiguous, by sniffing its first bytes.

Adding a format is one module with a :data:`FORMAT` (a :class:`Format`) plus one entry in
:data:`PRODUCT`; nothing else names suffixes.  The app, the CLI and the batch read and
write through :func:`load_motion`, :func:`load_character`, :func:`save_motion` and
:func:`load_library`, and list what they accept with :func:`suffixes` /
:func:`file_filter` / :func:`help_text`.  Errors are the readers' own one-line
:class:`core.errors.FormatError`; a file no format claims gets one too.
"""

from __future__ import annotations

import importlib
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, NamedTuple

from ..errors import FormatError
from ..model import characters as _characters

#: THE table of product formats: one module each, holding a ``FORMAT``.  The order is the
#: order of lookup, of :func:`suffixes` and of the file dialogs (the first is the default).
PRODUCT = (
    "core.formats.clip",
    "core.formats.bvh.format",
    "core.formats.character",
    "core.formats.library",
    "core.formats.gltf.format",
)

#: how many bytes of a file its format is sniffed from
SNIFF_BYTES = 4096

#: the operations a format may offer (the names of :class:`Format`'s callables)
OPERATIONS = ("load_motion", "load_character", "save_motion", "load_library")


class Loaded(NamedTuple):
    """What :func:`load_motion` read: the ``clip``, the ``character`` it was recorded on
    (a BVH file's own skeleton; None when the clip names its character) and the reader's
    ``report`` (a BVH import's, else None)."""

    clip: object
    character: object = None
    report: dict | None = None


@dataclass(frozen=True)
class Format:
    """One file format.

    ``suffixes``: lower-case, with the dot (``".bvh"``, ``".character.json"``), the first
    the one written; listed in dialogs and ``--help``.  ``also``: suffixes accepted but
    not listed (``.json`` for a clip).  ``filenames``: exact names (``library.json``);
    ``folder``: the format is a folder.  ``sniff(head: bytes) -> bool``: whether a file's
    first :data:`SNIFF_BYTES` bytes are of this format.

    The callables (None: not offered):
    ``load_motion(path, units=None, mapping=None, progress=None) -> Loaded``,
    ``load_character(path, units=None) -> Character``,
    ``save_motion(path, clip, character, rig=None, units=None, header=True) -> [notes]``,
    ``load_library(path, progress=None) -> Library``.
    """

    name: str
    label: str
    suffixes: tuple = ()
    also: tuple = ()
    filenames: tuple = ()
    folder: bool = False
    sniff: Callable | None = None
    load_motion: Callable | None = None
    load_character: Callable | None = None
    save_motion: Callable | None = None
    load_library: Callable | None = None

    def offers(self, op: str | None) -> bool:
        return op is None or getattr(self, op) is not None

    def claims(self, name: str) -> int:
        """Length of the longest suffix (or exact name) of this format that ``name``
        (lower case) ends with; 0 if none."""
        if name in self.filenames:
            return 10 ** 6
        return max((len(s) for s in self.suffixes + self.also if name.endswith(s)), default=0)


_product: list[Format] | None = None
_extra: list[Format] = []


def _table() -> list[Format]:
    global _product
    if _product is None:
        _product = [importlib.import_module(m).FORMAT for m in PRODUCT]
    return _product


def formats(op: str | None = None) -> list[Format]:
    """The registered formats (product first, then :func:`register`-ed ones) offering
    ``op`` (one of :data:`OPERATIONS`; None: all)."""
    if op is not None and op not in OPERATIONS:
        raise ValueError(f"unknown operation {op!r}")
    return [f for f in _table() + _extra if f.offers(op)]


def register(fmt: Format) -> Format:
    """Add a format (a plug-in, a test) after the product's; replaces one of the same name."""
    unregister(fmt.name)
    _extra.append(fmt)
    return fmt


def unregister(name: str) -> None:
    """Remove a format added with :func:`register` (the product's stay)."""
    _extra[:] = [f for f in _extra if f.name != name]


@contextmanager
def registered(fmt: Format):
    """``with registered(fmt): ...``: the format is known inside the block only."""
    register(fmt)
    try:
        yield fmt
    finally:
        unregister(fmt.name)


def suffixes(op: str | None = None) -> list[str]:
    """The listed suffixes of the formats offering ``op``, in table order."""
    out = []
    for f in formats(op):
        out += [s for s in f.suffixes if s not in out]
    return out


def file_filter(op: str = "load_motion", all_label: str = "All supported") -> str:
    """A Qt file-dialog filter for the formats offering ``op``: everything supported first,
    then one entry per format, then all files."""
    fs = [f for f in formats(op) if f.suffixes]
    stars = lambda ss: " ".join("*" + s for s in ss)  # noqa: E731
    parts = [f"{all_label} ({stars(suffixes(op))})"] if len(fs) > 1 else []
    parts += [f"{f.label} ({stars(f.suffixes)})" for f in fs]
    return ";;".join(parts + ["All files (*)"])


def help_text(op: str = "load_motion", sep: str = "\n") -> str:
    """The formats offering ``op``, for ``--help``: suffixes and label, one a line (or
    joined with ``sep``)."""
    rows = []
    for f in formats(op):
        where = ", ".join(list(f.suffixes) + list(f.filenames) + (["a folder"] if f.folder else []))
        rows.append(f"{where} ({f.label})")
    return sep.join(rows)


def _sniff(p: Path, candidates):
    try:
        with open(p, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError:
        return None
    return next((f for f in candidates if f.sniff is not None and f.sniff(head)), None)


def _expected(op) -> str:
    return " or ".join(suffixes(op))


def find_format(path, op: str | None = None) -> Format | None:
    """The format of ``path`` offering ``op``: a folder format for a folder; else the
    longest matching suffix (or exact name), the content sniffed where the suffix is
    missing, unknown or shared by several formats; None when no format claims it."""
    p = Path(path)
    cands = formats(op)
    if p.is_dir():
        return next((f for f in cands if f.folder), None)
    name = p.name.lower()
    scored = [(f.claims(name), f) for f in cands]
    best = max((s for s, _ in scored), default=0)
    top = [f for s, f in scored if s == best and s > 0]
    if len(top) == 1:
        return top[0]
    found = _sniff(p, top or cands) if p.is_file() else None
    return found or (top[0] if top else None)


def format_for(path, op: str | None = None) -> Format:
    """:func:`find_format`, raising a one-line :class:`FormatError` naming the file when
    no format claims it."""
    f = find_format(path, op)
    if f is None:
        p = Path(path)
        what = "folder" if p.is_dir() else f"file type {p.suffix or '(none)'!r}"
        raise FormatError(f"unknown {what}; expected {_expected(op)}", p)
    return f


def rig_format(spec) -> Format | None:
    """The format of ``spec`` when it names a rig: a file characters are read from that
    motion can also be written on (its own skeleton), i.e. a BVH file; else None (a
    bundled name, a character file).  By suffix, or content for a file without one."""
    f = find_format(str(spec), "load_character") if spec else None
    return f if f is not None and f.save_motion is not None else None


def _units(units):
    return None if units in (None, "auto") else units


def load_motion(path, units=None, mapping=None, progress=None) -> Loaded:
    """Read a motion file (a clip, a BVH take, ...): a :class:`Loaded` (clip, the
    character it was recorded on or None, the reader's report or None).

    ``units``: a BVH file's length unit (None or ``"auto"``: inferred); ``mapping``: a
    third-party BVH's mapping file; ``progress``: see :mod:`core.io.progress`."""
    p = Path(path)
    return format_for(p, "load_motion").load_motion(p, units=_units(units), mapping=mapping,
                                                    progress=progress)


def load_character(spec, units=None):
    """A character: a :class:`~core.model.character.Character` as is, a bundled name
    (case-insensitive), or a file any format reads characters from (a character file, a
    BVH skeleton, ...).  Bundled characters are shared: copy before changing them."""
    return _characters.get_character(spec, _units(units))


def _read_character_file(p: Path, units=None):
    """The file part of :func:`load_character` (the model's ``get_character`` calls it)."""
    f = find_format(p, "load_character")
    if f is None:
        if not p.exists():
            return _characters.load_file(p)   # "no bundled character named ... and no such file"
        format_for(p, "load_character")
    return f.load_character(p, units=_units(units))


def save_motion(path, clip, character=None, rig=None, units=None, header=True) -> list:
    """Write ``clip`` (on ``character``) in the format of ``path``'s suffix, atomically.
    ``rig``: a BVH file whose own skeleton a BVH output is written on; ``units``: the
    output's length unit (BVH; default metres); ``header``: our BVH header comment.
    Returns notes on what the output could not hold."""
    p = Path(path)
    name = p.name.lower()
    scored = [(f.claims(name), f) for f in formats("save_motion")]
    best = max((s for s, _ in scored), default=0)
    if best == 0:
        raise FormatError(f"output must end in {_expected('save_motion')}", p)
    f = next(f for s, f in scored if s == best)
    return f.save_motion(p, clip, character, rig=rig, units=_units(units), header=header) or []


def load_library(path, progress=None):
    """A library from its folder or its ``library.json``."""
    p = Path(path)
    return format_for(p, "load_library").load_library(p, progress=progress)


_characters.set_file_reader(_read_character_file)
