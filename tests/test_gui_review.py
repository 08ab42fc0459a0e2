"""The blind trial window driven by a scripted reviewer; the condition stays hidden."""

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QAbstractButton, QLabel, QLineEdit, QWidget

from app.review.trial_window import TrialWindow
from core.review.session import Session, read_events
from core.review.study import make_study

pytestmark = pytest.mark.gui


@pytest.fixture
def session(tmp_path, lib):
    st = make_study(lib, ["Lisa"], ("direct", "retargeted"), "sample", 5, seed=11)
    return Session.create(tmp_path / "anna.review.jsonl", st, "anna")


@pytest.fixture
def window(qtbot, session, lib):
    w = TrialWindow(session, lib)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.activateWindow()
    qtbot.waitUntil(lambda: w.ready and w.trial is not None, timeout=30000)
    qtbot.waitUntil(w.isActiveWindow, timeout=20000)    # the answer keys are window shortcuts
    yield w
    w.close()


def texts(w) -> list:
    out = [w.windowTitle()]
    for c in w.findChildren(QWidget):
        out += [c.toolTip(), c.statusTip(), c.accessibleName(), c.windowTitle()]
        if isinstance(c, (QLabel, QAbstractButton, QLineEdit)):
            out.append(c.text())
        if isinstance(c, QLineEdit):
            out.append(c.placeholderText())
    return [t for t in out if t]


def colours(w) -> list:
    return [np.asarray(a.GetMapper().GetInput().GetPointData().GetArray("rgb")).copy() for a in w.view.actor.actors]


PLAN = [("R", "", 0), ("N", "", 1), ("U", "", 0), ("R", "typed", 2), ("N", "", 0),
        ("R", "", 0), ("U", "", 1), ("R", "typed", 0), ("N", "", 0), ("R", "", 0)]


def test_scripted_reviewer_completes_ten_trials_and_the_file_holds_every_answer(window, qtbot, session):
    assert session.total == 10
    seen = []
    for key, typed, replays in PLAN:
        t = window.trial
        seen.append(t)
        assert window.counter.text() == f"Trial {len(seen)} of 10"
        for _ in range(replays):
            qtbot.keyClick(window, Qt.Key_Space)
        if typed:
            qtbot.keyClick(window, Qt.Key_W)
            assert window.word.hasFocus()
            qtbot.keyClicks(window.word, t.word.lower())
            qtbot.keyClick(window.word, Qt.Key_Return)
        qtbot.keyClick(window, getattr(Qt, f"Key_{key}"))
        qtbot.waitUntil(lambda t=t: window.trial != t, timeout=20000)
    assert window.trial is None and "complete" in window.message.text()
    _h, answers, _e, rec = read_events(session.path)
    assert not rec.damaged and len(answers) == 10
    kinds = {"R": "recognised", "N": "not-recognised", "U": "unsure"}
    assert [a.trial for a in answers] == seen == session.order
    assert [a.answer for a in answers] == [kinds[k] for k, _t, _r in PLAN]
    assert [a.replays for a in answers] == [r for _k, _t, r in PLAN]
    assert [a.typed for a in answers] == [t.word.lower() if ty else "" for t, (_k, ty, _r) in zip(seen, PLAN)]
    assert all(a.response_s > 0 and a.reviewer == "anna" for a in answers)


def test_the_window_never_tells_the_condition(window, qtbot, session):
    words = set(session.study.words)
    hidden = {"direct", "retarget", "standard", "copy", "before", "after", "lisa", "joe"} | \
             {w.lower() for w in words}
    by_condition = {}
    for _ in range(session.total):
        t = window.trial
        shown = [s.lower() for s in texts(window)]
        leaks = [s for s in shown for h in hidden if h in s]
        assert not leaks, f"{t.condition} trial shows {leaks}"
        by_condition.setdefault(t.condition, []).append(
            ([s for s in shown if not s.startswith("trial ")], colours(window),
             window.view.plotter.renderer.GetBackground()))
        qtbot.keyClick(window, Qt.Key_U)
        qtbot.waitUntil(lambda t=t: window.trial != t, timeout=20000)
    (a_txt, a_col, a_bg), (b_txt, b_col, b_bg) = by_condition["direct"][0], by_condition["retargeted"][0]
    assert a_txt == b_txt and a_bg == b_bg
    assert len(a_col) == len(b_col) and all(np.array_equal(x, y) for x, y in zip(a_col, b_col))


