"""Progress reports of the readers (Qt-free).

A reader that can take long (:func:`core.formats.bvh.reader.read_bvh`,
:func:`core.formats.bvh.convert.clip_from_bvh`, :func:`core.model.library.load_library`)
takes an optional ``progress`` callable, called now and then with the fraction done
(a float from 0 to 1, never decreasing).  Whatever it raises propagates out of the
reader, which keeps nothing: raising :class:`core.errors.Cancelled` there is how a
caller (a GUI worker) cancels a read.

Long jobs are also written as step generators (they yield their progress and return
their result); :func:`run_to_end` runs one without a caller in between.
"""

from __future__ import annotations

#: a reader's per-record loop reports once per this many records (frames, entries)
EVERY = 512


def part(progress, start: float, end: float):
    """A progress callable that maps 0..1 to ``start..end`` of ``progress`` (one stage of
    a longer job), or ``None`` when ``progress`` is ``None``."""
    if progress is None:
        return None
    return lambda f: progress(start + (end - start) * f)


def report(progress, fraction: float) -> None:
    """Call ``progress(fraction)`` if there is a ``progress``."""
    if progress is not None:
        progress(fraction)


def run_to_end(steps):
    """Run the step generator ``steps`` to its end and return what it returns."""
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value
