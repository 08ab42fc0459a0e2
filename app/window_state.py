"""What the window remembers between runs: geometry, docks, target, view and playback
options, the library and word last open (:mod:`app.settings`)."""

from __future__ import annotations

from PySide6.QtCore import QByteArray, Qt

from core.model.characters import STANDARD, bundled_names

from . import layout, settings


def restore(w, s) -> None:
    """Restore ``w`` (a MainWindow) from the settings ``s``."""
    layout.contain_docks(w)          # panels scroll in their docks: none widens the window
    geo = s.value("window/geometry")
    restored = isinstance(geo, QByteArray) and w.restoreGeometry(geo)
    layout.fit_to_screen(w, keep_size=restored)
    state = s.value("window/state")
    if isinstance(state, QByteArray):
        w.restoreState(state)
        layout.keep_on_screen(w)     # a layout saved on a larger screen
    w.diagnostics.set_vertical(w.dockWidgetArea(w.diagnostics_dock)
                               in (Qt.LeftDockWidgetArea, Qt.RightDockWidgetArea))
    names = bundled_names()
    target = settings.value("target", names[1] if len(names) > 1 else STANDARD, str, s)
    try:
        w.set_target(target, quiet=True)
    except Exception:  # a target file that has gone: fall back to the first bundled one
        w.set_target(names[1] if len(names) > 1 else STANDARD)
    a = w.actions_by_name
    a["two_panes"].setChecked(settings.value("two_panes", False, bool, s))
    a["markers"].setChecked(settings.value("markers", False, bool, s))
    root_motion = settings.value("root_motion", True, bool, s)
    a["root_motion"].setChecked(root_motion)
    w.viewport.set_root_motion(root_motion)
    a["png_caption"].setChecked(settings.value("png_caption", True, bool, s))
    a["loop"].setChecked(settings.value("loop", True, bool, s))
    w.timeline.set_speed(settings.value("speed", 1.0, float, s))


def save(w) -> None:
    """Remember ``w``'s state (at close)."""
    s = settings.settings()
    s.setValue("window/geometry", w.saveGeometry())
    s.setValue("window/state", w.saveState())
    s.setValue("target", w.target_picker.current_spec())
    s.setValue("two_panes", w.viewport.two_panes)
    s.setValue("markers", w.viewport.markers_visible)
    s.setValue("root_motion", w.viewport.root_motion)
    s.setValue("png_caption", w.actions_by_name["png_caption"].isChecked())
    s.setValue("loop", w.timeline.loop)
    s.setValue("speed", w.timeline.speed)
    session = w.session
    if session.library is not None:
        s.setValue("library", str(session.library.folder))
    if session.clip is not None and session.clip.gloss:
        s.setValue("word", session.clip.gloss)
    s.sync()
