"""ELAN export read back by pympi and re-imported; the review command line."""

import csv
import json

import pytest

from core.cli import main
from core.review.elan import RELATION_COLUMNS, export_reviews, export_study, import_reviews, review_items
from core.model.reviews import ASPECTS, STATUSES, WordReview, load_reviews
from core.review.session import ANSWERS, Session
from core.review.study import Study

pympi = pytest.importorskip("pympi")


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def reviewed(small_library):
    store = load_reviews(small_library.folder)
    store.set(WordReview("EYE", "Lisa", "needs-work", "anna", note="index on the nose; ünïcode & <xml>",
                         aspects=("contact", "location")))
    store.set(WordReview("FIGHT", "Lisa", "approved", "ben"))
    store.set(WordReview("EYE", "Joe", "approved", "anna", aspects=("non-manual",)))
    store.set(WordReview("HUMAN", "Lisa", "needs-work", "ben", note="", aspects=ASPECTS))
    store.save()
    return small_library, store


def test_reviews_export_reads_back_in_pympi_and_reimports_with_nothing_lost(reviewed, tmp_path):
    lib, store = reviewed
    path = export_reviews(tmp_path / "reviews.eaf", review_items(lib, store))
    eaf = pympi.Elan.Eaf(str(path))
    tiers = eaf.get_tier_names()
    assert {"gloss", "target", "status@anna", "status@ben", "aspects@anna", "note@anna"} <= set(tiers)
    assert eaf.get_parameters_for_tier("status@anna")["ANNOTATOR"] == "anna"
    assert eaf.get_parameters_for_tier("status@anna")["PARENT_REF"] == "gloss"
    lt = eaf.get_parameters_for_tier("status@anna")["LINGUISTIC_TYPE_REF"]
    assert eaf.get_parameters_for_linguistic_type(lt)["CONTROLLED_VOCABULARY_REF"] == "review-status"
    cv = [v[0][0][0] for v in eaf.get_cv_entries("review-status").values()]
    assert sorted(cv) == sorted(STATUSES)
    glosses = sorted(v for _s, _e, v in eaf.get_annotation_data_for_tier("gloss"))
    assert glosses == ["EYE", "EYE", "FIGHT", "HUMAN"]
    notes = [v for *_x, v, _p in eaf.get_ref_annotation_data_for_tier("note@anna")]
    assert "index on the nose; ünïcode & <xml>" in notes
    linked = {d["RELATIVE_LINK_URL"]: d["MIME_TYPE"] for d in eaf.get_secondary_linked_files()}
    assert linked == {"./reviews_distances.csv": "text/plain", "./reviews_tsconf.xml": "text/xml"}
    rows = [r for r in csv.reader((tmp_path / "reviews_distances.csv").open()) if not r[0].startswith("#")]
    frames = sum(c.n_frames for _r, c in review_items(lib, store))
    assert len(rows) == frames and all(len(r) == 1 + len(RELATION_COLUMNS) for r in rows)
    times = [float(r[0]) for r in rows]
    assert times == sorted(times)
    back, problems = import_reviews(path)
    assert problems == []
    assert {r.key: r for r in back} == {r.key: r for r in store.all()}


def test_edits_made_in_elan_come_back_and_bad_values_are_reported(reviewed, tmp_path):
    lib, store = reviewed
    path = export_reviews(tmp_path / "r.eaf", review_items(lib, store), series=False)
    eaf = pympi.Elan.Eaf(str(path))
    # an ELAN user changes ben's FIGHT rating and adds a nonsense value to anna's
    for tier, new in (("status@ben", {"FIGHT": "needs-work"}), ("status@anna", {"EYE": "splendid"})):
        for aid, (ref, value, prev, svg) in list(eaf.tiers[tier][1].items()):
            gloss = eaf.get_parent_aligned_annotation(ref)[2]
            if gloss in new and (tier != "status@anna" or value == "needs-work"):
                eaf.tiers[tier][1][aid] = (ref, new[gloss], prev, svg)
    eaf.to_file(str(path))
    back, problems = import_reviews(path)
    got = {r.key: r for r in back}
    assert got[("fight", "lisa")].status == "needs-work"
    assert len(problems) == 1 and "splendid" in problems[0]
    assert ("eye", "joe") in got and ("eye", "lisa") not in got


def test_study_export_has_one_answer_tier_per_reviewer(tmp_path, small_library):
    from core.review.merge import merge_sessions
    from core.review.stimuli import prepare
    st = Study(words=["EYE", "FIGHT"], targets=["Lisa"], conditions=["direct", "retargeted", "standard"],
               library=str(small_library.folder))
    for who in ("anna", "ben"):
        s = Session.create(tmp_path / f"{who}.review.jsonl", st, who)
        while (t := s.next_trial()) is not None:
            s.answer(t, "recognised" if t.condition != "direct" else "unsure", typed=t.word, comment=who)
    m = merge_sessions(sorted(tmp_path.glob("*.review.jsonl")))
    path = export_study(tmp_path / "study.eaf", st, m.answers, prepare(small_library, st))
    eaf = pympi.Elan.Eaf(str(path))
    assert {"answer@anna", "answer@ben", "perceived@ben", "comment@anna", "condition", "target"} <= \
        set(eaf.get_tier_names())
    assert sorted(v[0][0][0] for v in eaf.get_cv_entries("recognition").values()) == sorted(ANSWERS)
    got = eaf.get_ref_annotation_data_for_tier("answer@ben")
    assert len(got) == 6 and {v for *_x, v, _p in got} == {"recognised", "unsure"}


