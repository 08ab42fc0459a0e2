"""Screenshot of pose editing for the docs: ``python -m tools.screenshot_pose [PNG]``.

Opens EYE from the bundled library on Lisa, turns pose mode on, clicks the
right forearm in the standard pane (the elbow is selected and tinted), then
drags the right index fingertip 50 pixels to the right and 40 up with real
mouse events (the arm follows by IK, one undo step) and grabs the window once
the retargeting of the edit has arrived.  Needs a display:
``xvfb-run -a -s "-screen 0 1600x1000x24"``.
"""

from __future__ import annotations

import sys

import app  # noqa: F401  (selects PySide6 for qtpy)

from tools.screenshot_editing import spin, scripted_app, scripted_window, wait_retargeted

FRAME = 14


def _screen(w, world):
    from PySide6.QtCore import QPoint
    from core.model.kinematics import forward
    from app.editing import pose_pick
    w.viewport.render_now()
    doc = w.editing.doc
    pts = forward(doc.character, doc.clip.dof[w.timeline.frame][None]).points[0]
    x, y = pose_pick.qt_xy(w.viewport, pose_pick.to_drawn(w.viewport, pts, world))
    return QPoint(round(x), round(y))


def _drag(qapp, widget, a, b, steps=10):
    from PySide6.QtCore import QEvent, QPointF, Qt
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtTest import QTest
    QTest.mousePress(widget, Qt.LeftButton, Qt.NoModifier, a)
    for k in range(1, steps + 1):
        p = a + (b - a) * (k / steps)
        qapp.sendEvent(widget, QMouseEvent(QEvent.MouseMove, QPointF(p), QPointF(widget.mapToGlobal(p)),
                                           Qt.NoButton, Qt.LeftButton, Qt.NoModifier))
        spin(qapp, 0.03)
    QTest.mouseRelease(widget, Qt.LeftButton, Qt.NoModifier, b)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    out = argv[0] if argv else "docs/pose-editing.png"
    from PySide6.QtCore import QPoint, Qt
    from PySide6.QtTest import QTest
    from core.model.character import POINT_INDEX
    from core.model.kinematics import forward
    from core.model.skeleton import JOINT_INDEX
    qapp = scripted_app("screenshot")
    w = scripted_window(qapp, "EYE")
    w.timeline.set_frame(FRAME)
    pm = w.editing.pose
    pm.action.trigger()
    w.resizeDocks([pm.dock], [220], Qt.Vertical)
    spin(qapp, 0.3)
    doc = w.editing.doc
    P = forward(doc.character, doc.clip.dof[FRAME][None])
    tip = P.points[0, POINT_INDEX["r_carpal_distal_phalanx_2_tip"]]
    grab = 0.5 * (P.positions[0, JOINT_INDEX["r_index3"]] + tip)
    a = _screen(w, grab)
    _drag(qapp, w.viewport.plotter, a, a + QPoint(50, -40))
    P = forward(doc.character, doc.clip.dof[FRAME][None])
    fore = 0.5 * (P.positions[0, JOINT_INDEX["r_elbow"]] + P.positions[0, JOINT_INDEX["r_wrist"]])
    QTest.mouseClick(w.viewport.plotter, Qt.LeftButton, Qt.NoModifier, _screen(w, fore))
    spin(qapp, 0.3)
    wait_retargeted(qapp, w)
    w.timeline.set_frame(FRAME)
    spin(qapp, 0.3)
    w.viewport.render_now()
    qapp.processEvents()
    from app.native_view import grab_window   # Qt alone cannot read the native 3D view
    ok = grab_window(w).save(out)
    print(("saved " if ok else "could not save ") + out, "--", doc.stack.undo_text(), doc.stack.index)
    doc.stack.set_clean()
    w.close()
    return 0 if ok else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
