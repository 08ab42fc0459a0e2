"""Errors shown as dialogs with one clear line, never a traceback or a frozen window."""

from __future__ import annotations

import logging
import sys
import traceback

from PySide6.QtWidgets import QApplication, QMessageBox

from core.errors import SignRetargetError

log = logging.getLogger("signretarget")
_open_boxes: list = []


def one_line(exc: BaseException) -> str:
    """The user message for ``exc``: one line, at most 300 characters."""
    if isinstance(exc, SignRetargetError):
        text = str(exc)
    elif isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.strerror}: {exc.filename}" if exc.filename else exc.strerror
    else:
        msg = str(exc).strip().splitlines()
        text = f"{type(exc).__name__}: {msg[0]}" if msg else type(exc).__name__
    text = " ".join(text.split())
    return text if len(text) <= 300 else text[:297] + "..."


def show_error(parent, message: str, title: str = "SignRetarget") -> QMessageBox:
    """Show a non-blocking error dialog with ``message``; returns the box."""
    box = QMessageBox(QMessageBox.Critical, title, message, QMessageBox.Ok, parent)
    box.setObjectName("errorBox")
    box.setModal(True)
    _open_boxes.append(box)
    box.finished.connect(lambda _r, b=box: _open_boxes.remove(b) if b in _open_boxes else None)
    box.open()
    return box


def open_error_boxes() -> list:
    """Error dialogs currently open (tests use this)."""
    return list(_open_boxes)


def install_excepthook() -> None:
    """Route uncaught exceptions on the GUI thread to an error dialog (details to the log)."""
    def hook(etype, value, tb):
        if issubclass(etype, KeyboardInterrupt):
            sys.__excepthook__(etype, value, tb)
            return
        log.error("uncaught exception:\n%s", "".join(traceback.format_exception(etype, value, tb)))
        app = QApplication.instance()
        if app is not None:
            show_error(app.activeWindow(), one_line(value), "Unexpected error")
    sys.excepthook = hook
