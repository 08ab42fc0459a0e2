"""The motion each trial of a study plays: standard clip, direct copy or retargeted clip."""

from __future__ import annotations

from ..model.characters import get_character
from ..errors import SignRetargetError
from ..io.progress import run_to_end
from ..model.library import bundled_library, load_library
from ..retarget import direct


def study_library(study, library=None):
    """The library of ``study`` (``library`` given: used as is)."""
    if library is not None:
        return library
    return load_library(study.library) if study.library else bundled_library()


def prepare_steps(library, study):
    """Compute the clip of every trial; yields ``(done, total, message)``.

    Returns ``{trial id: Clip}`` (the clip on the trial's character:
    ``clip.character`` names it).  Retargeting runs once per target for all
    the study's words (:func:`core.retarget.retarget_batch`).
    """
    from ..retarget import retarget_batch
    source = get_character(library.character)
    try:
        clips = {w: library.load(w) for w in study.words}
    except KeyError as e:
        raise SignRetargetError(f"the study's word is not in library {library.folder}: {e}") from None
    trials = study.trials()
    out, total = {}, len(study.targets) + 1
    for t in trials:
        if t.condition == "standard":
            out[t.id] = clips[t.word]
    for k, name in enumerate(study.targets):
        yield k, total, f"preparing {name}"
        target = get_character(name)
        mine = [t for t in trials if t.target == name]
        if any(t.condition == "retargeted" for t in mine):
            done = retarget_batch([clips[w] for w in study.words], source, target)
            after = {w: r.clip for w, r in zip(study.words, done)}
        for t in mine:
            if t.condition == "direct":
                out[t.id] = direct(clips[t.word], target)
            elif t.condition == "retargeted":
                out[t.id] = after[t.word]
    yield total, total, "ready"
    return out


def prepare(library, study) -> dict:
    """:func:`prepare_steps` run to the end."""
    return run_to_end(prepare_steps(library, study))
