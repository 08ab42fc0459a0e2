"""*Pick on body* in the Sensitive points panel: place the selected point where the body is clicked.

The button arms a one-shot pick (pose mode need not be on); the next left click
on the standard character's body fixes the point to the body part that was hit
(its joint) at the clicked spot (the offset in that joint's frame), as one
command (:func:`core.editing.pose.pick_point`).  Pressing the button again
before clicking disarms it.
"""

from __future__ import annotations

from PySide6.QtWidgets import QPushButton

from core.editing.pose import pick_point
from core.model.character import POINT_INDEX, point_label


def add_pick_button(editor, mode) -> QPushButton:
    """Add the *Pick on body* button to ``editor`` (an :class:`app.editing.points_editor.PointsEditor`)."""
    b = QPushButton("Pick on body", editor, objectName="pickOnBody", checkable=True)
    b.setToolTip("Click, then click on the standard character's body: the selected sensitive "
                 "point moves there (onto the part that was clicked)")
    b.toggled.connect(lambda on: arm(editor, mode, b, on))
    bar = editor.layout().itemAt(0).layout()
    bar.insertWidget(max(bar.count() - 1, 0), b)    # before the stretch
    mode.pick_button = b
    return b


def arm(editor, mode, button, on: bool) -> None:
    """Arm (``on``) or disarm the pick of the point selected in ``editor``'s table."""
    status = mode.w.statusBar()
    if not on:
        mode.point_to_pick = None
        return
    r = editor.table.currentRow()
    item = editor.table.item(r, 0) if r >= 0 else None
    name = item.text() if item is not None else ""
    if name not in POINT_INDEX:
        status.showMessage("Select one of the 55 sensitive points in the table first "
                           "(user points are moved by typing their offset)", 6000)
        button.setChecked(False)
        return
    mode.point_to_pick = name
    status.showMessage(f"Click on the standard character where the {point_label(name)} should be", 10000)


def place_point(mode, hit) -> None:
    """Move the armed point to ``hit`` (a :class:`app.editing.pose_pick.Hit`) and disarm."""
    name, mode.point_to_pick = mode.point_to_pick, None
    cmd = mode._push(lambda: pick_point(mode.c.doc, mode.frame(), name, hit.world, part=hit.part))
    button = getattr(mode, "pick_button", None)
    if button is not None:
        button.blockSignals(True)
        button.setChecked(False)
        button.blockSignals(False)
    if cmd is not None:
        mode.w.statusBar().showMessage(f"{point_label(name)} is now on {hit.part}", 6000)
