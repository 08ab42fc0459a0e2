"""A scripted-edits hook for end-to-end tests of a real app process (not part of the app).

A test starts the app with ``python -c "from editing_hook import run; ..."`` (this folder
on ``sys.path``): :func:`run` starts it as ``app.main_window.run`` does and, when
``$SIGNRETARGET_TEST_COMMANDS`` names a file, installs a :class:`CommandFile` on the
window's editing controller.  The app reads JSON lines appended to it (every 100 ms) and
runs each through the same controller calls the menus and editors use:

* ``{"op": "set_keys", "frames": [..], "dofs": [names], "values": [[..]]}`` (degrees)
* ``{"op": "undo"}``, ``{"op": "redo"}``, ``{"op": "save"}``
* ``{"op": "click", "box": OBJECT_NAME, "button": TEXT}`` -- press a button of a
  message box (the recovery offer, "Save changes?") as soon as it is open; later
  lines wait until it has been pressed
* ``{"op": "dump", "path": FILE}`` -- write the document's state as JSON
  (``title``, ``modified``, ``path``, ``n_frames``, ``frames`` in degrees)

Nothing else reads the variable; without it there is no timer and no file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

from app import settings

from core.io.atomic import write_json_atomic
from core.editing import SetKeys
from core.model.skeleton import DOF_INDEX

ENV = "SIGNRETARGET_TEST_COMMANDS"


class CommandFile:
    """Polls the command file and runs new lines on ``controller``."""

    def __init__(self, controller, path):
        self.c = controller
        self.path = Path(path)
        self.offset = 0
        self.queue = []
        self.timer = QTimer(controller, interval=100)
        self.timer.timeout.connect(self.poll)
        self.timer.start()

    @classmethod
    def from_env(cls, controller):
        p = os.environ.get(ENV)
        return cls(controller, p) if p else None

    def stop(self) -> None:
        self.timer.stop()

    def poll(self) -> None:
        try:
            with self.path.open("rb") as f:
                f.seek(self.offset)
                data = f.read()
        except FileNotFoundError:
            return
        end = data.rfind(b"\n") + 1
        self.offset += end
        self.queue += [json.loads(x) for x in data[:end].decode("utf-8").splitlines() if x.strip()]
        while self.queue:
            cmd = self.queue[0]
            if cmd["op"] == "click":
                if self._click(cmd["box"], cmd["button"]):
                    self.queue.pop(0)
                return                       # the box is not open yet / the press runs first
            self.queue.pop(0)
            self.run(cmd)

    def run(self, cmd: dict) -> None:
        op, c = cmd["op"], self.c
        if op == "set_keys":
            cols = [DOF_INDEX[n] for n in cmd["dofs"]]
            c.push(SetKeys(c.doc, cmd["frames"], cols, np.radians(cmd["values"])))
        elif op in ("undo", "redo", "save"):
            getattr(c, op)()
        elif op == "dump":
            self._dump(cmd["path"])
        else:
            raise ValueError(f"unknown test command {op!r}")

    @staticmethod
    def _click(name, text) -> bool:
        for w in QApplication.topLevelWidgets():
            if isinstance(w, QMessageBox) and w.objectName() == name and w.isVisible():
                for b in w.buttons():
                    if b.text().replace("&", "") == text:
                        QTimer.singleShot(0, b.click)    # outside this poll: the box runs modally
                        return True
        return False

    def _dump(self, path) -> None:
        d = self.c.doc
        state = {"title": self.c.w.windowTitle(), "modified": bool(d and d.modified),
                 "path": d.path if d else "", "n_frames": d.clip.n_frames if d else 0,
                 "frames": np.degrees(d.clip.dof).tolist() if d else []}
        write_json_atomic(path, state)


_HOOKS = []   # the installed command file (kept referenced)


def _install() -> None:
    """Install the command file on the app's main window (once the event loop runs)."""
    from app.main_window import MainWindow
    for w in QApplication.topLevelWidgets():
        if isinstance(w, MainWindow):
            hook = CommandFile.from_env(w.editing)
            if hook is not None:
                _HOOKS.append(hook)
                QApplication.instance().aboutToQuit.connect(hook.stop)
            return
    QTimer.singleShot(10, _install)      # not shown yet


def run(argv=None) -> int:
    """``app.main_window.run`` with the command file installed."""
    from app.main_window import run as run_app
    argv = list(argv or [])
    app = QApplication.instance() or QApplication(["signretarget"] + argv)
    app.setOrganizationName(settings.ORGANISATION)
    app.setApplicationName(settings.APPLICATION)
    QTimer.singleShot(0, _install)
    return run_app(argv)
