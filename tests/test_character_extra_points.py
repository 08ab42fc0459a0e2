"""User points in the character file (format version 2), read back the same; version 1
files still read; bad extra points refused in one line."""

import json

import numpy as np
import pytest

from core.editing import AddExtraPoint, SetPoint, open_document
from core.editing.recovery import restore, write
from core.errors import FormatError
from core.io.resources import characters_dir
from core.model.character import POINT_INDEX, VERSION, ExtraPoint, load_character


def test_saved_character_gives_back_its_edited_and_extra_points(joe, tmp_path, sweep):
    doc = open_document(sweep, joe)
    doc.stack.push(SetPoint(doc, "menton_pt", "skullbase", (0.0, -0.11, 0.07)))
    doc.stack.push(AddExtraPoint(doc, "mole", "skullbase", (0.03, 0.05, 0.08)))
    doc.stack.push(AddExtraPoint(doc, "ring", "r_ring1", (0.0, -0.01, 0.0)))
    assert doc.character.extra_points is doc.extra_points      # one list: the character's
    p = tmp_path / "joe2.character.json"
    doc.character.save(p)
    d = json.loads(p.read_text())
    assert d["version"] == VERSION == 2
    assert d["extra_points"][0] == {"name": "mole", "joint": "skullbase", "offset": [0.03, 0.05, 0.08]}
    back = load_character(p)
    assert back.extra_points == [ExtraPoint("mole", "skullbase", (0.03, 0.05, 0.08)),
                                 ExtraPoint("ring", "r_ring1", (0.0, -0.01, 0.0))]
    k = POINT_INDEX["menton_pt"]
    assert np.allclose(back.point_offset[k], (0.0, -0.11, 0.07))
    assert np.array_equal(back.point_joint, doc.character.point_joint)
    again = open_document(sweep, back)                          # a new document shows them
    assert [q.name for q in again.extra_points] == ["mole", "ring"]
    back.save(tmp_path / "again.character.json")                # and saves the same again
    assert json.loads((tmp_path / "again.character.json").read_text())["extra_points"] == d["extra_points"]


def test_version_1_files_are_still_read(tmp_path):
    d = json.loads((characters_dir() / "Joe.character.json").read_text())
    d["version"] = 1
    d.pop("extra_points", None)
    (tmp_path / "old.character.json").write_text(json.dumps(d))
    old = load_character(tmp_path / "old.character.json")
    assert old.extra_points == [] and old.name == "Joe"


@pytest.mark.parametrize("points, message", [
    ([{"name": "menton_pt", "joint": "skullbase", "offset": [0, 0, 0]}], "already a sensitive point"),
    ([{"name": "a", "joint": "skullbase", "offset": [0, 0, 0]}] * 2, "already a sensitive point or another"),
    ([{"name": "a", "joint": "tail", "offset": [0, 0, 0]}], "unknown joint 'tail'"),
    ([{"name": "a", "joint": "skullbase", "offset": [0, float("nan"), 0]}], "extra_points"),
    ([{"name": " ", "joint": "skullbase", "offset": [0, 0, 0]}], "extra_points"),
    ([{"name": "a", "joint": "skullbase"}], "offset"),
])
def test_bad_extra_points_are_one_line_errors(tmp_path, points, message):
    d = json.loads((characters_dir() / "Joe.character.json").read_text())
    d["version"], d["extra_points"] = 2, points
    p = tmp_path / "bad.character.json"
    p.write_text(json.dumps(d))
    with pytest.raises(FormatError) as e:
        load_character(p)
    assert message in str(e.value) and "\n" not in str(e.value) and "bad.character.json" in str(e.value)


def test_recovery_keeps_the_extra_points(joe, tmp_path, sweep):
    doc = open_document(sweep, joe)
    doc.stack.push(AddExtraPoint(doc, "mole", "skullbase", (0.03, 0.05, 0.08)))
    rec = write(doc, tmp_path, "r1")
    back = restore(rec)
    assert [p.name for p in back.extra_points] == ["mole"]
    assert back.character.extra_points is back.extra_points


def test_move_user_point_undoes_and_merges(joe, sweep):
    from core.editing import SetExtraPoint
    from core.editing.commands import EditError
    doc = open_document(sweep, joe)
    doc.stack.push(AddExtraPoint(doc, "mole", "skullbase", (0.03, 0.05, 0.08)))
    before = doc.state()
    doc.stack.push(SetExtraPoint(doc, "mole", "r_wrist", (0.0, -0.05, 0.0), merge_id="d"))
    doc.stack.push(SetExtraPoint(doc, "mole", "r_wrist", (0.0, -0.06, 0.0), merge_id="d"))
    assert doc.stack.index == 2                                  # one drag: one step
    assert doc.character.extra_points[0] == ExtraPoint("mole", "r_wrist", (0.0, -0.06, 0.0))
    doc.stack.undo()
    assert doc.state() == before
    with pytest.raises(EditError):
        SetExtraPoint(doc, "nope", "skullbase", (0, 0, 0))
    with pytest.raises(EditError):
        SetExtraPoint(doc, "mole", "tail", (0, 0, 0))


def test_a_character_holds_at_most_the_points_its_file_can(joe, sweep):
    from core.editing.commands import EditError
    from core.model.character import MAX_EXTRA_POINTS
    doc = open_document(sweep, joe)
    for k in range(MAX_EXTRA_POINTS):
        doc.stack.push(AddExtraPoint(doc, f"p{k}", "skullbase", (0.0, 0.0, 0.01 * k)))
    with pytest.raises(EditError, match="at most"):
        AddExtraPoint(doc, "one_more", "skullbase", (0.0, 0.0, 0.0))
