"""Word reviews, blind studies, session files (append, resume, recovery, merge), statistics."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from core.errors import FormatError, SignRetargetError
from core.review.merge import merge_sessions
from core.model.reviews import ReviewStore, WordReview, carry_reviews, load_reviews
from core.review.session import Session, read_events
from core.review.stats import correct, fleiss, rate, summarise
from core.review.study import Study, Trial, make_study, select_words, spread_words

ROOT = Path(__file__).resolve().parents[1]


# ---- word reviews --------------------------------------------------------------------
def test_reviews_round_trip_and_unreviewed_default(small_library):
    store = load_reviews(small_library.folder)
    assert store.get("EYE", "Lisa").status == "unreviewed"
    r = store.set(WordReview("EYE", "Lisa", "needs-work", "anna", note="on the nose",
                             aspects=("location", "contact")))
    assert r.date and r.aspects == ("contact", "location")   # canonical order
    store.set(WordReview("FIGHT", "Joe", "approved", "ben"))
    store.save()
    again = load_reviews(small_library.folder)
    assert again.get("eye", "lisa") == r
    assert again.status("EYE") == "needs-work" and again.status("FIGHT") == "approved"
    assert again.status("HUMAN") == "unreviewed"
    again.set(WordReview("EYE", "Lisa", "unreviewed"))     # clearing removes the entry
    assert ("eye", "lisa") not in again.reviews


@pytest.mark.parametrize("text, what", [
    ('{"format": "signretarget-reviews", "version": 1, "reviews": [{"gloss": "EYE", "target": "Lisa", '
     '"status": "great"}]}', "reviews[0].status"),
    ('{"format": "signretarget-reviews", "version": 9, "reviews": []}', "version"),
    ('{"format": "signretarget-reviews", "version": 1, "reviews": [{"gloss": "EYE", "target": "Lisa", '
     '"status": "approved", "aspects": ["smell"]}]}', "aspects"),
    ("{not json", "invalid JSON"),
])
def test_bad_reviews_file_is_a_one_line_format_error(tmp_path, text, what):
    (tmp_path / "reviews.json").write_text(text)
    with pytest.raises(FormatError) as e:
        load_reviews(tmp_path)
    assert what in str(e.value) and "\n" not in str(e.value) and "reviews.json" in str(e.value)
    assert (tmp_path / "reviews.json").read_text() == text   # nothing overwritten


def test_reviews_are_carried_into_a_batch_retargeted_library(small_library, tmp_path):
    from app.batch_job import batch_steps
    from core.model.characters import get_character
    store = load_reviews(small_library.folder)
    store.set(WordReview("EYE", "Lisa", "needs-work", "anna", note="n", aspects=("contact",)))
    store.set(WordReview("EYE", "YuXin", "approved", "anna"))
    store.save()
    gen = batch_steps(small_library, get_character("Joe"), [get_character("Lisa")], tmp_path / "out",
                      method="direct")
    written = None
    while written is None:
        try:
            next(gen)
        except StopIteration as stop:
            written = stop.value
    out = load_reviews(written[0])
    assert list(out.reviews) == [("eye", "lisa")]           # only the reviews made on Lisa
    r = out.get("EYE", "Lisa")
    assert (r.status, r.note, r.aspects) == ("needs-work", "n", ("contact",))
    assert r.carried_from == str(small_library.folder)
    assert carry_reviews(small_library.folder, tmp_path / "none", "Jali") == 0


def test_the_batch_command_carries_the_reviews(small_library, tmp_path, capsys):
    from core.cli import main
    store = load_reviews(small_library.folder)
    store.set(WordReview("FIGHT", "Jali", "approved", "ben"))
    store.save()
    rc = main(["batch", str(small_library.folder), "--targets", "Jali,Lisa", "-o", str(tmp_path / "out"),
               "--workers", "1", "--method", "direct", "--quiet"])
    assert rc == 0, capsys.readouterr().err
    jali = sorted((tmp_path / "out").glob("*jali"))[0]
    assert load_reviews(jali).get("FIGHT", "Jali").status == "approved"
    lisa = sorted((tmp_path / "out").glob("*lisa"))[0]
    assert not (lisa / "reviews.json").exists()


# ---- studies ---------------------------------------------------------------------------
def test_study_order_is_seeded_per_reviewer_and_complete(lib):
    st = make_study(lib, ["Lisa", "Jali"], ("direct", "retargeted", "standard"), "sample", 10, seed=7)
    assert len(st.words) == 10 and set(st.words) <= set(lib.glosses())
    assert len(st.trials()) == 10 * (2 * 2 + 1)
    a1, a2, b = st.order("anna"), st.order("anna"), st.order("ben")
    assert a1 == a2 and a1 != b and sorted(a1, key=str) == sorted(st.trials(), key=str)
    assert all(x.word != y.word for x, y in zip(a1, a1[1:]))   # never the same word twice in a row
    again = Study.from_dict(json.loads(json.dumps(st.to_dict())))
    assert again.id == st.id and again.order("anna") == a1
    other = make_study(lib, ["Lisa", "Jali"], ("direct", "retargeted", "standard"), "sample", 10, seed=8)
    assert other.id != st.id


def test_word_selection_modes(lib):
    assert select_words(lib) == lib.glosses()
    hh = select_words(lib, "class", 0, ["hand-head"])
    assert hh and all(lib.entry(g).contact_class == "hand-head" for g in hh)
    assert select_words(lib, "sample", 5, seed=1) == select_words(lib, "sample", 5, seed=1)
    assert len(select_words(lib, "class", 3, ["hand-head", "hand-hand"], seed=2)) == 3
    with pytest.raises(SignRetargetError):
        select_words(lib, "class", 0, ["elbow"])
    with pytest.raises(SignRetargetError):
        Study(words=["EYE"], targets=["Lisa"], conditions=["mirror"])


def test_spread_words_when_it_cannot_avoid_repeats():
    trials = [Trial("A", "Lisa", "direct"), Trial("A", "Lisa", "retargeted"), Trial("B", "Lisa", "direct")]
    out = spread_words(trials)
    assert [t.word for t in out] == ["A", "B", "A"]
    assert [t.word for t in spread_words(trials[:2])] == ["A", "A"]


# ---- sessions --------------------------------------------------------------------------
@pytest.fixture
def study():
    return Study(words=["EYE", "FIGHT", "HESITATE", "HUMAN"], targets=["Lisa", "Jali"],
                 conditions=["direct", "retargeted"], seed=3, source="Joe")


def answer_all(s, kinds=("recognised", "not-recognised", "unsure")):
    k = 0
    while (t := s.next_trial()) is not None:
        s.answer(t, kinds[k % len(kinds)], typed=t.word if k % 4 == 0 else "", replays=k % 2, response_s=1.5)
        k += 1


def test_each_answer_is_on_disk_before_the_next_trial(tmp_path, study):
    path = tmp_path / "anna.review.jsonl"
    s = Session.create(path, study, "anna")
    for k in range(5):
        t = s.next_trial()
        s.answer(t, "recognised", comment=f"c{k}")
        _h, answers, _e, rec = read_events(path)           # a fresh reader sees it at once
        assert [a.comment for a in answers] == [f"c{j}" for j in range(k + 1)] and not rec.damaged
    with pytest.raises(SignRetargetError):
        s.answer(answers[0].trial, "unsure")
    with pytest.raises(SignRetargetError):
        Session.create(path, study, "anna")                 # never overwrite a session


def test_pause_and_resume_continue_with_the_first_unanswered(tmp_path, study):
    path = tmp_path / "s.review.jsonl"
    s = Session.create(path, study, "anna")
    for _ in range(3):
        s.answer(s.next_trial(), "recognised")
    s.mark("pause")
    r = Session.open(path)
    assert r.done == 3 and r.next_trial() == s.order[3] and r.order == s.order
    r.mark("resume")
    answer_all(r)
    assert Session.open(path).finished and Session.open(path).done == 16


def test_truncated_and_corrupted_files_recover_every_complete_answer(tmp_path, study):
    path = tmp_path / "s.review.jsonl"
    s = Session.create(path, study, "anna")
    for _ in range(6):
        s.answer(s.next_trial(), "recognised")
    lines = path.read_bytes().split(b"\n")
    # line 4 (the 3rd answer) overwritten by garbage, the last answer cut in half
    lines[3] = b"\xff\xfe garbage {"
    path.write_bytes(b"\n".join(lines[:-2]) + b"\n" + lines[-2][:40])
    r = Session.open(path)
    assert r.done == 4                                     # answers 1, 2, 4, 5 survive
    assert [ln for ln, _n, _w in r.recovery.lost] == [4, 7]
    msg = r.recovery.summary()
    assert "not UTF-8" in msg and "cut short" in msg and "s.review.jsonl:7" in msg
    # answering again keeps the new line whole; the lost trials come back in the order
    lost = {s.order[2].id, s.order[5].id}
    assert {t.id for t in r.order if t.id not in r.answers} >= lost
    r.answer(r.next_trial(), "unsure")
    again = Session.open(path)
    assert again.done == 5 and len(again.recovery.lost) == 2


def test_well_formed_lines_that_break_the_format_are_reported(tmp_path, study):
    path = tmp_path / "s.review.jsonl"
    s = Session.create(path, study, "anna")
    s.answer(s.next_trial(), "recognised")
    good = json.loads(path.read_text().splitlines()[1])
    bad = [dict(good, answer="maybe"), dict(good, replays=-1), dict(good, trial={"word": "EYE"}), [1, 2],
           {"kind": "gossip"}, dict(good, response_s=float("nan"))]
    with path.open("a") as f:
        for b in bad:
            f.write(json.dumps(b) + "\n")
    r = Session.open(path)
    assert r.done == 1 and [ln for ln, _n, _w in r.recovery.lost] == [3, 4, 5, 6, 7, 8]
    why = [w for _l, _n, w in r.recovery.lost]
    assert "answer" in why[0] and "maybe" in why[0] and "replays" in why[1] and "target" in why[2]
    assert "not a JSON object" in why[3] and "gossip" in why[4] and "NaN" in why[5]


def test_a_bad_study_file_is_one_line(tmp_path, capsys):
    from core.cli import main
    spec = tmp_path / "study.json"
    spec.write_text('{"words": [], "targets": ["Lisa"], "conditions": ["direct"]}')
    rc = main(["review-study", "new", "--spec", str(spec), "--reviewer", "a", "-o", str(tmp_path / "a.jsonl")])
    err = capsys.readouterr().err
    assert rc == 2 and "study.json" in err and "words" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "a.jsonl").exists()


def test_nul_filled_tail_and_lost_header(tmp_path, study):
    path = tmp_path / "s.review.jsonl"
    s = Session.create(path, study, "anna")
    s.answer(s.next_trial(), "recognised")
    path.write_bytes(path.read_bytes() + b"\x00" * 64)     # what a crash can leave after the last write
    assert Session.open(path).done == 1
    lines = path.read_bytes().split(b"\n")
    path.write_bytes(b"{broken header\n" + b"\n".join(lines[1:]))
    with pytest.raises(FormatError, match="no readable header.*1 answers"):
        Session.open(path)
    header, answers, _e, rec = read_events(path)
    assert header is None and len(answers) == 1 and rec.header_lost


KILLED = r"""
import sys, time
from core.review.session import Session
s = Session.open(sys.argv[1])
while (t := s.next_trial()) is not None:
    s.answer(t, "recognised", comment="from the child")
    print(len(s.answers), flush=True)
    time.sleep(0.05)
