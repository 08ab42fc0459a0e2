"""The command line: listings, info, retarget, and bad input handling."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.cli import main
from core.model.clip import load_clip
from core.model.library import bundled_library

TARGETS = ["Lisa", "Jali", "YuXin", "Susan", "Lili"]
ROOT = Path(__file__).resolve().parents[1]


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_characters_lists_six(capsys):
    rc, out, _ = run(capsys, "characters")
    assert rc == 0
    for n in ["Joe"] + TARGETS:
        assert n in out
    rc, out, _ = run(capsys, "characters", "--json")
    rows = json.loads(out)
    assert [r["name"] for r in rows] == ["Joe"] + TARGETS
    assert all(r["stature"] > 1.0 for r in rows)


def test_words_bundled_and_json(capsys):
    rc, out, _ = run(capsys, "words")
    assert rc == 0 and "EYE" in out and "hand-head" in out
    rc, out, _ = run(capsys, "words", "--json")
    rows = json.loads(out)
    assert len(rows) >= 40
    assert all(Path(r["path"]).exists() for r in rows)
    assert {r["contact_class"] for r in rows} >= {"hand-head", "hand-hand", "near-miss", "none"}


def test_info_on_each_kind(capsys, tmp_path):
    lib = bundled_library()
    rc, out, _ = run(capsys, "info", str(lib.folder))
    assert rc == 0 and json.loads(out)["kind"] == "library"
    rc, out, _ = run(capsys, "info", str(lib.clip_path(lib.entry("EYE"))))
    d = json.loads(out)
    assert d["kind"] == "clip" and d["gloss"] == "EYE" and d["frames"] > 10
    rc, out, _ = run(capsys, "info", str(ROOT / "resources/characters/YuXin.character.json"))
    assert json.loads(out)["kind"] == "character"


@pytest.mark.parametrize("target", TARGETS)
def test_retarget_bundled_clip_to_every_target(capsys, tmp_path, target):
    lib = bundled_library()
    src = lib.clip_path(lib.entry("EYE"))
    out = tmp_path / f"eye-{target}.sgclip"
    rep = tmp_path / "report.json"
    rc, o, e = run(capsys, "retarget", str(src), "--target", target, "-o", str(out), "--report", str(rep))
    assert rc == 0, e
    c = load_clip(out)
    assert c.character == target and c.provenance["method"] == "paper"
    assert c.provenance["source"] == "Joe" and c.provenance["settings"]["alpha"] == 0.8
    r = json.loads(rep.read_text())
    assert r["summary"]["r"]["max_key_error_mm"] <= 0.1
    assert len(r["frames_detail"]) == c.n_frames


def test_retarget_direct_and_bvh_output(capsys, tmp_path):
    lib = bundled_library()
    src = lib.clip_path(lib.entry("HUMAN"))
    rc, _, e = run(capsys, "retarget", str(src), "--target", "Lili", "--method", "direct",
                   "-o", str(tmp_path / "h.sgclip"))
    assert rc == 0, e
    assert np.array_equal(load_clip(tmp_path / "h.sgclip").dof, load_clip(src).dof)
    rc, _, e = run(capsys, "retarget", str(src), "--target", "Lili", "-o", str(tmp_path / "h.bvh"))
    assert rc == 0, e
    assert (tmp_path / "h.bvh").read_text().startswith("HIERARCHY")


def _bad_clip(tmp_path):
    p = tmp_path / "broken.sgclip"
    p.write_text('{"format": "signretarget-clip", "version": 1, "fps": 30, "dof_names": [], ')
    return p


@pytest.mark.parametrize("argv", [
    lambda t, bad: ["retarget", str(bad), "--target", "Lisa", "-o", str(t / "o.sgclip")],
    lambda t, bad: ["retarget", str(bundled_library().clip_path(bundled_library().entries[0])),
                    "--target", "Nobody", "-o", str(t / "o.sgclip")],
    lambda t, bad: ["info", str(t / "missing.sgclip")],
    lambda t, bad: ["words", "--library", str(t)],
    lambda t, bad: ["convert", str(bad), str(t / "o.bvh")],
])
def test_bad_input_one_line_exit_2_nothing_written(capsys, tmp_path, argv):
    bad = _bad_clip(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    rc, out, err = run(capsys, *argv(tmp_path, bad))
    assert rc == 2
    lines = [x for x in err.strip().splitlines() if x]
    assert len(lines) == 1 and lines[0].startswith("signretarget: error:"), err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_entry_point_subprocess(tmp_path):
    exe = Path(sys.executable).with_name("signretarget")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "app.launcher"]
    bad = _bad_clip(tmp_path)
    r = subprocess.run(cmd + ["info", str(bad)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "broken.sgclip" in r.stderr
    r = subprocess.run(cmd + ["--help"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0
    for sub in ("characters", "words", "info", "convert", "retarget", "bench", "evaluate"):
        assert sub in r.stdout
