"""Saving a document: the clip file, its library entry, the retargeted version, BVH.

Every write is atomic (through :meth:`core.model.clip.Clip.save`,
:func:`core.io.atomic.write_json_atomic` and :func:`core.formats.bvh.reader.write_bvh`): a
failure leaves the previous file as it was.  A save marks the document clean.

The installed resources (the bundled library and characters) and read-only files,
folders and libraries are never written: every save here checks its target first
(:func:`check_target`, :class:`ProtectedTarget`).  A document that came from such a
place is saved as the user's own copy in the user's data folder
(:func:`needs_own_copy`, :func:`own_copy_path`).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SignRetargetError
from ..io.atomic import write_json_atomic
from ..io.userdata import edits_dir, protected_reason
from ..model.clip import EXTENSION, Clip
from ..model.library import INDEX, Entry, load_library, slug

BVH = ".bvh"


class ProtectedTarget(SignRetargetError, PermissionError):
    """A save aimed at the installed resources or at a read-only file, folder or library."""


def check_target(path) -> None:
    """Raise :class:`ProtectedTarget` when ``path`` may not be written."""
    why = protected_reason(path)
    if why:
        raise ProtectedTarget(f"{path}: not saved: {why}; save your copy elsewhere "
                              f"(Save As opens in {edits_dir()})")


def needs_own_copy(doc) -> bool:
    """Whether Save must not go where the document came from (a bundled or read-only word
    or library): it goes to the user's own copy (:func:`own_copy_path`) instead."""
    if doc.library and protected_reason(Path(doc.library) / INDEX):
        return True
    return bool(doc.path) and bool(protected_reason(with_extension(doc.path, EXTENSION)))


def own_copy_path(doc) -> Path:
    """A new file name for the user's copy of ``doc`` in the user's data folder
    (``<data>/edits/eye-edited.sgclip``, ``eye-edited-2.sgclip``, ...): never an existing
    file, never the original's name."""
    folder = edits_dir()
    stem = Path(doc.path).stem if doc.path else slug(doc.clip.gloss or "untitled")
    base = f"{stem}-edited"
    name, k = base + EXTENSION, 2
    while (folder / name).exists():
        name, k = f"{base}-{k}{EXTENSION}", k + 1
    return folder / name


def with_extension(path, ext: str) -> Path:
    """``path`` with ``ext`` appended when it does not already end with it (any case)."""
    p = Path(path)
    return p if p.suffix.lower() == ext else p.with_name(p.name + ext)


def _stamped(doc) -> Clip:
    """The clip as saved: provenance ``edited`` (keeping what it was edited from)."""
    c = doc.clip
    prov = c.provenance or {}
    if doc.stack.index and prov.get("kind") != "edited":
        c.provenance = {"kind": "edited", "from": prov}
    return c


def save_clip(doc, path=None) -> Path:
    """Save the clip to ``path`` (default: where it came from); ``.sgclip`` is added
    when missing.  A clip inside a library folder also updates its library entry."""
    if not str(path or doc.path):
        raise ValueError("the document has no file yet: give a path (Save As)")
    target = with_extension(path or doc.path, EXTENSION)
    check_target(target)
    clip = _stamped(doc)
    lib_folder = target.parent if (target.parent / INDEX).exists() else None
    if lib_folder is not None:
        save_to_library(doc, lib_folder, file=target.name)
        return target
    clip.save(target)
    doc.path, doc.library = str(target), ""
    doc.stack.set_clean()
    return target


def save_to_library(doc, folder, gloss: str | None = None, file: str | None = None) -> Path:
    """Save the clip into the library at ``folder`` and update its index atomically.

    The entry is the one with the clip's file name ``file`` (or the entry of
    ``gloss``, default the clip's gloss); when there is none a new word is
    added under a file name made from the gloss (never overwriting another
    word's file).  Giving a new ``gloss`` saves the clip as a new word.
    """
    check_target(Path(folder) / INDEX)
    lib = load_library(folder)
    clip = _stamped(doc)
    if gloss:
        clip.gloss = gloss
    entry = _find(lib, file, clip.gloss if not file else None)
    if entry is None:
        entry = Entry(clip.gloss, clip.meaning, clip.contact_class,
                      file or _free_name(lib, clip.gloss), clip.n_frames, clip.fps)
        lib.entries.append(entry)
    entry.gloss, entry.meaning, entry.contact_class = clip.gloss, clip.meaning, clip.contact_class
    entry.frames, entry.fps = clip.n_frames, clip.fps
    path = lib.clip_path(entry)
    check_target(path)
    clip.save(path)
    write_json_atomic(lib.folder / INDEX, lib.index_dict())
    doc.path, doc.library = str(path), str(lib.folder)
    doc.stack.set_clean()
    return path


def _find(lib, file, gloss):
    for e in lib.entries:
        if (file and e.file == file) or (gloss and e.gloss.lower() == gloss.lower()):
            return e
    return None


def _free_name(lib, gloss) -> str:
    used = {e.file for e in lib.entries} | {p.name for p in lib.folder.glob("*" + EXTENSION)}
    base, k = slug(gloss), 2
    name = base + EXTENSION
    while name in used:
        name, k = f"{base}-{k}{EXTENSION}", k + 1
    return name


def save_retargeted(clip: Clip, path) -> Path:
    """Save a retargeted clip (``RetargetResult.clip``) to ``path`` (``.sgclip`` added)."""
    target = with_extension(path, EXTENSION)
    check_target(target)
    clip.save(target)
    return target


def retargeted_name(doc, target_name: str) -> str:
    """The default file name of the document's retargeted version: ``eye.Lisa.sgclip``."""
    stem = Path(doc.path).stem if doc.path else slug(doc.clip.gloss)
    return f"{stem}.{target_name}{EXTENSION}"


def export_bvh(clip: Clip, character, path, units: str = "m") -> Path:
    """Write ``clip`` on ``character`` as BVH (``.bvh`` added when missing)."""
    from .. import formats
    target = with_extension(path, BVH)
    check_target(target)
    formats.save_motion(target, clip, character, units=units)
    return target
