"""signretarget benchmark: an exported folder scores its own source perfectly and the direct copy as evaluate's
"before" side; plain BVH results, missing and malformed files."""

import json

import pytest

from core.formats.bvh.convert import write_clip_bvh
from core.model.characters import get_character
from core.cli import main
from core.evaluation.evaluate import evaluate_library
from core.model.library import bundled_library, load_library, write_library
from core.retarget import direct

WORDS = ("EYE", "HUMAN", "GOOD", "DREAM", "CHIN")


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    base = tmp_path_factory.mktemp("bench")
    lib = bundled_library()
    write_library(base / "lib", [lib.load(w) for w in WORDS], name="small")
    assert main(["benchmark", "export", str(base / "out"), "--library", str(base / "lib"),
                 "--targets", "YuXin", "--quiet"]) == 0
    return base


def test_export_layout(bench):
    out = bench / "out"
    m = json.loads((out / "manifest.json").read_text())
    assert m["format"] == "signretarget-benchmark" and m["source"] == "Joe" and m["targets"] == ["YuXin"]
    assert sorted(w["gloss"] for w in m["words"]) == sorted(WORDS)
    for w in m["words"]:
        assert (out / "library" / w["file"]).exists()
        lab = json.loads((out / w["labels"]).read_text())
        assert lab["n_frames"] == w["n_frames"]
        if w["gloss"] == "EYE":
            eye = [c for c in lab["contacts"] if {c["a"], c["b"]} == {"r_eye_pt", "r_carpal_distal_phalanx_2_tip"}]
            assert eye and eye[0]["frames"] and eye[0]["min_distance_mm"] < 0.01
    for f in ("README.md", "metrics.json", "characters/Joe.json", "characters/YuXin.bvh"):
        assert (out / f).exists(), f
    assert "benchmark score" in (out / "README.md").read_text()


def test_scored_against_itself_it_is_perfect(bench, tmp_path):
    js = tmp_path / "s.json"
    assert main(["benchmark", "score", str(bench / "out" / "baselines" / "identity"), "--against",
                 str(bench / "out"), "--json", str(js), "--quiet"]) == 0
    t = json.loads(js.read_text())["targets"][0]
    s = t["before"]
    assert t["name"] == "Joe" and not t["failed"]
    assert s["recognition_rate"] == 1.0 and s["key_error_max_mm"] < 1e-3
    c = s["contacts"]
    assert c["contact"]["all"]["f1"] == 1.0 and c["contact_distance_error"]["max_mm"] < 1e-3
    assert c["palm_normal_error_deg"]["max"] < 1e-3


def test_direct_copy_scores_as_the_before_side_of_evaluate(bench, tmp_path):
    js = tmp_path / "d.json"
    assert main(["benchmark", "score", str(bench / "out" / "baselines" / "direct"), "--against",
                 str(bench / "out"), "--json", str(js), "--quiet"]) == 0
    got = json.loads(js.read_text())["targets"][0]["before"]
    ref = evaluate_library(load_library(bench / "lib"), ["YuXin"])["targets"][0]["before"]
    assert got["recognition_rate"] == ref["recognition_rate"]
    assert got["confusions"] == ref["confusions"]
    assert got["key_error_p95_mm"] == pytest.approx(ref["key_error_p95_mm"], abs=0.01)
    assert got["contacts"]["contact"]["all"]["f1"] == pytest.approx(ref["contacts"]["contact"]["all"]["f1"], abs=1e-3)


def test_plain_bvh_missing_and_bad_results(bench, tmp_path, capsys):
    yuxin = get_character("YuXin")
    res = tmp_path / "theirs" / "YuXin"
    res.mkdir(parents=True)
    lib = bundled_library()
    write_clip_bvh(res / "eye.bvh", direct(lib.load("EYE"), yuxin), yuxin, header=False)   # plain BVH, no header
    (res / "human.bvh").write_text("HIERARCHY\nROOT garbage {\n", encoding="utf-8")
    short = direct(lib.load("GOOD"), yuxin)
    short.dof = short.dof[:10]
    short.save(res / "good.sgclip")
    js = tmp_path / "p.json"
    assert main(["benchmark", "score", str(tmp_path / "theirs"), "--against", str(bench / "out"),
                 "--json", str(js), "--quiet"]) == 0
    t = json.loads(js.read_text())["targets"][0]
    assert set(t["failed"]) == {"HUMAN", "GOOD", "DREAM", "CHIN"}
    assert t["failed"]["DREAM"] == "missing" and "frames" in t["failed"]["GOOD"]
    assert t["before"]["words"] == len(WORDS) and t["before"]["recognition_rate"] <= 1 / len(WORDS)
    assert main(["benchmark", "score", str(tmp_path), "--against", str(bench / "out"), "--quiet"]) == 2
    assert "no folder named after a character" in capsys.readouterr().err
