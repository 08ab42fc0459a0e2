"""Batch tasks: a few clips of one library to one target, run anywhere.

A :class:`Task` names its inputs by path and its target as a Character, so it
pickles to a worker process or a Dask worker; :func:`run_task` retargets its
clips in one vectorised call (:func:`core.retarget.retarget_batch`) and writes
each result atomically.  The same tasks run serially give the same files.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..model.clip import now_iso
from ..model.library import INDEX, Entry, Library, load_library, slug

#: clips per task: large enough for the vectorised engine, small enough to spread
CHUNK = 8


@dataclass
class Task:
    """Clips ``files`` (entry file names) of the library at ``library`` to ``target``
    (a Character), written under ``out`` (the target's output folder)."""

    library: str
    files: list
    source: object
    target: object
    settings: object
    out: str


def output_folder(out_dir, library, target) -> Path:
    """Where the library retargeted to ``target`` is written."""
    return Path(out_dir) / f"{slug(library.name or library.folder.name)}-{slug(target.name)}"


def plan(library, source, targets, out_dir, settings, chunk=CHUNK, resume=True):
    """The tasks of a batch: per target, the library's clips in chunks of ``chunk``,
    without those already written (``resume``).  Returns (tasks, n_clips, n_skipped)."""
    tasks, n, skipped = [], 0, 0
    for target in targets:
        out = output_folder(out_dir, library, target)
        todo = [e.file for e in library.entries if not (resume and (out / e.file).is_file())]
        n += len(library.entries)
        skipped += len(library.entries) - len(todo)
        for a in range(0, len(todo), chunk):
            tasks.append(Task(str(library.folder), todo[a:a + chunk], source, target, settings, str(out)))
    return tasks, n, skipped


_LIBRARY = {}


def _library(folder):
    """The library at ``folder``, read once per process while its index is unchanged
    (a worker runs many tasks of the same library)."""
    key = (folder, (Path(folder) / INDEX).stat().st_mtime_ns)
    if key not in _LIBRARY:
        _LIBRARY.clear()
        lib = load_library(folder)
        _LIBRARY[key] = (lib, {e.file: e for e in lib.entries})
    return _LIBRARY[key]


def run_task(task: Task) -> list:
    """Retarget and write the task's clips, each as soon as it is done; returns the paths written."""
    from ..retarget import retarget_batch_iter
    lib, by_file = _library(task.library)
    clips = (lib.load(by_file[f]) for f in task.files)
    out = Path(task.out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for f, res in zip(task.files, retarget_batch_iter(clips, task.source, task.target, task.settings)):
        path = out / f
        path.parent.mkdir(parents=True, exist_ok=True)
        res.clip.save(path)
        written.append(str(path))
    return written


def write_index(library, source, target, out_dir, settings) -> Path | None:
    """The output library's index, once every clip of the target is written; returns
    the folder, or None while clips are missing."""
    from ..io.atomic import write_json_atomic
    out = output_folder(out_dir, library, target)
    if not all((out / e.file).is_file() for e in library.entries):
        return None
    entries = [Entry(e.gloss, e.meaning, e.contact_class, e.file, e.frames, e.fps) for e in library.entries]
    prov = {"kind": "retargeted", "method": settings.method, "from": library.name or str(library.folder),
            "source": source.name, "target": target.name, "created": now_iso(),
            "settings": settings.to_dict(), "tool": "signretarget batch", "parent": library.provenance}
    lib = Library(folder=out, name=f"{library.name} on {target.name}", character=target.name,
                  entries=entries, provenance=prov)
    write_json_atomic(out / INDEX, lib.index_dict())
    from ..model.reviews import carry_reviews
    carry_reviews(library.folder, out, target.name)   # the word reviews made on this target
    return out
