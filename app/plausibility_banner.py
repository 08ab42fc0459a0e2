"""A banner above the panes saying what the plausibility checks found in the file on show
(issue 22: implausible imports are never silent).

Self-contained: :func:`install_plausibility_banner` puts it above the viewport and
connects it to ``window.clipOpened``; it reads the warnings the import left in the clip's
provenance (``provenance["warnings"]``, written by
:func:`core.formats.bvh.convert.clip_from_bvh` from :mod:`core.formats.bvh.plausibility`)
and hides itself for a clip without any.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QLabel

#: at most this many warnings are listed in the banner (all of them in its tooltip)
SHOWN = 3


class PlausibilityBanner(QLabel):
    """A warning strip: hidden unless the clip on show was imported with warnings."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("plausibilityBanner")
        self.setWordWrap(True)
        self.setStyleSheet("QLabel#plausibilityBanner { background: #fff3c4; color: #5a4300; "
                           "border-bottom: 1px solid #d9b84a; padding: 4px 8px; }")
        self.warnings: list = []
        self.hide()

    def show_clip(self, clip) -> None:
        """Show the warnings of ``clip`` (its provenance), or hide."""
        prov = getattr(clip, "provenance", None) or {}
        ws = [w for w in (prov.get("warnings") or []) if isinstance(w, str)]
        self.show_warnings(prov.get("from") or "", ws)

    def show_warnings(self, path, warnings) -> None:
        self.warnings = list(warnings)
        if not self.warnings:
            self.clear()
            self.hide()
            return
        name = Path(str(path)).name if path else "this file"
        lines = [f"\u26a0 {name}: {w}" for w in self.warnings[:SHOWN]]
        if len(self.warnings) > SHOWN:
            lines.append(f"... and {len(self.warnings) - SHOWN} more (see the tooltip)")
        self.setText("\n".join(lines))
        self.setToolTip("\n".join(self.warnings) + "\n\n(signretarget info FILE lists them; "
                        "--strict makes them errors)")
        self.show()


def install_plausibility_banner(window, layout) -> PlausibilityBanner:
    """Add the banner on top of ``layout`` (the one holding the viewport) and follow the
    clips the window shows."""
    banner = PlausibilityBanner(window)
    layout.insertWidget(0, banner)
    window.clipOpened.connect(banner.show_clip)
    return banner
