"""Recovery files: the open document autosaved so that a crash loses at most a few seconds.

A recovery is two files in a recovery folder: ``<id>.sgclip`` (the clip as
edited, pins included) and ``<id>.json`` (what it belongs to: the original
path and library, the character with its edited sensitive points, the user
points, the id of the process that wrote it and when).  Both are written
atomically, the clip first.  :func:`pending` lists the recoveries left by
processes that are no longer running; :func:`restore` turns one back into a
document (modified, so that it must be saved); :func:`discard` removes it.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from ..io.atomic import write_json_atomic
from ..model.character import Character, ExtraPoint
from ..model.clip import EXTENSION, load_clip
from ..errors import SignRetargetError
from .commands import ClipData, ReplaceClip
from .document import Document

FORMAT = "signretarget-recovery"
VERSION = 1
#: environment variable naming the recovery folder (tests; otherwise the app picks one)
ENV = "SIGNRETARGET_RECOVERY_DIR"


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
    except (OSError, ValueError, TypeError):
        return False
    return True


def pending(folder, include_own: bool = False) -> list[Recovery]:
    """Recoveries in ``folder`` whose writer is no longer running (newest first).

    Unreadable pairs are skipped; a clip without its JSON side is incomplete
    (the writer died between the two writes) and also skipped.
    """
    folder = Path(folder)
    out = []
    for meta_path in folder.glob("*.json"):
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            continue
        rec = Recovery(meta_path.stem, folder, meta)
        if not rec.clip_path.exists():
            continue
        own = meta.get("pid") == os.getpid()
        if (own and not include_own) or (not own and _alive(meta.get("pid"))):
            continue
        out.append(rec)
    return sorted(out, key=lambda r: -float(r.meta.get("time") or 0))


def restore(rec: Recovery) -> Document:
    """The document of a recovery: the last saved file's content (when it still
    exists) with the recovered motion on top as one undoable step, so it shows as
    modified; the character and user points as they were being edited."""
    try:
        clip = load_clip(rec.clip_path)
        character = Character.from_dict(rec.meta["character"])
        if not character.extra_points:   # recoveries of version 0.2 kept them beside the character
            character.extra_points = [ExtraPoint(n, p["joint"], tuple(p["offset"]))
                                      for n, p in (rec.meta.get("extra_points") or {}).items()]
    except (KeyError, TypeError, SignRetargetError) as e:
        raise SignRetargetError(f"recovery {rec.id} cannot be read: {e}") from None
    path = str(rec.meta.get("path") or "")
    base = clip
    if path and Path(path).exists():
        try:
            base = load_clip(path)
        except SignRetargetError:
            base = clip
    base.path = path
    base.gloss, base.meaning, base.contact_class = clip.gloss, clip.meaning, clip.contact_class
    doc = Document(clip=base, character=character, settings=dict(rec.meta.get("settings") or {}),
                   path=path, library=str(rec.meta.get("library") or ""))
    doc.stack.push(ReplaceClip(doc, ClipData.of(clip), "Recovered edits"))
    return doc


def discard(rec: Recovery) -> None:
    """Remove a recovery's files."""
    for p in (rec.meta_path, rec.clip_path):
        p.unlink(missing_ok=True)
