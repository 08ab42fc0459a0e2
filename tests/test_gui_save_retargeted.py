"""File > Save retargeted version... is enabled as soon as the word is retargeted, however it
was opened (issue 24.5: it stayed disabled after "Retargeted." until an unrelated action)."""

import pytest

from conftest import sweep_clip
from core.editing import open_document, recovery
from core.formats.bvh.convert import write_clip_bvh
from core.model.characters import get_character

pytestmark = pytest.mark.gui


def retargeted(qtbot, w, timeout=60000):
    """Wait until the whole clip is retargeted (the result on show, the worker idle)."""
    qtbot.waitUntil(lambda: w.session.result is not None and not w.runner.running and not w.opening(),
                    timeout=timeout)


def save_enabled(w) -> bool:
    return w.editing.actions["save_retargeted"].isEnabled()


def test_enabled_after_a_library_word_is_retargeted(editing_window, qtbot, small_library, open_word):
    w = editing_window
    w.set_library(small_library)
    w.set_target("Lisa")
    open_word(w, "EYE")
    retargeted(qtbot, w)
    assert save_enabled(w)
    w.set_target("Jali")                 # a new target: disabled until its result is in
    retargeted(qtbot, w)
    assert w.session.target.name == "Jali" and save_enabled(w)


def test_enabled_after_a_bvh_file_is_retargeted(editing_window, qtbot, tmp_path, open_file):
    w = editing_window
    w.set_target("Lisa")
    path = tmp_path / "wave.bvh"
    write_clip_bvh(path, sweep_clip(20, gloss="WAVE"), get_character("Joe"))
    open_file(w, path)
    retargeted(qtbot, w)
    assert save_enabled(w)


def test_enabled_after_a_recovery_is_retargeted(editing_window, qtbot, tmp_path):
    w = editing_window
    w.set_target("Lisa")
    doc = open_document(sweep_clip(16, gloss="KEPT"), get_character("Joe"))
    rec = recovery.write(doc, tmp_path / "recovery", "crashed-0")
    assert w.editing.recover(rec)
    retargeted(qtbot, w)
    assert w.editing.doc.clip.gloss == "KEPT" and save_enabled(w)
