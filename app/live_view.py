"""Live capture in the window: the capture panel (:mod:`app.capture`) as a dock, and the
live mode of the panes (a capture pose and its direct copy, then back to the open clip).

:class:`LiveView` reads the open clip, source, target and result from the window's
session; it never changes them (a recorded take opens through ``window.set_clip``).
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Qt

from core.model.characters import STANDARD, get_character

from .error_dialog import one_line


def source_title(clip, source) -> str:
    """Title of the left pane: the standard character, or a clip that is itself retargeted."""
    prov = clip.provenance if isinstance(clip.provenance, dict) else {}
    if prov.get("kind") == "retargeted":
        return f"{source.name}: retargeted from {prov.get('source') or 'another character'}"
    return f"Standard: {source.name}"


class LiveView(QObject):
    """The capture dock of ``window`` (``panel``/``dock``: None without app.capture) and
    the live mode (``active``)."""

    def __init__(self, window):
        super().__init__(window)
        self.w, self.session = window, window.session
        self.active = False
        self.panel, self.dock = self._capture_dock()

    def _capture_dock(self):
        """The capture panel (app.capture) as a dock tabbed with the library, if installed."""
        w = self.w
        try:
            from .capture import CapturePanel
        except ImportError:
            return None, None
        panel = CapturePanel(w)
        panel.pose.connect(self.show_pose)
        panel.take_recorded.connect(self.open_take)
        panel.status.connect(lambda text: w.statusBar().showMessage(text, 5000))
        if hasattr(panel, "retargeted"):
            panel.retargeted.connect(self.show_retargeted)
        dock = w.dock("Capture", panel, Qt.LeftDockWidgetArea)
        w.tabifyDockWidget(w.library_dock, dock)
        w.library_dock.raise_()
        return panel, dock

    def show_pose(self, dof) -> None:
        """Show a live capture pose (DOF (70,) radians on the standard character) and its
        direct copy; the clip comes back with the next frame change."""
        if not self.active:
            self._begin()
        self.w.viewport.show_pose("source", dof)
        self.w.viewport.show_pose("direct", dof)

    def _begin(self) -> None:
        """Live mode: the standard character in the left pane, no pair lines of the clip."""
        w, target = self.w, self.session.target
        self.active = True
        w.timeline.pause()
        standard = get_character(STANDARD)
        if w.viewport.actors["source"].character is not standard:
            w.viewport.set_character("source", standard)
        for role in ("source", "direct", "retargeted"):
            w.viewport.set_pairs(role, [])
        t = target.name if target is not None else "target"
        w.viewport.set_title("source", f"Live: {standard.name}")
        w.viewport.set_title("direct", f"Live: {t}, direct copy")
        w.viewport.set_title("retargeted", f"Live: {t}, retargeted")
        w.diagnostics.set_result(None, "Live capture: the diagnostics of a take appear when it is "
                                       "recorded; a frame of the open clip brings its own back.")

    def leave(self) -> None:
        """Back from live mode (if in it) to the open clip (its character, motion, titles)."""
        if not self.active:
            return
        self.active = False
        w, s = self.w, self.session
        if w.viewport.actors["source"].character is not s.source:
            w.viewport.set_character("source", s.source)
        if s.clip is not None:
            w.viewport.set_title("source", source_title(s.clip, s.source))
            w.viewport.set_motion("source", s.clip.dof, s.clip.root)
        if s.target is not None:
            w.viewport.set_title("direct", f"{s.target.name}: direct copy")
            w.viewport.set_title("retargeted", f"{s.target.name}: " +
                                 ("retargeted" if s.result is not None else "direct copy"))
        if s.result is not None:
            w.diagnostics.set_result(s.result)

    def reset(self) -> None:
        """A clip opened over live mode: it draws its own panes."""
        self.active = False

    def show_retargeted(self, spec: str, dof) -> None:
        """A live pose retargeted by the capture panel onto ``spec``: show it if that is the target."""
        if spec == self.w.target_picker.current_spec():
            self.w.viewport.show_pose("retargeted", dof)

    def set_target(self, spec: str) -> None:
        """Tell the capture panel which target to retarget live poses onto."""
        if self.panel is None or not hasattr(self.panel, "set_live_targets"):
            return
        try:
            self.panel.set_live_targets([spec])
        except Exception as e:  # a target the live retargeter cannot use: say so, keep capturing
            self.w.statusBar().showMessage("Live retargeting unavailable: " + one_line(e), 8000)

    def open_take(self, clip) -> None:
        """A take just recorded: review and retarget it like a word."""
        self.w.set_clip(clip)
        self.w.statusBar().showMessage(f"Recorded take: {clip.n_frames} frames", 5000)

    def shutdown(self) -> None:
        if self.panel is not None:
            self.panel.shutdown()
