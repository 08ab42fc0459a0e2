"""Diagnostics panel: the current frame's pairs, G and its terms, errors and flags."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QSplitter, QTreeWidget, QTreeWidgetItem, QVBoxLayout, QWidget

from core.character import point_label

from . import diagnostics_model as dm


def _cm(v):
    return "-" if v is None else f"{100.0 * v:.1f} cm"


def _f(v, fmt="{:.4g}"):
    return "-" if v is None else fmt.format(v)


def _pair_text(pairs):
    return "; ".join(f"{point_label(a)} - {point_label(b)}" for a, b in pairs) or "-"


class DiagnosticsPanel(QWidget):
    """Shows :meth:`RetargetResult.frame_info` for one frame and a per-clip summary."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.result = None
        self.status = QLabel("No clip loaded.", self, objectName="diagStatus")
        self.status.setWordWrap(True)
        self.splitter = QSplitter(Qt.Horizontal, self)
        self.frame_tree = QTreeWidget(self.splitter, objectName="frameTree")
        self.frame_tree.setHeaderLabels(["Current frame", "Value"])
        self.summary_tree = QTreeWidget(self.splitter, objectName="summaryTree")
        self.summary_tree.setHeaderLabels(["Clip summary", "Value"])
        self.splitter.setStretchFactor(0, 3)
        self.splitter.setStretchFactor(1, 2)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.status)
        lay.addWidget(self.splitter, 1)

    def set_vertical(self, vertical: bool) -> None:
        """Stack the two trees (side docks) or put them side by side (bottom dock)."""
        self.splitter.setOrientation(Qt.Vertical if vertical else Qt.Horizontal)

    def set_result(self, result, message: str = "") -> None:
        """Show diagnostics of ``result`` (``None``: nothing, with ``message``)."""
        self.result = result
        self.summary_tree.clear()
        self.frame_tree.clear()
        if result is None:
            self.status.setText(message or "No retargeting result.")
            return
        self.status.setText(message or "Retargeted.")
        s = dm.clip_summary(result.diagnostics, result.clip.n_frames)
        add = self._adder(self.summary_tree)
        add(None, "Frames", str(s["frames"]))
        add(None, "Frames with relations", str(s["frames_with_relations"]))
        for side in dm.SIDES.values():
            if side in s:
                top = add(None, side.capitalize(), "")
                d = s[side]
                add(top, "Worst key-point error", _cm(d["max_key_error"]))
                add(top, "Mean G", _f(d["mean_G"]))
                add(top, "Unreachable frames", str(d["unreachable_frames"]))
                add(top, "Limit-clamped frames", str(d["clamped_frames"]))
        self.summary_tree.expandAll()
        self.summary_tree.resizeColumnToContents(0)

    def set_frame(self, i: int) -> None:
        """Show the diagnostics of frame ``i``."""
        self.frame_tree.clear()
        if self.result is None:
            return
        i = min(max(int(i), 0), self.result.clip.n_frames - 1)
        info = self.result.frame_info(i)
        add = self._adder(self.frame_tree)
        add(None, "Frame", str(i + 1))
        rels = dm.relations(info)
        top = add(None, "Relations", str(len(rels)) if rels else "none (no contact nearby)")
        for r in rels:
            it = add(top, r["relation"] or "relation", f"weight {_f(r['weight'], '{:.2f}')}")
            add(it, "Key pair", _pair_text(r["key"]))
            add(it, "d1", _cm(r["d1"]))
            add(it, "Secondary pair", _pair_text(r["secondary"]))
            add(it, "d2", _cm(r["d2"]))
        for row in dm.side_rows(info):
            it = add(None, row["side"].capitalize(), "")
            add(it, "G", _f(row["G"]))
            for name, t in zip(dm.TERMS, row["terms"]):
                add(it, f"  {name} term", _f(t))
            add(it, "Key-point error", _cm(row["key_error"]))
            flags = [f for f, on in (("unreachable", row["unreachable"]), ("limit clamped", row["clamped"])) if on]
            add(it, "Flags", ", ".join(flags) or "none")
        self.frame_tree.expandAll()
        self.frame_tree.resizeColumnToContents(0)

    def frame_text(self) -> str:
        """All rows of the current-frame tree as text (tests read it)."""
        out = []

        def walk(it, depth):
            out.append("  " * depth + it.text(0) + ": " + it.text(1))
            for k in range(it.childCount()):
                walk(it.child(k), depth + 1)
        for k in range(self.frame_tree.topLevelItemCount()):
            walk(self.frame_tree.topLevelItem(k), 0)
        return "\n".join(out)

    @staticmethod
    def _adder(tree):
        def add(parent, name, value):
            it = QTreeWidgetItem([name, value])
            (parent.addChild(it) if parent is not None else tree.addTopLevelItem(it))
            return it
        return add