"""


def test_resume_after_the_process_is_killed(tmp_path, study):
    path = tmp_path / "s.review.jsonl"
    Session.create(path, study, "anna")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-c", KILLED, str(path)], stdout=subprocess.PIPE, env=env, text=True)
    try:
        seen = 0
        deadline = time.monotonic() + 60
        while seen < 5 and time.monotonic() < deadline:
            seen = int(p.stdout.readline() or 0)
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait(10)
        p.stdout.close()
    assert p.returncode == -signal.SIGKILL and seen >= 5
    r = Session.open(path)
    assert r.done >= seen and not r.recovery.damaged      # every answer it reported is on disk
    nxt = r.next_trial()
    assert nxt == r.order[r.done] and all(t.id in r.answers for t in r.order[:r.done])
    answer_all(r)
    assert Session.open(path).done == len(study.trials())


# ---- merging and statistics ----------------------------------------------------------------
def test_merge_reports_a_trial_answered_twice_and_counts_it_once(tmp_path, study):
    a = Session.create(tmp_path / "a1.review.jsonl", study, "anna")
    b = Session.create(tmp_path / "b.review.jsonl", study, "ben")
    answer_all(a)
    answer_all(b)
    a2 = Session.create(tmp_path / "a2.review.jsonl", study, "anna")   # anna again, on another machine
    a2.answer(a2.next_trial(), "unsure")
    files = [a.path, b.path, a2.path]
    m = merge_sessions(files)
    assert len(m.answers) == 32 and m.reviewers == ["anna", "ben"]
    assert len(m.duplicates) == 1 and m.duplicates[0][1].answer == "unsure"
    assert any("answered twice" in p for p in m.problems())
    m2 = merge_sessions([a.path, a.path, b.path])            # the same file given twice
    assert len(m2.answers) == 32 and any("read twice" in p for p in m2.problems())
    other = Study(words=["EYE"], targets=["Lisa"], conditions=["direct"], seed=1)
    Session.create(tmp_path / "o.review.jsonl", other, "cat")
    with pytest.raises(SignRetargetError, match="different studies"):
        merge_sessions([a.path, tmp_path / "o.review.jsonl"])


def wilson(k, n, z=1.959963984540054):
    """The Wilson score interval written out."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def A(word, target, condition, answer, reviewer="anna", typed=""):
    from core.review.session import Answer
    return Answer(Trial(word, target, condition), answer, reviewer, typed=typed, at="2026-01-01T00:00:00")


