"""Diagnostics panel: the current frame's pairs, G and its terms, errors and flags."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QSplitter, QTreeWidget, QTreeWidgetItem, QVBoxLayout, QWidget

from core.model.character import point_label

from . import diagnostics_model as dm
from .explain import diagnostic_tip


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
        self.points: dict = {}
        self.names: dict = {}
        self.frame_relations: list = []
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
        self.frame_relations = []
        if result is None:
            self.status.setText(message or "No retargeting result.")
            return
        self.status.setText(message or "Retargeted.")
        s = dm.clip_summary(result.diagnostics, result.clip.n_frames)
        add = self._adder(self.summary_tree)
        add(None, "Frames", str(s["frames"]))
        add(None, "Frames with relations", str(s["frames_with_relations"]))
        pins = getattr(result.clip, "pins", None) or []
        if pins:
            add(None, "Contact pins", str(len(pins)))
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

    def set_poses(self, points_by_role: dict, names: dict | None = None) -> None:
        """The sensitive points of each pane over the clip, for the frame's own distances.

        ``points_by_role``: role -> (N, 55, 3) metres (forward kinematics of the
        pane's motion); ``names``: role -> how the panel names that pane.
        """
        self.points = {r: p for r, p in points_by_role.items() if p is not None}
        self.names = dict(names or {})

    def _frame_points(self, i):
        return {r: p[min(i, p.shape[0] - 1)] for r, p in self.points.items()}

    def set_frame(self, i: int) -> None:
        """Show the diagnostics of frame ``i`` (0-based)."""
        self.frame_tree.clear()
        self.frame_relations = []
        if self.result is None:
            return
        i = min(max(int(i), 0), self.result.clip.n_frames - 1)
        info = self.result.frame_info(i)
        add = self._adder(self.frame_tree)
        add(None, "Frame", str(i + 1))
        rels = dm.relations(info)
        top = add(None, "Relations", str(len(rels)) if rels else "none (no contact nearby)")
        pts = self._frame_points(i)
        for r in rels:
            self._add_relation(add, top, r, i, pts)
        self._add_pins(add, i, pts)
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

    def _add_relation(self, add, top, r, i, pts):
        """One relation: its weight, pairs, this frame's distances and where a held pair came from."""
        held = dm.infer_held_from(r, i, self.points.get("source"))
        dist = dm.frame_distances(r, pts)
        self.frame_relations.append({**r, "held": held, "distances": dist})
        weight = f"weight {_f(r['weight'], '{:.2f}')}"
        if held is not None:
            weight += ", " + (f"held from frame {held + 1}" if held >= 0 else "held from another frame")
        it = add(top, r["relation"] or "relation", weight)
        add(it, "Key pair", _pair_text(r["key"]))
        for role, d in dist["key"].items():
            add(it, self._distance_row("d1", role), _cm(d))
        if held is not None:
            add(it, "Pair held from", (f"frame {held + 1}" if held >= 0 else "another frame")
                + f" (d1 there {_cm(r['d1'])})")
        if r["secondary"]:
            add(it, "Secondary pair", _pair_text(r["secondary"]))
            for role, d in dist["secondary"].items():
                add(it, self._distance_row("d2", role), _cm(d))

    def _add_pins(self, add, i, pts) -> None:
        """The clip's contact pins on frame ``i``: the pair in human names, the frames (from
        1, as the timeline), the weight and the pair's distance on each pane this frame."""
        from core.editing.names import point_name
        pins = [p for p in (getattr(self.result.clip, "pins", None) or []) if p.start <= i <= p.end]
        if not pins:
            return
        top = add(None, "Pins", str(len(pins)))
        for p in pins:
            it = add(top, p.name or f"{point_name(p.a)} on {point_name(p.b)}",
                     f"frames {p.start + 1}-{p.end + 1}, weight {_f(p.weight, '{:.2f}')}")
            add(it, "Pair", f"{point_name(p.a)} - {point_name(p.b)}")
            for role, P in pts.items():
                d = dm.pair_distance(P, p.a, p.b)
                if d is not None:
                    add(it, f"distance on {self.names.get(role, role)}, this frame", _cm(d))

    def _distance_row(self, d: str, role: str) -> str:
        return f"{d} on {self.names.get(role, role)}, this frame"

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
            tip = diagnostic_tip(name)
            if tip:
                it.setToolTip(0, tip)
                it.setToolTip(1, tip)
            (parent.addChild(it) if parent is not None else tree.addTopLevelItem(it))
            return it
        return add
