"""Timeline: play/pause, scrub, step, speed and loop at the clip's frame rate.

Playback is driven by wall-clock time (``QElapsedTimer``): each tick shows the
frame due at ``start + elapsed * fps * speed``, so slow renders drop frames
instead of slowing the sign down.  The timer is single-shot and re-armed for the
moment the next frame falls due (a fixed interval a little shorter than the frame
period would land twice in some frames and skip the next).
"""

from __future__ import annotations

import math

from PySide6.QtCore import QElapsedTimer, Qt, QTimer, Signal
from PySide6.QtWidgets import (QCheckBox, QComboBox, QHBoxLayout, QLabel, QSlider,
                               QToolButton, QWidget)

SPEEDS = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0)


class Timeline(QWidget):
    """Frame controls; emits ``frameChanged(int)`` whenever the shown frame changes."""

    frameChanged = Signal(int)
    playingChanged = Signal(bool)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.fps = 30.0
        self.n_frames = 1
        self.speed = 1.0
        self._start_frame = 0
        self._clock = QElapsedTimer()
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.PreciseTimer)
        self._timer.setSingleShot(True)
        self._playing = False
        self._timer.timeout.connect(self._tick)

        self.play_button = QToolButton(self, text="Play", objectName="playButton")
        self.play_button.setToolTip("Play / pause (Space)")
        self.play_button.clicked.connect(self.toggle)
        self.slider = QSlider(Qt.Horizontal, self, objectName="frameSlider")
        self.slider.setRange(0, 0)
        self.slider.valueChanged.connect(self._on_slider)
        self.label = QLabel(self)
        self.label.setMinimumWidth(150)
        self.speed_box = QComboBox(self, objectName="speedBox")
        for s in SPEEDS:
            self.speed_box.addItem(f"{s:g}x", s)
        self.speed_box.setCurrentIndex(SPEEDS.index(1.0))
        self.speed_box.setToolTip("Playback speed")
        self.speed_box.currentIndexChanged.connect(lambda k: self.set_speed(SPEEDS[k]))
        self.loop_box = QCheckBox("Loop", self, objectName="loopBox")
        self.loop_box.setChecked(True)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(6, 2, 6, 2)
        for w in (self.play_button, self.slider, self.label, QLabel("Speed", self),
                  self.speed_box, self.loop_box):
            lay.addWidget(w, 1 if w is self.slider else 0)
        self._update_label()

    # ---- state ------------------------------------------------------------------
    @property
    def frame(self) -> int:
        return self.slider.value()

    @property
    def playing(self) -> bool:
        return self._playing

    def set_clip(self, n_frames: int, fps: float) -> None:
        """Reset to frame 0 of a clip of ``n_frames`` at ``fps`` frames per second."""
        self.pause()
        self.n_frames = max(int(n_frames), 1)
        self.fps = float(fps) if fps and fps > 0 else 30.0
        self.slider.blockSignals(True)
        self.slider.setRange(0, self.n_frames - 1)
        self.slider.setValue(0)
        self.slider.blockSignals(False)
        self._update_label()
        self.frameChanged.emit(0)

    def set_frame(self, i: int) -> None:
        self.slider.setValue(min(max(int(i), 0), self.n_frames - 1))
        if self.playing:
            self._restart_clock()

    def set_speed(self, speed: float) -> None:
        self.speed = float(speed)
        k = min(range(len(SPEEDS)), key=lambda j: abs(SPEEDS[j] - self.speed))
        if self.speed_box.currentIndex() != k:
            self.speed_box.setCurrentIndex(k)
        if self.playing:
            self._restart_clock()
            self._arm()

    def change_speed(self, steps: int) -> None:
        """Move ``steps`` places along :data:`SPEEDS` (positive: faster)."""
        k = min(range(len(SPEEDS)), key=lambda j: abs(SPEEDS[j] - self.speed))
        self.set_speed(SPEEDS[min(max(k + steps, 0), len(SPEEDS) - 1)])

    @property
    def loop(self) -> bool:
        return self.loop_box.isChecked()

    # ---- actions ----------------------------------------------------------------
    def play(self) -> None:
        if self.n_frames <= 1 or self.playing:
            return
        if self.frame >= self.n_frames - 1:
            self.slider.setValue(0)
        self._restart_clock()
        self._playing = True
        self._arm()
        self.play_button.setText("Pause")
        self.playingChanged.emit(True)

    def pause(self) -> None:
        if self._playing:
            self._playing = False
            self._timer.stop()
            self.play_button.setText("Play")
            self.playingChanged.emit(False)

    def toggle(self) -> None:
        self.pause() if self.playing else self.play()

    def step(self, delta: int) -> None:
        self.pause()
        self.set_frame(self.frame + delta)

    def first(self) -> None:
        self.pause()
        self.set_frame(0)

    def last(self) -> None:
        self.pause()
        self.set_frame(self.n_frames - 1)

    # ---- internals ------------------------------------------------------------
    def _restart_clock(self):
        self._start_frame = self.frame
        self._clock.start()

    def _rate(self) -> float:
        """Frames per millisecond of wall-clock time."""
        return self.fps * self.speed / 1000.0

    def _elapsed_ms(self) -> float:
        """Wall-clock milliseconds since the clock was started, to the microsecond."""
        return self._clock.nsecsElapsed() / 1e6

    def _arm(self) -> None:
        """Start the timer for the moment the frame after the current one falls due (the
        whole milliseconds up to it, rounded up: a tick never comes before its frame)."""
        if not self._playing:
            return
        next_due = (self.frame - self._start_frame + 1) / self._rate()
        self._timer.start(max(0, math.ceil(next_due - self._elapsed_ms())))

    def _tick(self):
        if not self._playing:
            return
        due = self._start_frame + int(self._elapsed_ms() * self._rate())
        if due >= self.n_frames:
            if not self.loop:
                self.slider.setValue(self.n_frames - 1)
                self.pause()
                return
            laps = due // self.n_frames   # the clock runs on over the wrap: restarting it
            self._start_frame -= laps * self.n_frames   # lost a tick's latency per loop
            self.slider.setValue(due - laps * self.n_frames)
        elif due != self.frame:
            self.slider.setValue(due)
        self._arm()

    def _on_slider(self, v):
        self._update_label()
        self.frameChanged.emit(int(v))

    def _update_label(self):
        f = self.frame
        self.label.setText(f"frame {f + 1}/{self.n_frames}  {f / self.fps:5.2f} s")