def test_rates_and_wilson_intervals_against_hand_computed_values():
    ans = [A("EYE", "Lisa", "direct", "recognised"), A("CHIN", "Lisa", "direct", "recognised", typed="chin"),
           A("NOSE", "Lisa", "direct", "recognised", typed="EYE"),     # recognised, but as another word
           A("EAR", "Lisa", "direct", "unsure")]
    assert [correct(a) for a in ans] == [True, True, False, False]
    r = rate(ans)
    assert (r["n"], r["recognised"], r["unsure"], r["rate"]) == (4, 2, 1, 0.5)
    lo, hi = wilson(2, 4)
    assert r["ci_low"] == pytest.approx(lo, abs=1e-12) and r["ci_high"] == pytest.approx(hi, abs=1e-12)
    assert r["ci_low"] == pytest.approx(0.15004, abs=1e-5) and r["ci_high"] == pytest.approx(0.84996, abs=1e-5)
    r = rate([A("EYE", "Lisa", "direct", "recognised")] * 9 + [A("EYE", "Lisa", "direct", "not-recognised")])
    assert r["rate"] == 0.9 and r["ci_low"] == pytest.approx(wilson(9, 10)[0]) and r["ci_high"] < 1
    assert rate([])["rate"] is None


def test_fleiss_kappa_against_a_hand_computed_example():
    # (anna, ben) per trial: (R, R), (R, N), (N, N), (U, U)
    # P_i = 1, 0, 1, 1 -> P = 3/4; p_j = 3/8, 3/8, 2/8 -> Pe = 22/64; kappa = (3/4 - 22/64) / (1 - 22/64) = 13/21
    pairs = [("EYE", "recognised", "recognised"), ("CHIN", "recognised", "not-recognised"),
             ("NOSE", "not-recognised", "not-recognised"), ("EAR", "unsure", "unsure")]
    ans = [A(w, "Lisa", "direct", x, "anna") for w, x, _ in pairs] + \
          [A(w, "Lisa", "direct", y, "ben") for w, _, y in pairs]
    k = fleiss(ans)
    assert k["kappa"] == pytest.approx(13 / 21, abs=1e-12) and (k["subjects"], k["raters"]) == (4, 2)
    assert fleiss(ans[:4])["kappa"] is None                 # one reviewer: no agreement to measure
    same = [A(w, "Lisa", "direct", "recognised", r) for w in ("EYE", "CHIN") for r in ("anna", "ben")]
    assert fleiss(same)["kappa"] is None and "one category" in fleiss(same)["note"]


