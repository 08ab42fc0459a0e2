"""The session model (core.session) driven headlessly: no window, no Qt.

A session opens a word of a library, gets a document, a target, a whole-clip result and
then an edit's incremental result; every listener sees each change through one event."""

import numpy as np
import pytest

from conftest import sweep_clip
from core.editing import SetKeys, open_document
from core.model.characters import get_character
from core.model.skeleton import DOF_INDEX
from core.retarget import retarget
from core.retarget.incremental import edited_frames, retarget_update
from core.model.reviews import load_reviews
from core.session import RESULT_INCREMENTAL, RESULT_WHOLE, Event, Session


def test_event_calls_its_callbacks_in_order_and_forgets_disconnected_ones():
    e, seen = Event("x"), []
    a = e.connect(lambda v: seen.append(("a", v)))
    e.connect(lambda v: seen.append(("b", v)))
    e.emit(1)
    e.disconnect(a)
    e.emit(2)
    assert seen == [("a", 1), ("b", 1), ("b", 2)]
    assert len(e) == 1


def test_events_cannot_be_replaced():
    s = Session()
    with pytest.raises(AttributeError):
        s.result_changed = Event()


def _recorder(session):
    log = []
    for name in ("clip_opened", "clip_changed", "document_changed", "source_changed",
                 "target_changed", "result_changed", "library_changed", "reviews_changed"):
        getattr(session, name).connect(lambda *a, name=name: log.append((name, a)))
    return log


def test_a_session_opens_a_word_retargets_it_and_takes_an_edits_incremental_result(small_library):
    joe, lisa = get_character("Joe"), get_character("Lisa")
    s = Session(source=joe)
    log = _recorder(s)
    lib = small_library
    s.set_library(lib)
    s.set_reviews(load_reviews(lib.folder))
    assert s.library is lib and s.reviews is not None
    assert [n for n, _ in log] == ["library_changed", "reviews_changed"]

    entry = lib.entry("HUMAN")
    clip = lib.load(entry)
    s.open_clip(clip, joe, gloss=entry.gloss)
    assert s.clip is clip and s.source is joe and s.word() == "HUMAN"
    assert log[-1] == ("clip_opened", (clip,))

    s.set_target(lisa, "Lisa")
    assert s.target is lisa and s.target_spec == "Lisa"

    results = []
    s.result_changed.connect(lambda r, how: results.append((r, how)))
    whole = retarget(s.clip, s.source, s.target)
    s.set_result(whole, RESULT_WHOLE)
    assert s.result is whole and s.result_how == RESULT_WHOLE

    doc = open_document(clip.copy(), joe, path=clip.path, library=s.in_library())
    s.set_document(doc)
    doc.stack.push(SetKeys(doc, [3], [DOF_INDEX["r_elbow_flexion"]], np.radians([[95.0]])))
    before = s.clip
    s.edit_clip(doc.clip.copy())
    assert log[-1][0] == "clip_changed" and s.clip is not before
    update = retarget_update(whole, s.clip, s.source, s.target, edited_frames(before, s.clip))
    s.set_result(update.result, RESULT_INCREMENTAL)
    # one event for both ways a result is computed
    assert [how for _r, how in results] == [RESULT_WHOLE, RESULT_INCREMENTAL]
    assert s.result is update.result
    full = retarget(s.clip, s.source, s.target)
    np.testing.assert_allclose(s.result.clip.dof, full.clip.dof, atol=1e-6)

    other = sweep_clip(8, gloss="OTHER")
    s.open_clip(other)
    assert s.result is None and s.source is joe and s.word() == ""
    assert log[-2] == ("result_changed", (None, "")) and log[-1] == ("clip_opened", (other,))
    with pytest.raises(ValueError):
        s.set_result(whole, "sideways")


def test_save_path_and_library_membership(small_library, tmp_path):
    lib = small_library
    s = Session(source=get_character("Joe"))
    s.set_library(lib)
    clip = sweep_clip(6, gloss="NEW")
    s.open_clip(clip)
    assert s.in_library() == ""
    changed = []
    s.clip_changed.connect(changed.append)
    s.set_clip_path(lib.folder / "new.sgclip")
    assert s.in_library() == str(lib.folder) and changed == [clip]