def test_import_of_a_broken_eaf_is_one_line(tmp_path):
    from core.errors import FormatError
    bad = tmp_path / "bad.eaf"
    bad.write_text("<ANNOTATION_DOCUMENT><TIER")
    with pytest.raises(FormatError) as e:
        import_reviews(bad)
    assert "\n" not in str(e.value) and "bad.eaf" in str(e.value)


def test_cli_study_answers_report_csv_html(capsys, tmp_path, small_library):
    spec = tmp_path / "study.json"
    rc, out, _ = run(capsys, "review-study", "new", "--library", small_library.folder, "--targets", "Lisa,Jali",
                     "--reviewer", "anna", "-o", tmp_path / "anna.review.jsonl", "--save-spec", spec, "--seed", 4)
    assert rc == 0 and "16 trials for anna" in out
    rc, out, _ = run(capsys, "review-study", "new", "--spec", spec, "--reviewer", "ben",
                     "-o", tmp_path / "ben.review.jsonl")
    assert rc == 0
    for who in ("anna", "ben"):
        s = Session.open(tmp_path / f"{who}.review.jsonl")
        while (t := s.next_trial()) is not None:
            s.answer(t, "recognised" if t.condition == "retargeted" or t.word == "EYE" else "not-recognised")
    rc, out, _ = run(capsys, "review-study", "status", tmp_path / "ben.review.jsonl")
    assert rc == 0 and "16 of 16" in out and "finished" in out
    rc, out, err = run(capsys, "review-report", tmp_path / "anna.review.jsonl", tmp_path / "ben.review.jsonl",
                       "--csv", tmp_path / "r.csv", "--html", tmp_path / "r.html", "--json", tmp_path / "r.json")
    assert rc == 0, err
    lines = out.splitlines()
    assert lines[0].split() == ["model", "Lisa", "Jali"]
    assert lines[1].startswith("B.R.R") and "25.0%" in lines[1]      # EYE of 4 words, both reviewers
    assert lines[2].startswith("A.R.R") and lines[2].count("100.0%") == 2
    assert any(ln.startswith("recognizer A.R.R") for ln in lines)
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    model = {(r["target"], r["condition"]): r for r in rows if r["scope"] == "model"}
    assert model[("Lisa", "direct")]["n"] == "8" and float(model[("Lisa", "direct")]["rate"]) == 0.25
    assert model[("Jali", "retargeted")]["recognizer_rate"] != ""
    html = (tmp_path / "r.html").read_text()
    assert "<svg" in html and "Table 2" in html and "Fleiss" in html
    res = json.loads((tmp_path / "r.json").read_text())
    assert res["agreement"]["kappa"] == pytest.approx(1.0) and res["reviewers"] == ["anna", "ben"]
    rc, out, err = run(capsys, "review-export-eaf", tmp_path / "s.eaf", "--no-series", "--sessions",
                       tmp_path / "anna.review.jsonl", tmp_path / "ben.review.jsonl")
    assert rc == 0 and "16 trials, 32 answers of 2 reviewers" in out, err
    assert {"answer@anna", "answer@ben"} <= set(pympi.Elan.Eaf(str(tmp_path / "s.eaf")).get_tier_names())


def test_cli_word_review_and_eaf_round_trip(capsys, tmp_path, small_library):
    rc, out, _ = run(capsys, "review-word", "eye", "--library", small_library.folder, "--target", "Lisa",
                     "--status", "needs-work", "--reviewer", "anna", "--note", "on the nose", "--aspects",
                     "contact,location")
    assert rc == 0 and "EYE on Lisa: needs-work" in out
    rc, out, _ = run(capsys, "review-word", "--library", small_library.folder)
    assert "contact location" in out and "1 reviews" in out
    eaf = tmp_path / "w.eaf"
    rc, out, _ = run(capsys, "review-export-eaf", eaf, "--library", small_library.folder)
    assert rc == 0 and eaf.exists() and (tmp_path / "w_distances.csv").exists()
    before = (small_library.folder / "reviews.json").read_text()
    rc, out, _ = run(capsys, "review-import-eaf", eaf, "--library", small_library.folder)
    assert rc == 0 and "0 changed" in out and (small_library.folder / "reviews.json").read_text() == before
    rc, _out, err = run(capsys, "review-word", "EYE", "--library", small_library.folder, "--status", "approved",
                        "--aspects", "smell")
    assert rc == 2 and "smell" in err and len(err.strip().splitlines()) == 1


def test_cli_bad_session_file_and_help(capsys, tmp_path):
    bad = tmp_path / "x.review.jsonl"
    bad.write_bytes(b"\x00\x01garbage")
    rc, _out, err = run(capsys, "review-report", bad, "--no-recognizer")
    assert rc == 2 and "no session file has a readable header" in err
    rc, _out, err = run(capsys, "review-study", "status", bad)
    assert rc == 2 and "x.review.jsonl" in err and len(err.strip().splitlines()) == 1
    for cmd in ("review-report", "review-study", "review-word", "review-export-eaf", "review-import-eaf"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
        assert cmd in capsys.readouterr().out