def test_pause_blanks_and_blocks_answers_and_resume_continues(window, qtbot, session, lib):
    first = window.trial
    qtbot.keyClick(window, Qt.Key_P)
    assert window.paused and not window.view.actor.actors[0].GetVisibility()
    qtbot.keyClick(window, Qt.Key_R)
    assert window.trial == first and session.done == 0           # no answer while paused
    qtbot.keyClick(window, Qt.Key_P)
    qtbot.keyClick(window, Qt.Key_N)
    qtbot.waitUntil(lambda: window.trial != first, timeout=20000)
    window.close()
    again = Session.open(session.path)
    assert again.done == 1 and again.next_trial() == session.order[1]
    w2 = TrialWindow(again, lib)
    qtbot.addWidget(w2)
    w2.show()
    qtbot.waitUntil(lambda: w2.ready, timeout=30000)
    assert w2.trial == session.order[1] and w2.counter.text() == "Trial 2 of 10"
    w2.close()
    kinds = [e["kind"] for e in map(__import__("json").loads, session.path.read_text().splitlines()[1:])]
    assert kinds[:4] == ["pause", "resume", "answer", "pause"]


def test_closing_while_the_trials_are_prepared_is_safe(qtbot, session, lib):
    w = TrialWindow(session, lib)
    qtbot.addWidget(w)
    w.show()
    w.close()
    qtbot.waitUntil(lambda: w.worker is None, timeout=60000)   # it stops (or finishes) after the close
    assert w.clips is None and Session.open(session.path).done == 0


@pytest.mark.parametrize("widget", ["native", "qopengl"])
def test_the_stimulus_is_drawn_on_the_native_view_or_the_qopengl_fallback(qtbot, session, lib, monkeypatch,
                                                                         widget):
    """The pane is VTK in a native window, as in the main window (``SIGNRETARGET_GL_WIDGET
    =qopengl``: pyvistaqt's widget); either way a screenshot of the whole window shows the
    character and the answer keys work."""
    from PySide6.QtWidgets import QApplication
    from pyvistaqt import QtInteractor
    from app.native_view import WIDGET_ENV, NativeInteractor, grab_window
    from app.viewport import BACKGROUND
    if widget == "native" and QApplication.instance().platformName() != "xcb":
        pytest.skip("the native view is tested on X11")
    monkeypatch.setenv(WIDGET_ENV, widget)
    w = TrialWindow(session, lib)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.activateWindow()
    qtbot.waitUntil(lambda: w.ready and w.trial is not None, timeout=30000)
    qtbot.waitUntil(w.isActiveWindow, timeout=20000)
    assert isinstance(w.view.plotter, NativeInteractor if widget == "native" else QtInteractor)
    w.view.stop()
    w.view.show_frame(w.view.n_frames() // 2)
    img = grab_window(w).toImage().convertToFormat(QImage.Format_RGB888)
    dpr = img.devicePixelRatio()
    arr = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())
    arr = arr[:, :3 * img.width()].reshape(img.height(), img.width(), 3)
    p = w.view.plotter
    x0, y0 = (int(c * dpr) for c in (p.mapTo(w, p.rect().topLeft()).x(), p.mapTo(w, p.rect().topLeft()).y()))
    pane = arr[y0:y0 + int(p.height() * dpr), x0:x0 + int(p.width() * dpr)].astype(float)
    drawn = (np.abs(pane - np.array(BACKGROUND) * 255).sum(axis=2) > 30).mean()
    assert 0.02 < drawn < 0.6, drawn                    # a character, not a blank or garbage pane
    first = w.trial
    qtbot.keyClick(w, Qt.Key_R)
    qtbot.waitUntil(lambda: w.trial != first, timeout=20000)
    _h, answers, _e, _rec = read_events(session.path)
    assert [a.answer for a in answers] == ["recognised"]
    w.close()


def _drawn(img) -> np.ndarray:
    from app.viewport import BACKGROUND
    return np.abs(img.astype(float) - np.array(BACKGROUND) * 255).sum(axis=2) > 30


def test_the_trial_draws_one_body_never_the_hidden_one(window, qtbot):
    """Issue 24.1: the trial view draws the one posed body (one head), never also the light
    skin kept hidden for playback (drawn unposed, it stacked a second face in a grey hood):
    a real render of the pane equals a render of the full skin alone, after the trial starts
    and after a pause and continue."""
    view = window.view
    body = view.actor.body
    frame = view.n_frames() // 2

    def shot():
        view.stop()
        view.show_frame(frame)
        return view.grab_image()

    def alone():
        for a in view.actor.actors:
            a.SetVisibility(a is body.full.actor)
        return view.grab_image()

    for step in ("start", "pause and continue"):
        if step != "start":
            qtbot.keyClick(window, Qt.Key_P)
            assert window.paused and not _drawn(view.grab_image()).any()     # blank while paused
            qtbot.keyClick(window, Qt.Key_P)
            assert not window.paused
        img = shot()
        visible = [a for a in view.actor.actors if a.GetVisibility()]
        assert visible == [body.full.actor], f"{step}: {len(visible)} body actors drawn"
        drawn = _drawn(img)
        assert 0.02 < drawn.mean() < 0.6, drawn.mean()        # a character, not a blank pane
        ref = alone()
        extra = drawn & ~_drawn(ref)                          # pixels no part of the one body explains
        assert extra.sum() == 0 and np.abs(img.astype(int) - ref.astype(int)).max() <= 2, \
            f"{step}: {extra.sum()} pixels of a second body"
