"""Recovery files: the open document autosaved so that a crash loses at most a few seconds.

A recovery is two files in a recovery folder: ``<id>.sgclip`` (the clip as
edited, pins included) and ``<id>.json`` (what it belongs to: the original
path and library, the character with its edited sensitive points, the user
points, the id of the process that wrote it and when).  Both are written
atomically, the clip first.  :func:`pending` lists the recoveries left by
processes that are no longer running; :func:`restore` turns one back into a
document (modified, so that it must be saved); :func:`discard` removes it.

A recovery folder may hold anything (a damaged file, another program's file, a FIFO):
:func:`scan` reads only regular files of bounded size (:data:`MAX_META_BYTES`,
non-blocking open), checks the JSON side against :data:`META_SCHEMA` (types and
ranges) and builds the whole document once, so that what it lists can be restored;
each file it skips is a one-line note (:attr:`Scan.skipped`).  :func:`restore`
validates again before it builds the document and raises only
:class:`~core.errors.SignRetargetError`.  Both run off the GUI thread in the app.
"""

from __future__ import annotations

import os
import stat
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from ..io import jsonio
from ..io.atomic import write_json_atomic
from ..io.schema import check
from ..model.character import MAX_EXTRA_POINTS, Character
from ..model.clip import EXTENSION, load_clip
from ..errors import SignRetargetError
from .commands import ClipData, ReplaceClip
from .document import Document

FORMAT = "signretarget-recovery"
VERSION = 1
#: environment variable naming the recovery folder (tests; otherwise the app picks one)
ENV = "SIGNRETARGET_RECOVERY_DIR"
WHAT = "recovery file"
#: the JSON side holds a character (about 20 kB) and a few strings
MAX_META_BYTES = 4 * 1024 * 1024
MAX_DEPTH = 16
#: the most files a recovery folder is searched through (newest kept)
MAX_FILES = 1000
_TEXT = {"type": "string", "maxLength": 4096}
_SCALAR = {"type": ["string", "number", "boolean", "null"]}
#: what the JSON side of a recovery holds: types and ranges (the character is checked by
#: :meth:`core.model.character.Character.from_dict`)
META_SCHEMA = {
    "type": "object",
    "required": ["format", "character"],
    "properties": {
        "format": {"const": FORMAT, "x-message": f"must be {FORMAT!r}"},
        "version": {"type": "integer", "minimum": 0, "maximum": VERSION,
                    "x-message": f"must be a version number up to {VERSION}"},
        "title": _TEXT, "path": _TEXT, "library": _TEXT,
        "pid": {"type": "integer", "minimum": 0, "maximum": 2 ** 31 - 1,
                "x-message": "must be a process id"},
        "time": {"type": "number", "minimum": 0, "maximum": 1e11,
                 "x-message": "must be a time in seconds"},
        "settings": {"type": "object", "maxProperties": 100, "additionalProperties": _SCALAR},
        "character": {"type": "object"},
        "extra_points": {   # recoveries of version 0.2 kept them beside the character
            "type": ["object", "null"], "maxProperties": MAX_EXTRA_POINTS,
            "additionalProperties": {
                "type": "object", "required": ["joint", "offset"],
                "properties": {"joint": {"type": "string", "maxLength": 200},
                               "offset": {"type": "array", "minItems": 3, "maxItems": 3,
                                          "items": {"type": "number"},
                                          "x-message": "must be 3 numbers (metres)"}}}},
    },
}


@dataclass
class Recovery:
    """One recovery on disk: ``meta`` is the JSON side, ``clip_path`` the clip."""

    id: str
    folder: Path
    meta: dict

    @property
    def clip_path(self) -> Path:
        return self.folder / (self.id + EXTENSION)

    @property
    def meta_path(self) -> Path:
        return self.folder / (self.id + ".json")

    @property
    def title(self) -> str:
        return str(self.meta.get("title") or self.id)


def new_id() -> str:
    return uuid.uuid4().hex[:12]


