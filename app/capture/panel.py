"""The capture panel: devices, demo mode, rest alignment, record / stop / save, statistics."""

from __future__ import annotations

import threading

import numpy as np
from PySide6.QtCore import QElapsedTimer, QObject, Qt, QTimer, Signal
from PySide6.QtWidgets import (QApplication, QCheckBox, QComboBox, QFileDialog, QFormLayout, QGroupBox,
                               QHBoxLayout, QLabel, QLineEdit, QPlainTextEdit, QPushButton, QVBoxLayout,
                               QWidget)

from core.capture.devices import GLOVES, TRACKERS, make_driver
from core.capture.live import LiveRetarget
from core.capture.ports import list_ports
from core.capture.session import CaptureSession
from core.errors import SignRetargetError
from core.model.library import slug

from .demo import REST_LEAD_S, DemoDevices
from .threads import DeviceThread

#: driver options the panel does not ask for: three birds (upper arm, forearm, hand)
DRIVER_OPTIONS = {"flock": {"birds": 3}}
POSE_INTERVAL_MS = 16   # live poses to the GUI at ~60 Hz (the devices run at 100 Hz)
STATS_INTERVAL_MS = 250
REST_SAMPLE_MS = 400
CLOCK_INTERVAL_MS = 100


DEFAULT_GLOSS = "TAKE"
BUTTON_TIPS = {
    "Connect": "Open the glove and tracker ports (or start the emulators in demo mode); "
               "live poses then play on the standard character.",
    "Align rest pose": "Stand in the rest pose, arms hanging, palms to the thighs, then click: the tracker's "
                       "frame is aligned to the body from half a second of samples.",
    "Record": "Start a take; press again (Stop) to end it. The take opens in the window "
              "like a word and is retargeted at once.",
    "Save take...": "Save the last take as a .sgclip file (the extension is added if missing).",
}


def with_extension(path) -> str:
    """``path`` with the ``.sgclip`` extension (added when it has another or none)."""
    path = str(path)
    return path if path.lower().endswith(".sgclip") else path + ".sgclip"


class _Bridge(QObject):
    """Carries events from the reader and opening threads to the GUI thread (queued)."""

    event = Signal(dict)
    opened = Signal(object, str)     # the session, an error message ("" on success)


