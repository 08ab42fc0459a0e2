"""signretarget evaluate on a small library writes valid JSON and HTML."""

import json
from html.parser import HTMLParser

import pytest

from core.cli import main
from core.cli import cmd_evaluate
from core.model.library import bundled_library, write_library

WORDS = ("EYE", "HUMAN", "GOOD")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    lib = bundled_library()
    folder = tmp_path_factory.mktemp("lib") / "small"
    write_library(folder, [lib.load(w) for w in WORDS], name="small")
    return folder


class _Check(HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack, self.tags = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag not in ("meta", "br", "img", "rect", "line", "input"):
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in ("rect", "line", "meta", "img"):
            return
        assert self.stack and self.stack[-1] == tag, (tag, self.stack[-3:])
        self.stack.pop()


def test_evaluate_writes_json_and_html(small, tmp_path, capsys):
    js, ht = tmp_path / "e.json", tmp_path / "e.html"
    rc = main(["evaluate", "--library", str(small), "--targets", "Lisa,YuXin", "--json", str(js),
               "--html", str(ht), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "B.R.R" in out and "A.R.R" in out and "Lisa" in out and "YuXin" in out
    r = json.loads(js.read_text(encoding="utf-8"))
    assert r["format"] == "signretarget-evaluation" and r["n_words"] == 3
    assert [t["name"] for t in r["targets"]] == ["Lisa", "YuXin"]
    assert r["standard_recognition_rate"] == 1.0
    for t in r["targets"]:
        for when in ("before", "after"):
            s = t[when]
            assert 0.0 <= s["recognition_rate"] <= 1.0 and s["words"] == 3
            assert sum(s["error_histogram"]["counts"]) > 0
        assert t["before"]["key_error_median_mm"] > 5.0      # a direct copy breaks the contacts
    assert {w["gloss"] for w in r["words"]} == set(WORDS)
    text = ht.read_text(encoding="utf-8")
    p = _Check()
    p.feed(text)
    p.close()
    assert not p.stack and "svg" in p.tags and "table" in p.tags
    assert "Table 2" in text and "HUMAN" in text


def test_bad_library_is_a_one_line_error(tmp_path, capsys):
    rc = main(["evaluate", "--library", str(tmp_path), "--targets", "Lisa"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "not a library folder" in err and "\n" not in err


def test_unknown_target_is_a_one_line_error(small, capsys):
    rc = main(["evaluate", "--library", str(small), "--targets", "Nobody", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "Nobody" in err and "\n" not in err


def test_render_frames_without_renderer_says_so(small, tmp_path, capsys):
    assert cmd_evaluate.RENDERER is None
    rc = main(["evaluate", "--library", str(small), "--targets", "Lisa", "--quiet",
               "--render-frames", "EYE", "--html", str(tmp_path / "e.html")])
    assert rc == 0 and "not rendered" in capsys.readouterr().err


@pytest.mark.slow
def test_render_frames_with_the_app_renderer(small, tmp_path, monkeypatch):
    pytest.importorskip("pyvista")
    from app.report_render import render_panels
    monkeypatch.setattr(cmd_evaluate, "RENDERER", lambda panels: render_panels(panels, size=(600, 240)))
    ht = tmp_path / "e.html"
    assert main(["evaluate", "--library", str(small), "--targets", "Lisa", "--quiet",
                 "--render-frames", "EYE", "--html", str(ht)]) == 0
    assert ht.read_text(encoding="utf-8").count("data:image/png;base64,") == 1


@pytest.mark.slow
def test_renderer_draws_something():
    pytest.importorskip("pyvista")
    import io

    import numpy as np
    from PIL import Image

    from app.report_render import render_panels
    from core.model.characters import get_character
    lib = bundled_library()
    c = lib.load("EYE")
    png = render_panels([("Joe", get_character("Joe"), c.dof[25]),
                         ("YuXin", get_character("YuXin"), c.dof[25])], size=(400, 200))
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    assert img.shape == (200, 400, 3)
    assert (img.min(axis=2) < 200).mean() > 0.05        # not a blank white image


def test_evaluate_scale_row(small, tmp_path, capsys):
    js = tmp_path / "s.json"
    rc = main(["evaluate", "--library", str(small), "--targets", "YuXin", "--scale", "3,12",
               "--json", str(js), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0 and "recognizer scale" in out
    rows = json.loads(js.read_text(encoding="utf-8"))["recognizer_scale"]
    assert [r["words"] for r in rows] == [3, 12]
    assert all(r["ms_per_decision"] > 0 and 1 <= r["dtw_per_decision"] <= r["words"] for r in rows)


def test_evaluate_scale_rejects_bad_sizes(small, capsys):
    rc = main(["evaluate", "--library", str(small), "--targets", "YuXin", "--scale", "ten", "--quiet"])
    assert rc == 2 and "--scale" in capsys.readouterr().err


def test_evaluate_a_synthetic_library_with_its_timing(small, tmp_path, capsys):
    """--synthetic N: N words made from the library's (its 3 and their variants); the time line
    and ``timing`` give the CPU seconds of all processes and per stage."""
    js = tmp_path / "syn.json"
    rc = main(["evaluate", "--library", str(small), "--targets", "Lili", "--synthetic", "7",
               "--workers", "2", "--json", str(js), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0 and "CPU s in all processes (2 workers)" in out
    r = json.loads(js.read_text(encoding="utf-8"))
    glosses = [w["gloss"] for w in r["words"]]
    assert r["n_words"] == 7 and len(set(glosses)) == 7 and set(glosses[:3]) == set(WORDS)
    assert [g.split("~")[-1] for g in glosses[3:]] == ["1", "1", "1", "2"]
    assert "synthetic, 7 words" in r["library"] and r["standard_recognition_rate"] == 1.0
    t = r["timing"]
    assert t["workers"] == 2 and t["cpu_s"] > 0 and t["wall_s"] > 0
    assert {"retargeting", "recognition", "metrics", "kinematics", "source side"} <= set(t["stages_cpu_s"])
    assert t["cpu_s"] >= 0.9 * sum(t["stages_cpu_s"].values())    # the workers' CPU counted too
    assert main(["evaluate", "--library", str(small), "--synthetic", "1", "--quiet"]) == 2
    assert "--synthetic" in capsys.readouterr().err


def test_worst_words_and_the_contact_rows(small, tmp_path, capsys):
    from core.evaluation.evaluate import worst_words
    js, ht = tmp_path / "w.json", tmp_path / "w.html"
    assert main(["evaluate", "--library", str(small), "--targets", "YuXin", "--json", str(js),
                 "--html", str(ht), "--render-worst", "2", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "contact F1 after, all" in captured.out and "EYE" not in captured.err.split("rendering")[0]
    r = json.loads(js.read_text(encoding="utf-8"))
    worst = worst_words(r, 2)
    assert len(worst) == 2 and set(worst) <= set(WORDS)
    errs = {w["gloss"]: w["results"]["YuXin"]["after_contact_error_max_mm"] or 0.0 for w in r["words"]}
    rest = set(WORDS) - set(worst)
    assert min(errs[w] for w in worst) >= max(errs[w] for w in rest) or any(
        w["results"]["YuXin"]["after"]["word"] != w["gloss"] for w in r["words"])
    assert "Contact F1 per kind" in ht.read_text(encoding="utf-8")


def test_the_table_lists_a_dozen_confusions_per_class():
    from core.evaluation.evaluate import TABLE_CONFUSIONS, _listed
    items = [f"W{k}->rejected" for k in range(TABLE_CONFUSIONS + 5)]
    assert _listed(items).endswith(f"W{TABLE_CONFUSIONS - 1}->rejected and 5 more")
    assert _listed(items[:3]) == "W0->rejected, W1->rejected, W2->rejected"
