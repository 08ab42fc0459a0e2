"""The capture panel under Xvfb: demo capture with the emulators, a 2 s take saved as a clip."""

import time

import numpy as np
import pytest
from PySide6.QtCore import Qt

from app.capture import CapturePanel, DeviceThread
from core.model.clip import load_clip
from core.model.skeleton import N_DOF

pytestmark = pytest.mark.gui


def test_demo_capture_records_two_seconds_and_saves_a_clip(qtbot, tmp_path):
    poses = []
    panel = CapturePanel(on_pose=poses.append)
    qtbot.addWidget(panel)
    panel.show()
    panel.demo.setChecked(True)
    panel.set_live_targets(["Lisa"])
    assert not panel.glove_port.isEnabled()
    try:
        qtbot.mouseClick(panel.connect_button, Qt.LeftButton)
        qtbot.waitUntil(lambda: panel.session is not None, timeout=20000)
        assert all(isinstance(t, DeviceThread) for t in panel.session._threads)
        qtbot.waitUntil(lambda: panel.session.tracker_calibration.aligned, timeout=20000)
        qtbot.waitUntil(lambda: len(poses) > 5, timeout=20000)
        assert poses[-1].shape == (N_DOF,)
        with qtbot.waitSignal(panel.retargeted, timeout=20000) as live:
            pass
        assert live.args[0] == "Lisa" and live.args[1].shape == (N_DOF,)
        with qtbot.waitSignal(panel.take_recorded, timeout=20000) as sig:
            t_before = time.monotonic()
            qtbot.mouseClick(panel.record_button, Qt.LeftButton)
            t_started = time.monotonic()
            assert panel.record_button.text() == "Stop"
            qtbot.wait(2000)
            t_stopping = time.monotonic()
            qtbot.mouseClick(panel.record_button, Qt.LeftButton)
            t_after = time.monotonic()
        take = sig.args[0]
        # the take lasts from the first click to the second (a loaded machine may click late)
        assert t_stopping - t_started - 0.02 <= take.duration <= t_after - t_before + 0.02
        assert take.duration >= 1.9                           # qtbot.wait(2000): a coarse timer
        path = tmp_path / "demo.sgclip"
        assert panel.save_take(path)
        clip = load_clip(path)
        assert clip.n_frames == take.n_frames and clip.provenance["kind"] == "captured"
        assert clip.provenance["devices"]["glove"]["device"] == "cyberglove"
        assert np.ptp(clip.dof, axis=0).max() > 0.1                 # the performer moved
        qtbot.waitUntil(lambda: "records" in panel.glove_stats.text(), timeout=20000)
        assert "records" in panel.tracker_stats.text()
    finally:
        panel.shutdown()
    assert panel.session is None and panel.connect_button.text() == "Connect"


def test_bad_port_is_a_message_not_a_crash(qtbot, tmp_path):
    panel = CapturePanel()
    qtbot.addWidget(panel)
    panel.tracker_kind.setCurrentText("none")
    panel.glove_port.setCurrentText(str(tmp_path / "no-such-port"))
    with qtbot.waitSignal(panel.status, timeout=20000,
                          check_params_cb=lambda text: text.startswith("Cannot connect")):
        assert panel.connect_devices() is True               # opening runs in a worker thread
    assert "cannot open serial port" in panel.state_label.text()
    assert panel.session is None and panel.connect_button.isEnabled()
    panel.glove_kind.setCurrentText("none")
    assert panel.connect_devices() is False                  # nothing chosen: said at once
    assert "needs a glove, a tracker or both" in panel.state_label.text()
