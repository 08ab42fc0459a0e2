"""Human names wherever a user reads a point, a joint or a DOF (issue 24 item 7): undo
texts and the pin table say "right index fingertip", "right elbow flexion"."""

import pytest

from conftest import sweep_clip
from core.editing import SetPoint, open_document
from core.editing.names import dof_name, joint_name, point_name
from core.editing.pose import drag_point, pick_point, set_dof
from core.model.kinematics import forward
from core.model.skeleton import DOF_NAMES, JOINT_NAMES, dof


def test_names():
    assert point_name("r_carpal_distal_phalanx_2_tip") == "right index fingertip"
    assert dof_name("r_elbow_flexion") == "right elbow flexion"
    assert dof_name(dof("head_rotation")) == "head rotation"
    assert joint_name("r_index2") == "right index finger, middle joint"
    assert dof_name("r_index2_flexion") == "right index finger middle joint flexion"
    assert point_name("my_tip") == "user point my_tip"
    for n in DOF_NAMES:                                   # every DOF has a name without "_"
        assert "_" not in dof_name(n)
    for j in JOINT_NAMES:
        assert "_" not in joint_name(j)


def test_undo_texts_use_human_names(joe):
    doc = open_document(sweep_clip(20), joe)
    doc.stack.push(set_dof(doc, 5, dof("r_elbow_flexion"), 1.0))
    assert doc.stack.undo_text() == "Set right elbow flexion"
    tip = "r_carpal_distal_phalanx_2_tip"
    from core.model.character import POINT_INDEX
    here = forward(doc.character, doc.clip.dof[5:6]).points[0, POINT_INDEX[tip]]
    doc.stack.push(drag_point(doc, 5, "r", tip, here + [0.0, 0.01, 0.0]))
    assert doc.stack.undo_text() == "Drag right index fingertip"
    doc.stack.push(SetPoint(doc, "menton_pt", "skullbase", [0.0, -0.11, 0.08]))
    assert doc.stack.undo_text() == f"Move {point_name('menton_pt')}"
    assert "_" not in doc.stack.undo_text()
    P = forward(doc.character, doc.clip.dof[5:6])
    doc.stack.push(pick_point(doc, 5, "menton_pt", P.positions[0, JOINT_NAMES.index("skullbase")]
                              + [0.0, -0.05, 0.09]))
    assert "_" not in doc.stack.undo_text() and doc.stack.undo_text().startswith("Pick ")


@pytest.mark.gui
def test_the_pin_table_shows_human_names(editing_window, qtbot, tmp_path, open_file):
    from core.editing import AddPin
    from core.model.clip import ContactPin
    w = editing_window
    sweep_clip(30).save(tmp_path / "s.sgclip")
    open_file(w, tmp_path / "s.sgclip")
    ed = w.editing
    ed.push(AddPin(ed.doc, ContactPin("r_carpal_distal_phalanx_2_tip", "r_eye_pt", 4, 9)))
    t = ed.pins.table
    assert t.item(0, 1).text() == "right index fingertip"
    assert t.item(0, 1).toolTip() == "r_carpal_distal_phalanx_2_tip"
    assert "_" not in t.item(0, 2).text()
    assert w.actions_by_name["undo"].text() == "&Undo Add pin"
    # pins appear in the diagnostics, in human names, on the frames they cover
    qtbot.waitUntil(lambda: w.result is not None and len(w.result.clip.pins) == 1
                    and not w.runner.running, timeout=90000)
    w.diagnostics.set_frame(6)
    text = w.diagnostics.frame_text()
    assert "Pins" in text and "right index fingertip - right eye" in text
    assert "frames 5-10" in text                        # from 1, as the timeline counts
    w.diagnostics.set_frame(15)
    assert "Pins" not in w.diagnostics.frame_text()
