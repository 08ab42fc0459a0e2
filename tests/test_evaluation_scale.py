"""evaluate at scale: the sides of the targets over processes give the same result."""

from core.evaluation.evaluate import evaluate_library
from core.model.library import bundled_library, write_library


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in ("seconds", "timing", "cpu")}
    if isinstance(d, list):
        return [_strip(x) for x in d]
    return d


def test_two_processes_give_the_same_evaluation(tmp_path):
    lib = bundled_library()
    small = write_library(tmp_path / "lib", [lib.load(g) for g in ("EYE", "CLAP", "THINK", "NEAR")],
                          name="Four", character="Joe")
    one = evaluate_library(small, ["YuXin", "Lili"], workers=1)
    two = evaluate_library(small, ["YuXin", "Lili"], workers=2)
    assert _strip(two) == _strip(one)
    assert [t["name"] for t in two["targets"]] == ["YuXin", "Lili"]
    assert two["targets"][0]["after"]["contacts"]["peak_acceleration_m_s2"]["ratio_to_direct_max"] > 0
    assert two["words"][0]["results"]["YuXin"]["after"]["word"] == "EYE"