def write(doc: Document, folder, rid: str) -> Recovery:
    """Write (or overwrite) recovery ``rid`` of ``doc`` in ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rec = Recovery(rid, folder, {
        "format": FORMAT, "version": VERSION, "title": doc.title, "path": doc.path,
        "library": doc.library, "pid": os.getpid(), "time": time.time(),
        "settings": doc.settings, "character": doc.character.to_dict()})
    doc.clip.copy(path="").save(rec.clip_path)
    write_json_atomic(rec.meta_path, rec.meta)
    return rec


def _alive(pid) -> bool:
    try:
        os.kill(int(pid), 0)
    except (OSError, ValueError, TypeError, OverflowError):
        return False
    return True


@dataclass
class Scan:
    """What a recovery folder holds: ``found`` (restorable, newest first) and
    ``skipped`` (one line per file that was not: its name and why)."""

    found: list = field(default_factory=list)
    skipped: list = field(default_factory=list)


def read_meta(path) -> dict:
    """The JSON side of a recovery, checked (regular file, size, depth, schema)."""
    meta = jsonio.load_json(path, WHAT, max_bytes=MAX_META_BYTES, max_depth=MAX_DEPTH)
    check(meta, META_SCHEMA, path, WHAT)
    return meta


def scan(folder, include_own: bool = False) -> Scan:
    """The recoveries in ``folder`` whose writer is no longer running, each checked by
    building its document; every other recovery file is a note in ``skipped``.

    A clip without its JSON side is incomplete (the writer died between the two
    writes) and skipped without a note.  Never raises for what the folder holds.
    """
    folder, out = Path(folder), Scan()
    try:
        names = sorted(e.name for e in os.scandir(folder) if e.name.endswith(".json"))[:MAX_FILES]
    except OSError:
        return out
    for name in names:
        meta_path = folder / name
        try:
            meta = read_meta(meta_path)
            rec = Recovery(meta_path.stem, folder, meta)
            if not _is_regular(rec.clip_path):
                continue
            own = meta.get("pid") == os.getpid()
            if (own and not include_own) or (not own and _alive(meta.get("pid"))):
                continue
            _build(rec)
        except SignRetargetError as e:
            out.skipped.append(str(e))
            continue
        except Exception as e:       # noqa: BLE001 -- whatever a file holds: skipped, said
            out.skipped.append(f"{meta_path}: {WHAT} cannot be read ({type(e).__name__}: {e})")
            continue
        out.found.append(rec)
    out.found.sort(key=lambda r: -float(r.meta.get("time") or 0))
    return out


def _is_regular(p: Path) -> bool:
    try:
        return stat.S_ISREG(os.stat(p).st_mode)
    except (OSError, ValueError):
        return False


def pending(folder, include_own: bool = False) -> list[Recovery]:
    """Recoveries in ``folder`` whose writer is no longer running (newest first);
    unreadable ones are skipped (:func:`scan` says why)."""
    return scan(folder, include_own).found


def _character(rec: Recovery) -> Character:
    d = dict(rec.meta["character"])
    legacy = rec.meta.get("extra_points")
    if legacy and not d.get("extra_points"):
        d["extra_points"] = [{"name": n, "joint": p["joint"], "offset": p["offset"]}
                             for n, p in legacy.items()]
    return Character.from_dict(d, rec.meta_path)


def _build(rec: Recovery) -> Document:
    """The document of a checked recovery (:func:`restore` without the re-check)."""
    clip = load_clip(rec.clip_path)
    character = _character(rec)
    path = str(rec.meta.get("path") or "")
    base = clip
    if path:
        try:
            if Path(path).exists():
                base = load_clip(path)
        except (SignRetargetError, OSError, ValueError):
            base = clip
    base.path = path
    base.gloss, base.meaning, base.contact_class = clip.gloss, clip.meaning, clip.contact_class
    doc = Document(clip=base, character=character, settings=dict(rec.meta.get("settings") or {}),
                   path=path, library=str(rec.meta.get("library") or ""))
    doc.stack.push(ReplaceClip(doc, ClipData.of(clip), "Recovered edits"))
    return doc


def restore(rec: Recovery) -> Document:
    """The document of a recovery: the last saved file's content (when it still
    exists) with the recovered motion on top as one undoable step, so it shows as
    modified; the character and user points as they were being edited.

    The files are read and checked again first (they may have changed since
    :func:`scan`); any problem is a :class:`SignRetargetError` naming the file, and no
    document is made."""
    try:
        meta = read_meta(rec.meta_path)
        if not _is_regular(rec.clip_path):
            raise SignRetargetError(f"{rec.clip_path}: the recovered clip is missing")
        return _build(Recovery(rec.id, rec.folder, meta))
    except SignRetargetError as e:
        raise SignRetargetError(f"recovery {rec.id} cannot be read: {e}") from None
    except Exception as e:       # noqa: BLE001 -- a file's content must not escape as a crash
        raise SignRetargetError(f"recovery {rec.id} cannot be read: {rec.meta_path}: "
                                f"{type(e).__name__}: {e}") from None


def discard(rec: Recovery) -> None:
    """Remove a recovery's files."""
    for p in (rec.meta_path, rec.clip_path):
        p.unlink(missing_ok=True)
