"""The blind trial window: one pane, one sign, keyboard answers, every answer on disk at once.

Keys (when no text field has the focus): R recognised, N not recognised, U
unsure, Space replay (counted), W the word field, C the comment field, P pause
and continue.  Enter or Escape in a text field gives the keys back.  Nothing
on screen names the condition, the target or the trial's word: the window
title, labels and buttons read the same for every trial, and the stimulus is
drawn alike in every condition (:mod:`app.review.stimulus_view`).

Each answer is appended to the session file, flushed and fsynced
(:meth:`core.review.session.Session.answer`) before the next trial starts; if
writing fails the trial stays on screen and the error is shown.  Closing the
window at any time loses nothing: opening the session again continues with
the first unanswered trial.
"""

from __future__ import annotations

from PySide6.QtCore import QElapsedTimer, Qt, Signal
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import (QCompleter, QHBoxLayout, QLabel, QLineEdit, QProgressBar, QPushButton,
                               QVBoxLayout, QWidget)
from superqt.utils import create_worker

from core.model.characters import get_character
from core.review.stimuli import prepare_steps

from .stimulus_view import StimulusView

TITLE = "Blind recognition study"
HELP = ("R recognised  ·  N not recognised  ·  U unsure  ·  Space replay  ·  "
        "W type the word  ·  C comment  ·  P pause")
ANSWER_KEYS = (("R", "recognised", "&Recognised (R)"), ("N", "not-recognised", "&Not recognised (N)"),
               ("U", "unsure", "&Unsure (U)"))


