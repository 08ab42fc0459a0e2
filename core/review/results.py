"""The results of a recognition study from its session files: merged, summarised, and the
automatic recognizer's rates on the same trials (what ``signretarget review-report`` prints
and the Review panel's results dialog shows)."""

from __future__ import annotations


def build_result(paths, library=None, recognizer=True, say=print):
    """Merge ``paths`` and summarise; returns the result dict of :func:`core.review.stats.summarise`."""
    from .merge import merge_sessions
    from .stats import recognizer_rates, summarise
    from .stimuli import prepare, study_library
    merged = merge_sessions(paths)
    rz = None
    if recognizer:
        lib = study_library(merged.study, library)
        say(f"review-report: automatic recognizer on {len(merged.study.trials())} trials")
        rz = recognizer_rates(lib, merged.study, prepare(lib, merged.study))
    return summarise(merged, rz)
