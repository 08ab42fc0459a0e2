"""No lost work: a real app process (under Xvfb) gets scripted edits, is killed with SIGKILL,
restarted, offers to recover and gets back every edit autosaved before the kill."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import sweep_clip
from core.errors import SignRetargetError
from core.model.clip import load_clip
from core.model.skeleton import dof

pytestmark = pytest.mark.gui
EL = "r_elbow_flexion"


class App:
    """The app in a subprocess, driven through its test command file."""

    def __init__(self, tmp: Path, argv, env, name):
        self.tmp, self.cmds, self.k, self.name = tmp, tmp / "commands.jsonl", 0, name
        self.cmds.touch()
        hook = "import sys; sys.path.insert(0, %r); from editing_hook import run; " % str(Path(__file__).parent)
        self.proc = subprocess.Popen([sys.executable, "-c", hook + "sys.exit(run(sys.argv[1:]))", *argv], env=env,
                                     stdout=subprocess.DEVNULL, stderr=open(tmp / "app.log", "ab"))

    def send(self, **cmd):
        with self.cmds.open("a") as f:
            f.write(json.dumps(cmd) + "\n")

    def dump(self, timeout=90.0, until=lambda s: True):
        """Ask for the document state until ``until(state)``; returns the state."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            self.k += 1
            out = self.tmp / f"{self.name}-dump{self.k}.json"
            self.send(op="dump", path=str(out))
            t1 = time.monotonic()
            while not out.exists() and time.monotonic() - t1 < 10 and self.proc.poll() is None:
                time.sleep(0.05)
            assert self.proc.poll() is None, (self.tmp / "app.log").read_text()[-3000:]
            if out.exists():
                state = json.loads(out.read_text())
                if until(state):
                    return state
            time.sleep(0.2)
        raise AssertionError(f"the app never reached the state; log: {(self.tmp / 'app.log').read_text()[-2000:]}")

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)


def wait_autosaved(folder: Path, frame: int, degrees: float, timeout: float = 90.0) -> None:
    """Wait until a recovery file in ``folder`` holds ``degrees`` at ``frame`` (the autosave
    is a GUI timer: a loaded machine may run it late, so the test waits for it, not a time)."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        for meta in folder.glob("*.json"):
            try:
                got = load_clip(meta.with_suffix(".sgclip")).dof[frame, dof(EL)]
            except (OSError, SignRetargetError):
                continue                         # not (fully) written yet
            if np.degrees(got) == pytest.approx(degrees, abs=1e-6):
                return
        time.sleep(0.1)
    raise AssertionError(f"no autosave of the edit in {folder} after {timeout:g} s")


def test_sigkill_then_recover(tmp_path):
    clip = sweep_clip(30, gloss="KILLME")
    src = tmp_path / "killme.sgclip"
    clip.save(src)
    env = dict(os.environ, SIGNRETARGET_RECOVERY_DIR=str(tmp_path / "recovery"),
               SIGNRETARGET_TEST_COMMANDS=str(tmp_path / "commands.jsonl"),
               XDG_CONFIG_HOME=str(tmp_path / "config"), XDG_DATA_HOME=str(tmp_path / "data"),
               PYTHONPATH=os.environ.get("PYTHONPATH", str(Path(__file__).parents[1])))
    app = App(tmp_path, [str(src)], env, "first")
    try:
        app.dump(until=lambda s: "KILLME" in s["title"])
        app.send(op="set_keys", frames=[5, 6], dofs=[EL], values=[[111.0], [112.0]])
        app.send(op="set_keys", frames=[7], dofs=[EL], values=[[113.0]])
        st = app.dump(until=lambda s: s["modified"])
        assert st["frames"][7][dof(EL)] == pytest.approx(113.0)
        wait_autosaved(tmp_path / "recovery", frame=7, degrees=113.0)   # due 3 s after the edit
        app.send(op="set_keys", frames=[20], dofs=[EL], values=[[99.0]])   # in the last second
        time.sleep(0.3)
        app.kill()
    finally:
        if app.proc.poll() is None:
            app.kill()
    assert load_clip(src).dof[5, dof(EL)] == pytest.approx(clip.dof[5, dof(EL)])   # never saved
    (tmp_path / "commands.jsonl").unlink()
    again = App(tmp_path, [], env, "second")
    try:
        again.send(op="click", box="recoveryBox", button="Recover")
        st = again.dump(until=lambda s: "KILLME" in s["title"])
        assert st["modified"] and st["path"] == str(src)
        got = np.array(st["frames"])
        assert got[[5, 6, 7], dof(EL)] == pytest.approx([111.0, 112.0, 113.0], abs=1e-6)
        assert np.allclose(np.delete(got, [5, 6, 7, 20], axis=0),
                           np.degrees(np.delete(clip.dof, [5, 6, 7, 20], axis=0)), atol=1e-6)
    finally:
        again.kill()


def test_start_with_a_damaged_recovery_folder(editing_window, qtbot, tmp_path, caplog):
    """Issue 27 item 2: a FIFO named x.json, a recovery whose time is text, one whose pid
    is huge and one whose extra point's offset is "xy" beside a good recovery: the folder
    is read off the GUI thread, the offer names the good one and says that 3 files were
    skipped (each in the log), Recover restores it; nothing raises."""
    import logging
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication, QMessageBox
    from core.editing import SetKeys, open_document, recovery
    w = editing_window
    folder = tmp_path / "recovery"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    doc = open_document(sweep_clip(12, gloss="GOODONE"))
    doc.stack.push(SetKeys(doc, [4], [dof(EL)], [1.1]))
    good = recovery.write(doc, folder, "good")
    meta = json.loads(good.meta_path.read_text())
    meta["pid"] = dead.pid
    good.meta_path.write_text(json.dumps(meta))
    for name, change in (("text_time", {"time": "abc"}), ("huge_pid", {"pid": 10 ** 30}),
                         ("xy", {"extra_points": {"tip": {"joint": "r_wrist", "offset": "xy"}}})):
        (folder / f"{name}.sgclip").write_bytes(good.clip_path.read_bytes())
        (folder / f"{name}.json").write_text(json.dumps({**meta, **change}))
    os.mkfifo(folder / "x.json")
    seen = []

    def press():                 # the offer is a modal box: press Recover once it is open
        for b in QApplication.topLevelWidgets():
            if isinstance(b, QMessageBox) and b.objectName() == "recoveryBox" and b.isVisible():
                seen.append(b.text())
                next(x for x in b.buttons() if x.text() == "Recover").click()
                return
        QTimer.singleShot(20, press)
    with caplog.at_level(logging.WARNING, logger="signretarget"):
        with qtbot.waitSignal(w.editing.recoveryScanned, timeout=60000) as got, \
                qtbot.waitSignal(w.editing.recoveryDone, timeout=60000) as done:
            QTimer.singleShot(20, press)
            w.editing.offer_recovery()
            assert w.editing.doc is None      # not yet: a thread reads the folder
    scan = got.args[0]
    assert [r.id for r in scan.found] == ["good"]
    assert sorted(Path(line.split(":")[0]).name for line in scan.skipped) == \
        ["huge_pid.json", "text_time.json", "x.json", "xy.json"], scan.skipped
    assert sum("recovery skipped" in r.getMessage() for r in caplog.records) == 4
    assert len(seen) == 1 and "GOODONE" in seen[0] and "4 damaged recovery files were skipped" in seen[0]
    assert done.args == [True]
    assert w.editing.doc.title == "GOODONE" and w.editing.doc.modified
    assert not (folder / "good.json").exists()       # restored: its files are gone