class TrialWindow(QWidget):
    """Runs the unanswered trials of ``session`` (a :class:`core.review.session.Session`).

    ``library`` is the study's library (for the word completion and the
    stimuli); the stimuli are computed off the GUI thread at start.  Signals:
    ``answered(Answer)`` after each answer is on disk, ``completed()`` when
    every trial is answered, ``failed(Exception)`` when the stimuli cannot be made.
    """

    answered = Signal(object)
    completed = Signal()
    failed = Signal(object)

    def __init__(self, session, library, parent=None):
        super().__init__(parent, Qt.Window)
        self.session, self.library = session, library
        self.setWindowTitle(f"{TITLE} - {session.reviewer}")
        self.setObjectName("trialWindow")
        self.setFocusPolicy(Qt.StrongFocus)
        self.clips, self.trial, self.replays, self.paused, self.worker = None, None, 0, False, None
        self.closed = False
        self._characters = {}
        self._clock, self._spent_ms = QElapsedTimer(), 0
        self._build()
        self._shortcuts()
        self._prepare()

    # ---- layout -------------------------------------------------------------------------
    def _build(self):
        self.view = StimulusView(self)
        self.view.plotter.setEnabled(False)          # no camera moves, no VTK key bindings
        self.view.plotter.setFocusPolicy(Qt.NoFocus)
        self.counter = QLabel(self, objectName="trialCounter")
        self.bar = QProgressBar(self, objectName="trialProgress")
        self.bar.setRange(0, max(self.session.total, 1))
        self.bar.setTextVisible(False)
        self.message = QLabel(self, objectName="trialMessage")
        self.message.setWordWrap(True)
        self.word = QLineEdit(self, objectName="typedWord")
        self.word.setPlaceholderText("The word you saw (optional, W)")
        comp = QCompleter(sorted(self.library.glosses()), self.word)
        comp.setCaseSensitivity(Qt.CaseInsensitive)
        self.word.setCompleter(comp)
        self.comment = QLineEdit(self, objectName="trialComment")
        self.comment.setPlaceholderText("Comment (optional, C)")
        for f in (self.word, self.comment):
            f.returnPressed.connect(self.setFocus)
        self.buttons = {}
        row = QHBoxLayout()
        for _key, kind, text in ANSWER_KEYS:
            self.buttons[kind] = self._button(text, lambda _=False, k=kind: self.answer(k), row)
        self.replay_button = self._button("Re&play (Space)", self.replay, row)
        self.pause_button = self._button("&Pause (P)", self.toggle_pause, row)
        fields = QHBoxLayout()
        fields.addWidget(self.word, 1)
        fields.addWidget(self.comment, 2)
        top = QHBoxLayout()
        top.addWidget(self.counter)
        top.addWidget(self.bar, 1)
        lay = QVBoxLayout(self)
        lay.addLayout(top)
        lay.addWidget(self.view, 1)
        lay.addWidget(self.message)
        lay.addLayout(fields)
        lay.addLayout(row)
        self.resize(720, 760)

    def _button(self, text, slot, row):
        b = QPushButton(text, self)
        b.setFocusPolicy(Qt.NoFocus)               # Space must replay, never click the focused button
        b.clicked.connect(slot)
        row.addWidget(b)
        return b

    def _shortcuts(self):
        keys = [(k, lambda k=kind: self.answer(k)) for k, kind, _t in ANSWER_KEYS]
        keys += [("Space", self.replay), ("P", self.toggle_pause), ("W", self.word.setFocus),
                 ("C", self.comment.setFocus)]
        for key, slot in keys:
            QShortcut(QKeySequence(key), self, slot, context=Qt.WindowShortcut)
        for f in (self.word, self.comment):
            QShortcut(QKeySequence("Escape"), f, self.setFocus, context=Qt.WidgetShortcut)

    # ---- stimuli ------------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        return self.clips is not None

    def _prepare(self):
        self._set_enabled(False)
        self.message.setText("Preparing the trials...")
        self._update_counter()
        w = create_worker(prepare_steps, self.library, self.session.study, _start_thread=False,
                          _ignore_errors=True)
        w.yielded.connect(lambda item: self.message.setText(f"Preparing the trials... {item[0]} of {item[1]}"))
        w.returned.connect(self._on_ready)
        w.errored.connect(self._on_error)
        w.finished.connect(lambda: setattr(self, "worker", None))
        self.worker = w
        w.start()

    def _on_ready(self, clips):
        if self.closed:      # closed while the stimuli were being made
            return
        self.clips = clips
        self.message.setText(HELP)
        self.next_trial()

    def _on_error(self, exc):
        if self.closed:
            return
        self.message.setText(f"The trials cannot be prepared: {exc}")
        self.failed.emit(exc)

    def _character(self, name):
        if name not in self._characters:
            self._characters[name] = get_character(name)
        return self._characters[name]

    # ---- trials -------------------------------------------------------------------------
    def next_trial(self) -> None:
        """Show and play the first unanswered trial (or say the session is complete)."""
        self.trial = self.session.next_trial()
        self._update_counter()
        self.word.clear()
        self.comment.clear()
        if self.trial is None:
            self.view.stop()
            self.view.set_blank(True)
            self._set_enabled(False)
            self.message.setText(f"Session complete: all {self.session.total} trials answered. "
                                 "You can close this window.")
            self.completed.emit()
            return
        clip = self.clips[self.trial.id]
        self.view.set_stimulus(self._character(clip.character), clip.dof, clip.fps)
        self.replays, self._spent_ms = 0, 0
        self._clock.start()
        self._set_enabled(True)
        self.setFocus()
        self.view.play()

    def replay(self) -> None:
        """Play the sign again (counted)."""
        if self.trial is None or self.paused:
            return
        self.replays += 1
        self.view.play()

    def answer(self, kind: str) -> None:
        """Record ``kind`` for the current trial (on disk before the next trial starts)."""
        if self.trial is None or self.paused:
            return
        spent = (self._spent_ms + self._clock.elapsed()) / 1000.0
        try:
            a = self.session.answer(self.trial, kind, typed=self.word.text(), comment=self.comment.text(),
                                    replays=self.replays, response_s=spent)
        except OSError as e:
            self.message.setText(f"The answer could not be saved ({e}); it was not recorded. "
                                 "Fix the problem and answer again.")
            return
        self.answered.emit(a)
        self.next_trial()

    def toggle_pause(self) -> None:
        """Pause (the pane goes blank, answers are off) or continue with the same trial from its start."""
        if self.trial is None:
            return
        try:
            self.session.mark("resume" if self.paused else "pause")
        except OSError as e:        # a full disk, a file-size limit: the session file is as it was
            self.message.setText(f"The pause could not be saved ({e}). Fix the problem and try again.")
            return
        self.paused = not self.paused
        if self.paused:
            self._spent_ms += self._clock.elapsed()
            self.view.stop()
            self.view.set_blank(True)
            self.message.setText("Paused. Press P to continue; you may also close the window and "
                                 "resume the session later.")
        else:
            self._clock.start()
            self.view.set_blank(False)
            self.message.setText(HELP)
            self.view.play()
        self._set_enabled(not self.paused, keep_pause=True)
        self.pause_button.setText("Continue (&P)" if self.paused else "&Pause (P)")

    def _set_enabled(self, on: bool, keep_pause: bool = False):
        for b in list(self.buttons.values()) + [self.replay_button]:
            b.setEnabled(on)
        self.pause_button.setEnabled(on or keep_pause)
        self.word.setEnabled(on)
        self.comment.setEnabled(on)

    def _update_counter(self):
        done, total = self.session.done, self.session.total
        shown = min(done + 1, total) if self.session.next_trial() is not None else total
        self.counter.setText(f"Trial {shown} of {total}")
        self.bar.setValue(done)

    def closeEvent(self, event):
        self.closed = True
        if self.worker is not None:
            self.worker.quit()
        if self.trial is not None and not self.paused:
            self.session.mark("pause")
        self.view.close_plotter()
        super().closeEvent(event)
