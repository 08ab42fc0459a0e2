"""Sign libraries: a folder of clips plus an index (``library.json``).

Index format ``signretarget-library`` version 1::

    {"format": "signretarget-library", "version": 1, "name": "...",
     "character": "Joe", "provenance": {...},
     "entries": [{"gloss": "EYE", "meaning": "...", "contact_class": "hand-head",
                  "file": "eye.sgclip", "frames": 45, "fps": 30.0}, ...]}

Writing a whole library goes to a temporary sibling folder that is exchanged
with the old one in one atomic step at the end, so a cancelled, failed or killed
batch never leaves a half-written library, nor a moment without one.
"""

from __future__ import annotations

import math
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from .. import io
from ..io.progress import EVERY, report
from ..io.atomic import clean_leftovers, make_temp_folder, replace_folder, write_json_atomic
from .clip import EXTENSION, MAX_CLIP_BYTES, Clip, load_clip
from ..errors import FormatError
from ..version import software

FORMAT = "signretarget-library"
VERSION = 1
INDEX = "library.json"
WHAT = "library index"
#: library indexes larger than this are refused before reading
MAX_INDEX_BYTES = 64 * 1024 * 1024


@dataclass
class Entry:
    gloss: str
    meaning: str
    contact_class: str
    file: str
    frames: int
    fps: float

    def to_dict(self):
        return dict(gloss=self.gloss, meaning=self.meaning, contact_class=self.contact_class,
                    file=self.file, frames=self.frames, fps=self.fps)


@dataclass
class Library:
    folder: Path
    name: str = ""
    character: str = "Joe"
    entries: list = field(default_factory=list)
    provenance: dict = field(default_factory=dict)
    #: one line per entry whose index disagreed with its clip and was repaired from it
    notes: list = field(default_factory=list)

    def __len__(self):
        return len(self.entries)

    def glosses(self):
        return [e.gloss for e in self.entries]

    def entry(self, gloss: str) -> Entry:
        for e in self.entries:
            if e.gloss.lower() == gloss.lower():
                return e
        raise KeyError(f"no word {gloss!r} in library {self.folder}")

    def clip_path(self, entry: Entry) -> Path:
        """The entry's file; FormatError if it resolves (symlinks followed) outside the folder."""
        return io.contained_file(entry.file, self.folder, [self.folder], self.folder / INDEX,
                                 WHAT, "file")

    def load(self, gloss_or_entry) -> Clip:
        e = gloss_or_entry if isinstance(gloss_or_entry, Entry) else self.entry(gloss_or_entry)
        clip = load_clip(self.clip_path(e))
        note = _agree(e, clip.gloss, clip.n_frames, clip.fps)   # the clip changed since
        if note:
            self.notes.append(note)
        return clip

    def clips(self):
        for e in self.entries:
            yield e, self.load(e)

    def index_dict(self):
        return {"format": FORMAT, "version": VERSION, "name": self.name,
                "character": self.character,
                "provenance": {**self.provenance, "software": software()},
                "entries": [e.to_dict() for e in self.entries]}


def slug(gloss: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "-", gloss.lower()).strip("-")
    return s or "clip"


def load_library(folder, progress=None) -> Library:
    """Load a library folder (or its ``library.json``); raises FormatError.

    The index is validated against ``core/io/schemas/library.schema.json``; entry
    files must be relative paths that stay inside the folder.  ``progress``: called
    now and then with the fraction of the entries checked (0..1), see
    :mod:`core.io.progress`; what it raises (:class:`core.errors.Cancelled`) propagates.
    """
    folder = Path(folder)
    if folder.is_file():
        folder = folder.parent
    index = folder / INDEX
    if not index.exists():
        raise FormatError(f"not a library folder (no {INDEX})", folder)
    clean_leftovers(folder)
    io.contained_file(INDEX, folder, [folder], index, WHAT)
    d = io.load_json(index, WHAT, schema="library", max_bytes=MAX_INDEX_BYTES)
    entries = []
    n = len(d["entries"])
    for k, e in enumerate(d["entries"]):
        if k % EVERY == 0:
            report(progress, k / n)
        if os.path.isabs(e["file"]) or ".." in Path(e["file"]).parts:
            io.fail(index, WHAT, f"entries[{k}].file", "points outside the library folder")
        io.contained_file(e["file"], folder, [folder], index, WHAT, f"entries[{k}].file")
        entries.append(Entry(gloss=e["gloss"], meaning=e.get("meaning", ""),
                             contact_class=e.get("contact_class", "none"), file=e["file"],
                             frames=e.get("frames", 0), fps=float(e.get("fps", 30.0))))
    notes = []
    for e, given in zip(entries, d["entries"]):   # issue 25.4: the index never shows
        note = _check_entry(folder, e)             # numbers its clips do not have
        if note and "frames" in given and "fps" in given:
            notes.append(note)
    return Library(folder=folder, name=d.get("name", folder.name),
                   character=d.get("character", "Joe"), entries=entries,
                   provenance=dict(d.get("provenance") or {}), notes=notes)


