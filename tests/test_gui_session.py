"""The window as a view of its session (core.session): a panel that only listens to the
session sees every result -- the whole clip's and an edit's incremental one -- and the
window's state is the session's."""

import numpy as np
import pytest

from core.editing import SetKeys
from core.model.skeleton import dof
from core.retarget import retarget
from core.session import RESULT_INCREMENTAL, RESULT_WHOLE

pytestmark = pytest.mark.gui
EL = dof("r_elbow_flexion")


def test_a_session_listener_sees_whole_and_incremental_results(editing_window, qtbot, lib, open_word):
    w = editing_window
    s = w.session
    seen, opened, libraries = [], [], []
    s.result_changed.connect(lambda r, how: seen.append((r, how)))
    s.clip_opened.connect(opened.append)
    s.library_changed.connect(libraries.append)
    w.set_library(lib)
    assert libraries == [lib] and w.library is lib and s.reviews is not None
    open_word(w, "HEAD")
    qtbot.waitUntil(lambda: any(how == RESULT_WHOLE for _r, how in seen), timeout=60000)
    qtbot.waitUntil(lambda: w.editing._base is not None, timeout=30000)
    assert opened and opened[-1] is w.clip and s.word() == "HEAD"
    assert w.result is s.result and w.source is s.source and w.target is s.target
    assert s.document is w.editing.doc

    ed = w.editing
    with qtbot.waitSignal(ed.retargeted, timeout=30000):
        ed.push(SetKeys(ed.doc, [12], [EL], [1.4]))
    r, how = seen[-1]
    assert how == RESULT_INCREMENTAL and r is s.result is w.result
    full = retarget(ed.doc.clip, ed.doc.character, w.target)
    assert np.array_equal(r.clip.dof, full.clip.dof)
    assert np.array_equal(w.clip.dof, ed.doc.clip.dof) and w.clip is not ed.doc.clip
    with pytest.raises(AttributeError):
        w.clip = None                       # the window's state is read-only: change the session