def test_summary_table2_layout_per_word_and_confusion(tmp_path):
    from core.review.merge import Merged
    from core.review.stats import table
    st = Study(words=["EYE", "CHIN"], targets=["Lisa", "Jali"], conditions=["direct", "retargeted"])
    ans = [A("EYE", "Lisa", "direct", "not-recognised"), A("CHIN", "Lisa", "direct", "recognised", typed="NOSE"),
           A("EYE", "Lisa", "retargeted", "recognised"), A("CHIN", "Lisa", "retargeted", "recognised"),
           A("EYE", "Jali", "direct", "recognised"), A("CHIN", "Jali", "direct", "unsure"),
           A("EYE", "Jali", "retargeted", "recognised"), A("CHIN", "Jali", "retargeted", "recognised")]
    res = summarise(Merged(study=st, answers=ans))
    lisa, jali = res["targets"]
    assert (lisa["direct"]["rate"], lisa["retargeted"]["rate"]) == (0.0, 1.0)
    assert (jali["direct"]["rate"], jali["retargeted"]["rate"]) == (0.5, 1.0)
    words = {w["gloss"]: w for w in res["words"]}
    assert words["CHIN"]["direct"]["rate"] == 0.0 and words["EYE"]["direct"]["rate"] == 0.5
    assert res["confusion"]["CHIN"] == {"CHIN": 2, "NOSE": 1, "(unsure)": 1}
    text = table(res)
    assert text.splitlines()[1].startswith("B.R.R") and "0.0% [0-66]" in text and "100.0%" in text