def _clip_summary(path: Path):
    """(gloss, frames, fps) of a clip file, read quickly (plain JSON, no validation), or
    None when it cannot be read that way (the full load reports why, naming the file)."""
    import json
    try:
        if not path.is_file():
            return None
        d = json.loads(io.read_bytes(path, "clip file", MAX_CLIP_BYTES))
        frames, fps, gloss = d["frames"], d["fps"], d.get("gloss", "")
    except Exception:   # noqa: BLE001 -- any defect is reported by load_clip later
        return None
    if not (isinstance(frames, list) and type(fps) in (int, float) and isinstance(gloss, str)):
        return None
    return gloss, len(frames), float(fps)


def _agree(e: Entry, gloss: str, frames: int, fps: float) -> str | None:
    """Repair ``e`` from its clip's values; a one-line note of what differed, or None."""
    diff = []
    if e.gloss != gloss and gloss:
        diff.append(f"gloss {e.gloss!r} -> {gloss!r}")
        e.gloss = gloss
    if e.frames != frames:
        diff.append(f"frames {e.frames} -> {frames}")
        e.frames = frames
    if not math.isclose(e.fps, fps, rel_tol=1e-9, abs_tol=1e-9):
        diff.append(f"fps {e.fps:g} -> {fps:g}")
        e.fps = fps
    if not diff:
        return None
    return (f"{e.file}: the library index disagreed with the clip; shown from the clip: "
            + ", ".join(diff))


def _check_entry(folder: Path, e: Entry) -> str | None:
    got = _clip_summary(folder / e.file)
    return None if got is None else _agree(e, *got)


def write_library(folder, clips, name="", character="Joe", provenance=None,
                  should_stop=None) -> Library:
    """Write ``clips`` (iterable of Clip) as a library at ``folder``, atomically.

    The library is built in a temporary sibling folder (``.<name>.sr-tmp-<pid>-...``)
    and put in place with :func:`core.io.atomic.replace_folder`: an existing library
    is exchanged with the new one in one step, so there is a complete library at
    ``folder`` at every instant.  ``should_stop()`` is polled between clips; when
    it returns True the partial output is removed and ``None`` is returned,
    leaving any previous library at ``folder`` untouched.  An existing ``folder``
    that is not a library (no ``library.json``) and not empty is never replaced.
    """
    folder = Path(folder)
    _refuse_foreign(folder)
    tmp = make_temp_folder(folder)
    try:
        entries, used = [], set()
        for clip in clips:
            if should_stop is not None and should_stop():
                shutil.rmtree(tmp, ignore_errors=True)
                return None
            base = slug(clip.gloss)
            fn, k = base + EXTENSION, 2
            while fn in used:
                fn, k = f"{base}-{k}{EXTENSION}", k + 1
            used.add(fn)
            clip.save(tmp / fn)
            entries.append(Entry(clip.gloss, clip.meaning, clip.contact_class, fn,
                                 clip.n_frames, clip.fps))
        lib = Library(folder=folder, name=name or folder.name, character=character,
                      entries=entries, provenance=provenance or {})
        index = lib.index_dict()
        write_json_atomic(tmp / INDEX, index)
        lib.provenance = index["provenance"]
        replace_folder(tmp, folder)
        return lib
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _refuse_foreign(folder: Path) -> None:
    """FormatError if ``folder`` holds something that is not a library."""
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise FormatError("exists and is not a library folder; not replacing it", folder)
    if folder.is_dir() and not (folder / INDEX).exists() and any(folder.iterdir()):
        raise FormatError(f"exists, is not empty and is not a library (no {INDEX}); "
                          "not replacing it", folder)


def bundled_library() -> Library:
    from ..io.resources import library_dir
    return load_library(library_dir())
