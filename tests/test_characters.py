"""Bundled characters: files validate, match their builder, points sit where documented."""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from core.model.character import HEAD_POINTS, POINT_INDEX, POINT_NAMES, Character, load_character
from core.model.character_builder import BUNDLED, PHALANX_FRACTIONS, bundled_character
from core.model.characters import bundled_names, get_character
from core.errors import FormatError
from core.model.kinematics import rest_points
from core.io.resources import characters_dir
from core.model.skeleton import DIGITS, JOINT_INDEX

NAMES = ["Joe", "Lisa", "Jali", "YuXin", "Susan", "Lili"]


def test_six_bundled_characters_standard_first():
    assert bundled_names() == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_file_matches_builder(name):
    c = load_character(characters_dir() / f"{name}.character.json")
    b = bundled_character(name)
    assert_allclose(c.offsets, b.offsets, atol=1e-6)
    assert_allclose(c.point_offset, b.point_offset, atol=1e-6)
    assert_allclose(c.limits, b.limits, atol=1e-9)
    assert len(POINT_NAMES) == 55 and c.point_offset.shape == (55, 3)


@pytest.mark.parametrize("name", NAMES)
def test_head_points_on_the_face(name):
    c = get_character(name)
    head = c.body["head"]
    centre = c.rest_joint_positions()[JOINT_INDEX["skullbase"]] + head["centre"]
    rx, ry, rz = head["radii"]
    P = rest_points(c)
    for n in HEAD_POINTS:
        p = P[POINT_INDEX[n]] - centre
        r = (p[0] / rx) ** 2 + (p[1] / ry) ** 2 + (p[2] / rz) ** 2
        if n == "pronasale_pt":
            assert r > 1.0 and p[2] > 0.8 * rz          # the nose tip stands out in front
        else:
            assert abs(r - 1.0) < 0.12, (n, r)           # on (or just under) the head surface
    for s in "lr":
        eye = P[POINT_INDEX[f"{s}_eye_pt"]] - centre
        assert eye[2] > 0.7 * rz and (eye[0] > 0) == (s == "l")   # front of the face, own side
    assert P[POINT_INDEX["skull_vertex_pt"]][1] == pytest.approx(P[:, 1].max())
    assert P[POINT_INDEX["menton_pt"]][1] < P[POINT_INDEX["stomion_pt"]][1] < P[POINT_INDEX["pronasale_pt"]][1]


@pytest.mark.parametrize("name", NAMES)
def test_fingertips_at_end_of_distal_phalanges(name):
    c = get_character(name)
    pos = c.rest_joint_positions()
    P = rest_points(c)
    L = c.hand_length()
    for s in "lr":
        for k, d in enumerate(DIGITS, start=1):
            j2, j3 = pos[JOINT_INDEX[f"{s}_{d}2"]], pos[JOINT_INDEX[f"{s}_{d}3"]]
            tip = P[POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]]
            bone = (j3 - j2) / np.linalg.norm(j3 - j2)
            assert_allclose(tip - j3, bone * PHALANX_FRACTIONS[d][3] * L, atol=2e-3 * L)
        # the palm faces the body's midline at rest
        palm = P[POINT_INDEX[f"{s}_palm_centre_pt"]]
        back = P[POINT_INDEX[f"{s}_back_of_hand_pt"]]
        assert (palm[0] < back[0]) == (s == "l")


def test_characters_differ_in_proportion_not_only_size():
    m = {n: get_character(n).key_measures() for n in NAMES}
    ratios = {n: np.array([m[n][k] / m[n]["stature"] for k in
                           ("head_height", "shoulder_width", "upper_arm", "forearm", "hand")])
              for n in NAMES}
    for n in NAMES[1:]:
        assert np.max(np.abs(ratios[n] / ratios["Joe"] - 1)) > 0.05, n
    assert m["YuXin"]["stature"] < 1.3 and m["YuXin"]["head_height"] / m["YuXin"]["stature"] > 0.16
    assert m["Jali"]["stature"] > 1.9


def test_missing_field_is_one_line_error(tmp_path):
    d = json.loads((characters_dir() / "Joe.character.json").read_text())
    del d["sensitive_points"]["l_eye_pt"]
    p = tmp_path / "bad.character.json"
    p.write_text(json.dumps(d))
    with pytest.raises(FormatError) as e:
        load_character(p)
    msg = str(e.value)
    assert "bad.character.json" in msg and "l_eye_pt" in msg and "\n" not in msg
    d = json.loads((characters_dir() / "Joe.character.json").read_text())
    del d["body"]
    p.write_text(json.dumps(d))
    with pytest.raises(FormatError, match="body"):
        load_character(p)
    p.write_text("{not json")
    with pytest.raises(FormatError, match=r"bad.character.json:1: invalid JSON"):
        load_character(p)


def test_character_save_roundtrip(tmp_path):
    c = get_character("Susan")
    c.save(tmp_path / "s.character.json")
    c2 = load_character(tmp_path / "s.character.json")
    assert_allclose(c2.offsets, c.offsets, atol=1e-6)
    assert c2.name == "Susan" and isinstance(c2, Character)


def test_nan_offset_rejected(tmp_path):
    d = json.loads((characters_dir() / "Joe.character.json").read_text())
    d["joints"]["l_elbow"]["offset"] = [0, float("nan"), 0]
    p = tmp_path / "n.character.json"
    p.write_text(json.dumps(d))          # json writes NaN as a bare token
    with pytest.raises(FormatError, match=r"joints\.l_elbow\.offset\[1\]: non-finite number NaN is not allowed"):
        load_character(p)


def test_bundled_measures_documented():
    for n in NAMES:
        assert BUNDLED[n][1]               # each has a description of its defining measures
