"""core.io: bounded strict JSON, schema validation with field paths, regular files only."""

import json
import os

import pytest

from core import io
from core.model.character import load_character
from core.model.clip import load_clip
from core.errors import FormatError
from core.model.library import load_library
from core.io.resources import characters_dir, library_dir


@pytest.mark.parametrize("text, match", [
    ('{"a": [1, NaN]}', r"f\.json:1: .*a\[1\]: non-finite number NaN is not allowed"),
    ('{"a":\n {"b": [1e400]}}', r":2: .*a\.b\[0\]: non-finite number Infinity"),
    ('[' * 1200 + ']' * 1200, "nested deeper than 64 levels"),
    ('{"x": "\\ud800"}', r"x: text holds an unpaired surrogate"),
    ('{"\\udc00": 1}', "field name holds an unpaired surrogate"),
    ('1' + '0' * 5000, r"number too long \(5001 characters\)"),
    ('{"a": 1,}', r"f\.json:1: invalid JSON"),
    ('', "invalid JSON"),
])
def test_bad_json_is_one_line(text, match):
    with pytest.raises(FormatError, match=match) as e:
        io.parse_json(text, "f.json", "test file")
    assert "\n" not in str(e.value)


def test_good_json_passes():
    assert io.parse_json('{"a": [1, 2.5, "\\ud83d\\ude00"], "b": null}') == {"a": [1, 2.5, "😀"], "b": None}


def test_deep_but_allowed_nesting_loads():
    assert io.parse_json("[" * 60 + "]" * 60, max_depth=64)


def test_devices_fifos_and_folders_are_refused(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    for p, match in [("/dev/zero", "not a regular file"), (tmp_path / "fifo", "not a regular file"),
                     (tmp_path, "a folder"), (tmp_path / "none", "No such file"),
                     ("a\x00b", "unusable file name"), ("\ud800.json", "unusable file name|No such"),
                     ("x" * 300, "File name too long")]:
        with pytest.raises(FormatError, match=match):
            io.load_json(p, "test file")


def test_size_limit_before_reading(tmp_path):
    p = tmp_path / "big.json"
    p.write_text("[" + "1," * 1000 + "1]")
    with pytest.raises(FormatError, match="too large"):
        io.load_json(p, "test file", max_bytes=100)


def test_schema_message_names_the_field(tmp_path):
    d = json.loads((library_dir() / "eye.sgclip").read_text())
    for change, match in [({"fps": -1}, "clip file: fps: must be a positive number"),
                          ({"extra": "abc"}, "clip file: extra: must be an object"),
                          ({"provenance": []}, "provenance: must be an object"),
                          ({"contact_class": "x"}, "contact_class: must be one of"),
                          ({"root": [[0] * 5] * 43}, r"root\[0\]: must hold 6 numbers"),
                          ({"pins": [{"a": "menton_pt", "b": "r_eye_pt", "start": 0}]},
                           r"pins\[0\]: missing the field 'end'"),
                          ({"pins": [{"a": "menton_pt", "b": "nose", "start": 0, "end": 3}]},
                           r"pins\[0\]\.b: unknown sensitive point 'nose'"),
                          ({"pins": [{"a": "menton_pt", "b": "r_eye_pt", "start": 5, "end": 99}]},
                           r"pins\[0\]: frames 5\.\.99"),
                          ({"version": 2}, "version: unsupported version")]:
        p = tmp_path / "c.sgclip"
        p.write_text(json.dumps({**d, **change}))
        with pytest.raises(FormatError, match=match):
            load_clip(p)
    frames = [list(r) for r in d["frames"]]
    frames[4][2] = True
    p.write_text(json.dumps({**d, "frames": frames}))
    with pytest.raises(FormatError, match=r"frames\[4\]\[2\]: must be a number, got true"):
        load_clip(p)


def test_pins_and_root_round_trip(tmp_path):
    d = json.loads((library_dir() / "eye.sgclip").read_text())
    n = len(d["frames"])
    d["pins"] = [{"a": "r_carpal_distal_phalanx_2_tip", "b": "r_eye_pt", "start": 2, "end": 9,
                  "weight": 2.0, "name": "tip on eye"}]
    d["root"] = [[0.0, 0.0, 0.01 * k, 0.0, 5.0, 0.0] for k in range(n)]
    p = tmp_path / "r.sgclip"
    p.write_text(json.dumps(d))
    c = load_clip(p)
    assert c.pins[0].end == 9 and c.root.shape == (n, 6)
    c.save(tmp_path / "r2.sgclip")
    assert load_clip(tmp_path / "r2.sgclip").pins == c.pins


@pytest.mark.parametrize("where, value, match", [
    (("body", "head"), 5, r"body\.head: must be an object"),
    (("body", "head", "radii"), [0.1, -1, 0.1], r"body\.head\.radii\[1\]: must be more than 0"),
    (("measures", "key", "stature"), "tall", r"measures\.key\.stature: must be a length"),
    (("limits", "chest_flexion"), [10, 5], r"limits\.chest_flexion: must be \[min, max\]"),
    (("joints", "l_tail"), {"offset": [0, 0, 0]}, "unknown joint 'l_tail'"),
])
def test_character_fields_checked(tmp_path, where, value, match):
    d = json.loads((characters_dir() / "Joe.character.json").read_text())
    o = d
    for k in where[:-1]:
        o = o[k]
    o[where[-1]] = value
    p = tmp_path / "c.character.json"
    p.write_text(json.dumps(d))
    with pytest.raises(FormatError, match=match):
        load_character(p)


@pytest.mark.parametrize("entries, match", [
    (5, "entries: must be a list"),
    ([{"gloss": "A"}], r"entries\[0\]: missing the field 'file'"),
    ([{"gloss": "A", "file": "a.sgclip", "frames": "x"}], r"entries\[0\]\.frames: must be a whole number"),
    ([{"gloss": "A", "file": "../a.sgclip"}], r"entries\[0\]\.file: points outside"),
])
def test_library_index_checked(tmp_path, entries, match):
    (tmp_path / "library.json").write_text(json.dumps(
        {"format": "signretarget-library", "version": 1, "entries": entries}))
    with pytest.raises(FormatError, match=match):
        load_library(tmp_path)


def test_check_with_a_schema_of_ones_own():
    s = {"type": "object", "required": ["n"], "properties": {"n": {"type": "integer", "minimum": 1}}}
    assert io.check({"n": 2}, s) == {"n": 2}
    with pytest.raises(FormatError, match=r"^r\.json: review file: n: must be at least 1, got 0$"):
        io.check({"n": 0}, s, "r.json", "review file")


def test_saved_files_carry_the_software(tmp_path):
    from core.version import software
    c = load_clip(library_dir() / "eye.sgclip")
    c.save(tmp_path / "e.sgclip")
    assert json.loads((tmp_path / "e.sgclip").read_text())["provenance"]["software"] == software()
    j = load_character(characters_dir() / "Joe.character.json")
    j.save(tmp_path / "j.character.json")
    assert json.loads((tmp_path / "j.character.json").read_text())["provenance"]["software"] == software()