class CapturePanel(QWidget):
    """Capture from a glove and a tracker (or the demo emulators) into takes.

    Parameters
    ----------
    on_pose : callable(np.ndarray), optional
        Connected to :attr:`pose`: the live pose, DOF (70,) radians on Joe,
        delivered in the GUI thread at most every 16 ms.

    Signals
    -------
    pose(object)
        The newest live pose (np.ndarray (70,)).
    retargeted(str, object)
        The newest live pose retargeted onto a target set with
        :meth:`set_live_targets`: target name, DOF (70,) radians.
    take_recorded(object)
        A :class:`core.model.clip.Clip` when recording stops.
    status(str)
        One-line status changes (connected, aligned, disconnected, errors).
    """

    pose = Signal(object)
    retargeted = Signal(str, object)
    take_recorded = Signal(object)
    status = Signal(str)

    def __init__(self, parent=None, on_pose=None):
        super().__init__(parent)
        self.session: CaptureSession | None = None
        self.demo_devices: DemoDevices | None = None
        self.demo_clip = None
        self.take = None
        self.live_targets: list[str] = []
        self.live: LiveRetarget | None = None
        self._latest = None
        self._sent = None
        self._live_latest: dict = {}
        self._live_sent: dict = {}
        self._lock = threading.Lock()
        self._bridge = _Bridge(self)
        self._bridge.event.connect(self._on_event, Qt.QueuedConnection)
        self._bridge.opened.connect(self._on_opened, Qt.QueuedConnection)
        self._opening: threading.Thread | None = None
        if on_pose is not None:
            self.pose.connect(on_pose)
        self._build()
        self._pose_timer = QTimer(self, interval=POSE_INTERVAL_MS, timeout=self._emit_pose)
        self._stats_timer = QTimer(self, interval=STATS_INTERVAL_MS, timeout=self._update_stats)
        self._clock_timer = QTimer(self, interval=CLOCK_INTERVAL_MS, timeout=self._update_clock)
        self._rec_clock = QElapsedTimer()
        self._takes = 0
        self._update_buttons()

    # -- layout ------------------------------------------------------------------------------
    def _build(self):
        lay = QVBoxLayout(self)
        box = QGroupBox("Devices", self)
        form = QFormLayout(box)
        self.glove_kind = QComboBox(box)
        self.glove_kind.addItems(["none", *GLOVES])
        self.glove_kind.setCurrentText("cyberglove")
        self.glove_port = self._port_box(box)
        self.tracker_kind = QComboBox(box)
        self.tracker_kind.addItems(["none", *TRACKERS])
        self.tracker_kind.setCurrentText("fastrak")
        self.tracker_port = self._port_box(box)
        form.addRow("Glove", self._row(self.glove_kind, self.glove_port))
        form.addRow("Tracker", self._row(self.tracker_kind, self.tracker_port))
        self.demo = QCheckBox("Demo: emulated CyberGlove and FASTRAK (no hardware)", box)
        self.demo.toggled.connect(self._demo_toggled)
        form.addRow(self.demo)
        lay.addWidget(box)

        buttons = QHBoxLayout()
        self.connect_button = QPushButton("Connect", self, clicked=self.toggle_connection)
        self.align_button = QPushButton("Align rest pose", self, clicked=self.align_rest)
        self.record_button = QPushButton("Record", self, clicked=self.toggle_recording)
        self.save_button = QPushButton("Save take...", self, clicked=lambda: self.save_take())
        for b in (self.connect_button, self.align_button, self.record_button, self.save_button):
            buttons.addWidget(b)
            b.setToolTip(BUTTON_TIPS[b.text()])
        lay.addLayout(buttons)
        lay.addWidget(self._take_box())

        self.state_label = QLabel("Not connected.", self)
        self.state_label.setWordWrap(True)
        self.glove_stats = QLabel("", self)
        self.tracker_stats = QLabel("", self)
        for w in (self.state_label, self.glove_stats, self.tracker_stats):
            w.setTextInteractionFlags(Qt.TextSelectableByMouse)
            lay.addWidget(w)
        self.log = QPlainTextEdit(self)
        self.log.setReadOnly(True)
        self.log.setMaximumBlockCount(500)
        self.log.setPlaceholderText("Connection events appear here.")
        lay.addWidget(self.log, 1)

    def _take_box(self):
        """Gloss and meaning of the next take, and the recording clock."""
        box = QGroupBox("Take", self)
        form = QFormLayout(box)
        self.gloss_edit = QLineEdit(box, objectName="takeGloss")
        self.gloss_edit.setPlaceholderText(f"gloss, e.g. HELLO (default {DEFAULT_GLOSS}1, {DEFAULT_GLOSS}2, ...)")
        self.gloss_edit.setToolTip("The gloss of the sign you record: its name in the library "
                                   "(upper case by convention).")
        self.meaning_edit = QLineEdit(box, objectName="takeMeaning")
        self.meaning_edit.setPlaceholderText("meaning, e.g. a greeting")
        self.meaning_edit.setToolTip("What the sign means, shown beside the gloss in the library.")
        self.clock_label = QLabel("Not recording.", box, objectName="recordClock")
        self.clock_label.setToolTip("Time since Record was pressed and the frames recorded "
                                    "(on the session's frame grid).")
        form.addRow("Gloss", self.gloss_edit)
        form.addRow("Meaning", self.meaning_edit)
        form.addRow("Recording", self.clock_label)
        return box

    def _update_clock(self):
        """The elapsed time and frame count of the running take."""
        if self.session is None or not self.session.recording:
            return
        t = self._rec_clock.elapsed() / 1000.0
        n = int(t * self.session.fps) + 1
        self.clock_label.setText(f"\u25cf {int(t // 60):02d}:{t % 60:04.1f}, {n} frames")

    def take_gloss(self) -> str:
        """The gloss typed for the take, or TAKE1, TAKE2, ... when none is typed."""
        g = self.gloss_edit.text().strip()
        if g:
            return g
        self._takes += 1
        return f"{DEFAULT_GLOSS}{self._takes}"

    def _port_box(self, parent):
        box = QComboBox(parent)
        box.setEditable(True)          # ptys and URLs are never listed: a typed port must work
        box.addItems(list_ports())
        box.setCurrentText("")
        box.lineEdit().setPlaceholderText("/dev/ttyUSB0, /dev/pts/N or socket://host:port")
        box.setMinimumContentsLength(12)
        return box

    @staticmethod
    def _row(*widgets):
        w = QWidget()
        h = QHBoxLayout(w)
        h.setContentsMargins(0, 0, 0, 0)
        for x in widgets:
            h.addWidget(x, 1 if isinstance(x, QComboBox) and x.isEditable() else 0)
        return w

    # -- connection --------------------------------------------------------------------------
    def _demo_toggled(self, on: bool):
        for w in (self.glove_kind, self.glove_port, self.tracker_kind, self.tracker_port):
            w.setEnabled(not on)
        if on:
            self.glove_kind.setCurrentText("cyberglove")
            self.tracker_kind.setCurrentText("fastrak")

    def set_live_targets(self, names) -> None:
        """Retarget the live pose onto these characters (``retargeted`` signal); [] stops."""
        self.live_targets = list(names)
        self._stop_live()
        if self.session is not None:
            self._start_live()

    def _start_live(self):
        if self.live_targets:
            self.live = LiveRetarget(self.live_targets, self._on_retargeted)
            self.live.start()

    def _stop_live(self):
        if self.live is not None:
            self.live.stop()
            self.live = None
        self._live_latest, self._live_sent = {}, {}

    def set_demo_clip(self, clip) -> None:
        """Play this clip in demo mode (next connection) instead of the synthetic motion."""
        self.demo_clip = clip

    def toggle_connection(self):
        if self.session is None:
            self.connect_devices()
        else:
            self.disconnect_devices()

    def connect_devices(self) -> bool:
        """Open the chosen devices (or start the demo) in a worker thread.

        Returns False with a message when the choice is invalid; the outcome
        of opening arrives later (``status``; :attr:`session` set on success).
        """
        if self.session is not None or self._opening is not None:
            return True
        try:
            if self.demo.isChecked():
                self.demo_devices = DemoDevices(self.demo_clip)
                self.glove_port.setCurrentText(self.demo_devices.glove_port)
                self.tracker_port.setCurrentText(self.demo_devices.tracker_port)
            glove = tracker = None
            g, t = self.glove_kind.currentText(), self.tracker_kind.currentText()
            if g != "none":
                glove = make_driver(g, self.glove_port.currentText().strip(), **DRIVER_OPTIONS.get(g, {}))
            if t != "none":
                tracker = make_driver(t, self.tracker_port.currentText().strip(), **DRIVER_OPTIONS.get(t, {}))
            session = CaptureSession(glove, tracker, on_pose=self._on_pose,
                                     on_event=self._bridge.event.emit,
                                     thread_factory=lambda target, name: DeviceThread(target, name))
        except (SignRetargetError, ValueError, OSError) as e:
            self._stop_demo()
            self._say(f"Cannot connect: {e}")
            return False
        self._opening = threading.Thread(target=self._open, args=(session,), daemon=True,
                                         name="capture-open")
        self._opening.start()
        self._say("Connecting...")
        self._update_buttons()
        return True

    def _open(self, session):
        """Worker thread: the blocking part of connecting."""
        try:
            session.open()
        except Exception as e:  # noqa: BLE001 - any failure becomes a message
            self._bridge.opened.emit(session, str(e) or type(e).__name__)
            return
        self._bridge.opened.emit(session, "")

    def _on_opened(self, session, error: str):
        self._opening = None
        if error:
            self._stop_demo()
            self._say(f"Cannot connect: {error}")
            self._update_buttons()
            return
        session.start_readers()
        self.session = session
        self._start_live()
        self._pose_timer.start()
        self._stats_timer.start()
        self._say("Connected. " + ("Aligning the tracker from the rest pose..." if self.demo_devices
                                   else "Stand in the rest pose and click 'Align rest pose'."))
        if self.demo_devices is not None and "tracker" in session.readers:
            QTimer.singleShot(int(REST_LEAD_S * 300), self.align_rest)
        self._update_buttons()

    def disconnect_devices(self):
        if self.session is None:
            return
        if self.session.recording:
            self.stop_recording()
        self._pose_timer.stop()
        self._stats_timer.stop()
        self._stop_live()
        self.session.stop()
        self.session = None
        self._stop_demo()
        self._say("Disconnected.")
        self._update_buttons()

    def _stop_demo(self):
        if self.demo_devices is not None:
            self.demo_devices.stop()
            self.demo_devices = None

    def shutdown(self):
        """Stop everything (call before the application quits)."""
        if self._opening is not None:          # let a pending open finish, then undo it
            self._opening.join(5.0)
            QApplication.sendPostedEvents(self._bridge)
        self.disconnect_devices()

    def closeEvent(self, event):
        self.shutdown()
        super().closeEvent(event)

    # -- alignment and recording ----------------------------------------------------------------
    def align_rest(self):
        """Collect rest-pose tracker samples for a moment, then align."""
        s = self.session
        if s is None or "tracker" not in s.readers:
            return
        s.begin_rest()
        self.align_button.setEnabled(False)
        QTimer.singleShot(REST_SAMPLE_MS, self._finish_rest)

    def _finish_rest(self):
        if self.session is None:
            return
        try:
            self.session.finish_rest()
            self._say("Tracker aligned to the body.")
        except SignRetargetError as e:
            self._say(str(e))
        self._update_buttons()

    def toggle_recording(self):
        if self.session is None:
            return
        if self.session.recording:
            self.stop_recording()
        else:
            self.start_recording()

    def start_recording(self):
        if self.session is None or self.session.recording:
            return
        self.session.start_recording()
        self._rec_clock.start()
        self._clock_timer.start()
        self._update_clock()
        self._say("Recording...")
        self._update_buttons()

    def stop_recording(self):
        """End the take; emits ``take_recorded`` and keeps it for :meth:`save_take`."""
        if self.session is None or not self.session.recording:
            return None
        self._clock_timer.stop()
        self.take = self.session.stop_recording(gloss=self.take_gloss(), meaning=self.meaning_edit.text().strip())
        self.clock_label.setText(f"Last take: {self.take.gloss}, {self.take.duration:.1f} s, "
                                 f"{self.take.n_frames} frames")
        self._say(f"Recorded {self.take.gloss}: {self.take.n_frames} frames ({self.take.duration:.2f} s).")
        self._update_buttons()
        self.take_recorded.emit(self.take)
        return self.take

    def save_take(self, path=None) -> bool:
        """Save the last take (atomically); asks for a file when ``path`` is None."""
        if self.take is None:
            return False
        if path is None:
            path, _ = QFileDialog.getSaveFileName(self, "Save take", f"{slug(self.take.gloss) or 'take'}.sgclip",
                                                  "SignRetarget clips (*.sgclip)")
            if not path:
                return False
        path = with_extension(path)
        try:
            self.take.save(path)
        except OSError as e:
            self._say(f"Cannot save {path}: {e.strerror or e}")
            return False
        self._say(f"Saved {path}.")
        return True

    # -- live data --------------------------------------------------------------------------------
    def _on_pose(self, pose):
        """Reader threads: keep only the newest pose (the GUI timer sends it on)."""
        self._latest = pose
        live = self.live
        if live is not None:
            live.offer(pose)

    def _on_retargeted(self, target, pose, dof, t_done_ns):
        """Live retargeting thread: keep the newest result per target."""
        self._live_latest[target] = dof

    def _emit_pose(self):
        p = self._latest
        if p is not None and p is not self._sent:
            self._sent = p
            self.pose.emit(np.array(p.dof))
        for target, q in list(self._live_latest.items()):
            if self._live_sent.get(target) is not q:
                self._live_sent[target] = q
                self.retargeted.emit(target, np.array(q))

    def _on_event(self, ev: dict):
        self.log.appendPlainText(f"[{ev['t_s']:8.3f}] {ev['device']}: {ev['kind']}: {ev['message']}")
        if ev["kind"] in ("disconnected", "reconnected"):
            self._say(f"{ev['device'].capitalize()} {ev['kind']}: {ev['message']}")

    def _update_stats(self):
        if self.session is None:
            return
        stats = self.session.stats()
        for role, label in (("glove", self.glove_stats), ("tracker", self.tracker_stats)):
            st = stats.get(role)
            label.setText(f"{role.capitalize()}: {st.summary()}" if st else "")
        if self.live is not None and self.live.errors:
            self.state_label.setText(f"Live retargeting: {self.live.errors} frame(s) failed: "
                                     f"{self.live.last_error}")

    def _update_buttons(self):
        on = self.session is not None
        rec = on and self.session.recording
        self.connect_button.setText("Disconnect" if on else "Connect")
        self.connect_button.setEnabled(self._opening is None)
        self.align_button.setEnabled(on and "tracker" in self.session.readers and not rec)
        self.record_button.setEnabled(on)
        self.record_button.setText("Stop" if rec else "Record")
        self.save_button.setEnabled(self.take is not None and not rec)
        self.demo.setEnabled(not on)

    def _say(self, text: str):
        self.state_label.setText(text)
        self.status.emit(text)
