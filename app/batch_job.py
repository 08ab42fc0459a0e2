"""Qt-free retargeting jobs for the GUI: one clip, or a whole library to many targets.

Both are generators that yield progress and return their result
(``StopIteration.value``), so a superqt ``thread_worker`` can run them off the
GUI thread and stop them between yields.
"""

from __future__ import annotations

import importlib.util
import tempfile
from pathlib import Path

from core.batch import run_batch
from core.batch.tasks import output_folder as core_output_folder
from core.model.clip import now_iso
from core.model.library import load_library, write_library
from core.retarget import RetargetSettings, direct, retarget_steps
from core.model.reviews import carry_reviews

METHODS = ("paper", "direct")


def engine_available() -> bool:
    """Whether the retargeting engine (``core.retarget.pipeline``) is installed."""
    try:
        return importlib.util.find_spec("core.retarget.pipeline") is not None
    except (ImportError, ValueError):
        return False


def clip_steps(clip, source, target, method="paper", settings=None):
    """Retarget one clip; yields ``(done, total)``; returns ``(Clip, RetargetResult | None)``.

    ``method="direct"`` copies the joint angles (the paper's "before").
    """
    if method == "direct":
        yield 0, 1
        out = direct(clip, target)
        yield 1, 1
        return out, None
    result = yield from retarget_steps(clip, source, target, settings or RetargetSettings())
    return result.clip, result


def output_folder(out_dir, library, target) -> Path:
    """Where the library retargeted to ``target`` is written."""
    return core_output_folder(out_dir, library, target)


def _provenance(library, source, target, method, settings):
    return {"kind": "retargeted", "method": method, "from": library.name or str(library.folder),
            "source": source.name, "target": target.name, "created": now_iso(),
            "settings": settings.to_dict(), "tool": "signretarget batch",
            "parent": library.provenance}


def batch_steps(library, source, targets, out_dir, method="paper", settings=None, should_stop=None,
                workers=None):
    """Retarget every clip of ``library`` to each of ``targets`` and save one library per target.

    Yields ``(done, total, message, written)`` with ``done`` in clips (``written``
    the folders written so far) and returns the list of folders written.  The
    retargeting runs on all cores (``workers`` processes) through
    :func:`core.batch.run_batch`, the same code as ``signretarget batch``, into a
    temporary folder; each library is then written with
    :func:`core.model.library.write_library`, atomically.  ``should_stop()`` is polled
    between clips, so a cancelled batch leaves complete libraries only.
    """
    settings = settings or RetargetSettings()
    if method != "paper":
        return (yield from _serial_steps(library, source, targets, out_dir, method, settings, should_stop))
    total = len(library.entries) * len(targets)
    with tempfile.TemporaryDirectory(prefix="signretarget-batch-") as stage:
        gen = run_batch(library, targets, stage, source=source, settings=settings, workers=workers,
                        should_stop=should_stop)
        try:
            while True:
                try:
                    done, _, message = next(gen)
                except StopIteration as stop:
                    staged = stop.value
                    break
                yield done, total, message, []
        finally:
            gen.close()      # its processes end before their staging folder is removed
        if len(staged) < len(targets):
            return []
        written = []
        for target, folder in zip(targets, staged):
            clips = [c for _, c in load_library(folder).clips()]
            out = _write(library, source, target, out_dir, method, settings, clips, should_stop)
            if out is None:
                return written
            written.append(out)
            yield total, total, f"wrote {out.name}", list(written)
    return written


def _write(library, source, target, out_dir, method, settings, clips, should_stop):
    """One output library, atomically, with the word reviews made on this target."""
    folder = output_folder(out_dir, library, target)
    lib = write_library(folder, clips, name=f"{library.name} on {target.name}", character=target.name,
                        provenance=_provenance(library, source, target, method, settings),
                        should_stop=should_stop)
    if lib is None:
        return None
    carry_reviews(library.folder, folder, target.name)   # word reviews made on this target
    return folder


def _serial_steps(library, source, targets, out_dir, method, settings, should_stop):
    """:func:`batch_steps` clip by clip in this thread (the direct copy: no engine)."""
    n = len(library.entries)
    total = n * len(targets)
    written = []
    for t_k, target in enumerate(targets):
        clips = []
        for c_k, entry in enumerate(library.entries):
            base = t_k * n + c_k
            yield base, total, f"{entry.gloss} -> {target.name}", list(written)
            clip = library.load(entry)
            steps = clip_steps(clip, source, target, method, settings)
            while True:
                try:
                    done, tot = next(steps)
                except StopIteration as stop:
                    out, _ = stop.value
                    break
                yield (base + (done / tot if tot else 0.0), total, f"{entry.gloss} -> {target.name}",
                       list(written))
            clips.append(out)
        if should_stop is not None and should_stop():
            return written
        folder = _write(library, source, target, out_dir, method, settings, clips, should_stop)
        if folder is None:
            return written
        written.append(folder)
        yield (t_k + 1) * n, total, f"wrote {folder.name}", list(written)
    return written
