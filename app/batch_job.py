"""Qt-free retargeting jobs for the GUI: one clip, or a whole library to many targets.

Both are generators that yield progress and return their result
(``StopIteration.value``), so a superqt ``thread_worker`` can run them off the
GUI thread and stop them between yields.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from core.clip import now_iso
from core.library import slug, write_library
from core.retarget import RetargetSettings, direct, retarget_steps
from core.review.reviews import carry_reviews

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
    return Path(out_dir) / f"{slug(library.name or library.folder.name)}-{slug(target.name)}"


def batch_steps(library, source, targets, out_dir, method="paper", settings=None, should_stop=None):
    """Retarget every clip of ``library`` to each of ``targets`` and save one library per target.

    Yields ``(done, total, message, written)`` with ``done`` in clips (a float, the current
    clip's fraction included; ``written`` the folders written so far) and
    returns the list of folders written.  Each
    library is written with :func:`core.library.write_library`, atomically:
    ``should_stop()`` is polled between clips, so a cancelled batch leaves
    complete libraries only.
    """
    settings = settings or RetargetSettings()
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
        folder = output_folder(out_dir, library, target)
        prov = {"kind": "retargeted", "method": method, "from": library.name or str(library.folder),
                "source": source.name, "target": target.name, "created": now_iso(),
                "settings": settings.to_dict(), "tool": "signretarget batch",
                "parent": library.provenance}
        lib = write_library(folder, clips, name=f"{library.name} on {target.name}",
                            character=target.name, provenance=prov, should_stop=should_stop)
        if lib is None:
            return written
        carry_reviews(library.folder, folder, target.name)   # word reviews made on this target
        written.append(folder)
        yield (t_k + 1) * n, total, f"wrote {folder.name}", list(written)
    return written
