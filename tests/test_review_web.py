"""The blind study as a web folder: export, the page in a real browser, the answers back in.

The export renders real videos (``python -m app.review.web_render`` in a child
process, 192x144 at 5 frames per second to stay quick); the browser is
Debian's Chromium driven headless by Playwright (no browser download) and is
skipped, with the reason, when either is missing.
"""

import hashlib
import json
import os
import re
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np
import pytest

from core.cli import main
from core.review import web
from core.review.session import Session, read_events
from core.review.study import CONDITIONS, Study, make_study

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
SIZE = (192, 144)   # 4:3 as the default 640x480
REVIEWERS = ["rosa", "ben"]
TIMINGS = {}


def _hashes(folder) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in Path(folder).iterdir() if p.is_file()}


def _page_data(folder) -> dict:
    text = (Path(folder) / "study.js").read_text("ascii")
    assert text.startswith("window.SIGNRETARGET_STUDY = ")
    return json.loads(text.split("=", 1)[1].strip().rstrip(";"))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A 10-trial study (5 words on Lisa, direct and retargeted), a desktop session of anna with
    every trial answered, and the study exported for the web with the command line."""
    pytest.importorskip("imageio_ffmpeg")
    if not web.gui_available():
        pytest.skip("the GUI extras (pyvista, PySide6, imageio-ffmpeg) render the videos")
    from core.model.library import bundled_library
    from core.io.atomic import write_json_atomic
    root = tmp_path_factory.mktemp("webstudy")
    sessions = root / "sessions"
    sessions.mkdir()
    study = make_study(bundled_library(), ["Lisa"], ("direct", "retargeted"), "sample", 5, seed=11)
    write_json_atomic(sessions / "study.json", study.to_dict())
    desk = Session.create(sessions / "anna.review.jsonl", study, "anna")
    while (t := desk.next_trial()) is not None:
        desk.answer(t, "recognised" if t.condition == "retargeted" else "unsure", response_s=2.0)
    out = root / "web"
    t0 = time.perf_counter()
    rc = main(["review-study", "export-web", str(sessions / "study.json"), "-o", str(out),
               "--reviewers", ",".join(REVIEWERS), "--size", "{}x{}".format(*SIZE), "--fps", "5"])
    TIMINGS["export"] = time.perf_counter() - t0
    assert rc == 0
    key = web.load_key(web.key_path(sessions / "study.json"), study)
    return {"study": study, "out": out, "sessions": sessions, "key": key, "root": root,
            "trials": {sid: tid for sid, tid in key["stimuli"].items()}}


def test_export_writes_the_page_the_videos_and_the_key_outside_the_folder(exported):
    out, study, key = exported["out"], exported["study"], exported["key"]
    names = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert names == {"index.html", "app.js", "style.css", "study.js"} | {f"v/t{k:03d}.mp4" for k in range(1, 11)}
    assert (exported["sessions"] / "study.web-key.json").is_file() and not list(out.rglob("*key*"))
    assert out.stat().st_mode & 0o755 == 0o755          # readable by a web server
    data = _page_data(out)
    assert data["study"] == study.id and data["trials"] == 10 and sorted(data["reviewers"]) == sorted(REVIEWERS)
    for r in REVIEWERS:   # each reviewer's seeded blind order, as the desktop session has it
        assert [key["stimuli"][s] for s in data["reviewers"][r]] == [t.id for t in study.order(r)]
    assert data["reviewers"]["rosa"] != data["reviewers"]["ben"]
    assert set(study.words) <= set(data["vocabulary"])
    import imageio_ffmpeg
    for p in sorted((out / "v").iterdir()):
        gen = imageio_ffmpeg.read_frames(str(p))
        meta = gen.__next__()
        n = sum(1 for _ in gen)
        assert tuple(meta["size"]) == SIZE and meta["fps"] == 5 and meta["codec"].startswith("h264")
        assert n >= 2
    print(f"export of 10 trials at {SIZE}, 5 fps: {TIMINGS.get('export', float('nan')):.1f} s")
    # exporting again (one more reviewer) keeps the secret: the names stay, old orders stay
    rc = main(["review-study", "export-web", str(exported["sessions"] / "study.json"), "-o", str(out),
               "--reviewers", "rosa,zoe", "--size", "{}x{}".format(*SIZE), "--fps", "5"])
    assert rc == 0
    again = _page_data(out)
    assert again["reviewers"]["rosa"] == data["reviewers"]["rosa"] and set(again["reviewers"]) == {"rosa", "ben", "zoe"}
    assert web.load_key(web.key_path(exported["sessions"] / "study.json"))["secret"] == key["secret"]


def test_export_refuses_a_folder_that_is_not_a_web_study(exported, tmp_path, capsys):
    other = tmp_path / "documents"
    other.mkdir()
    (other / "thesis.txt").write_text("mine")
    rc = main(["review-study", "export-web", str(exported["sessions"] / "study.json"), "-o", str(other),
               "--reviewers", "rosa", "--key", str(tmp_path / "k.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "not a web study folder" in err[0]
    assert (other / "thesis.txt").read_text() == "mine" and len(list(other.iterdir())) == 1


def _hidden(study) -> tuple:
    """(case-insensitive fragments, whole upper-case glosses) that must never show."""
    from core.model.characters import bundled_names
    frags = {"direct", "retarget", "standard", "copy", "before", "after", "condition"} | \
            {c.lower() for c in bundled_names()}
    return frags, set(study.words)


def _leaks(text: str, study) -> list:
    frags, words = _hidden(study)
    low = text.lower().replace("signretarget", "")      # the program's name, in comments and keys
    out = [f for f in frags if f in low]
    out += [w for w in words if re.search(rf"\b{re.escape(w)}\b", text)]
    return out


def test_nothing_in_the_folder_names_the_word_or_the_condition(exported):
    out, study = exported["out"], exported["study"]
    for p in out.rglob("*"):
        assert not _leaks(p.relative_to(out).as_posix(), study), p
        assert re.fullmatch(r"(index\.html|app\.js|style\.css|study\.js|v|v/t\d{3}\.mp4)", p.relative_to(out).as_posix())
    for name in ("index.html", "app.js", "style.css"):
        assert not _leaks((out / name).read_text("utf-8"), study), name
    data = _page_data(out)
    data.pop("vocabulary")   # every word of the library, for completion: the same on every trial
    assert not _leaks(json.dumps(data), study)
    assert set(data) == {"format", "version", "study", "title", "trials", "videos", "exported", "reviewers"}


def test_the_videos_are_drawn_alike_in_every_condition(exported):
    """Around the character (top and sides) every pixel is the viewport's background, no title or
    mark; the direct and the retargeted
    video of a word start from the same picture (same colours, camera and light)."""
    import imageio_ffmpeg

    from app.viewport import BACKGROUND
    out, key = exported["out"], exported["key"]
    bg = np.array(BACKGROUND) * 255
    first = {}
    for sid, tid in key["stimuli"].items():
        gen = imageio_ffmpeg.read_frames(str(out / "v" / f"{sid}.mp4"))
        meta = gen.__next__()
        frames = [np.frombuffer(f, np.uint8).reshape(meta["size"][1], meta["size"][0], 3) for f in gen]
        for f in frames:
            # the legs leave the picture at the bottom; the top and the sides are the background
            border = np.concatenate([f[:4].reshape(-1, 3), f[:, :4].reshape(-1, 3),
                                     f[:, -4:].reshape(-1, 3)]).astype(float)
            assert np.abs(border - bg).max() < 14, (sid, np.abs(border - bg).max())
            assert (np.abs(f.astype(float) - bg).sum(axis=2) > 40).mean() > 0.02   # a character is drawn
        word, _target, condition = tid.split("|")
        first.setdefault(word, {})[condition] = frames[0].astype(float)
    for word, by in first.items():
        assert np.abs(by["direct"] - by["retargeted"]).mean() < 3.0, word


# ---- answers files made here (the browser makes them in the browser test) ------------------------
def _answers_doc(study, key, reviewer, kinds, start=None, **fields):
    names = web.stimulus_names(study, key["secret"])
    order = [names[t.id] for t in study.order(reviewer)]
    t0 = start or datetime.now(timezone.utc) - timedelta(minutes=10)
    ans = [{"trial": sid, "answer": k, "typed": "", "comment": "", "replays": 0, "response_ms": 1500 + 10 * i,
            "at": (t0 + timedelta(seconds=5 * i)).isoformat(timespec="milliseconds").replace("+00:00", "Z")}
           for i, (sid, k) in enumerate(zip(order, kinds))]
    doc = {"format": web.ANSWERS_FORMAT, "version": 1, "study": study.id, "reviewer": reviewer, "order": order,
           "started": ans[0]["at"] if ans else "", "finished": ans[-1]["at"] if ans else "",
           "exported": key["exported"], "user_agent": "test", "answers": ans, **fields}
    doc["checksum"] = web.checksum(doc)
    return doc


def _write(path, doc) -> Path:
    Path(path).write_text(json.dumps(doc, indent=1), "utf-8")
    return Path(path)


def test_import_of_a_whole_answers_file_counts_beside_the_desktop(exported, tmp_path, capsys):
    study, key, sessions = exported["study"], exported["key"], exported["sessions"]
    out = tmp_path / "merged"
    out.mkdir()
    (out / "anna.review.jsonl").write_bytes((sessions / "anna.review.jsonl").read_bytes())
    doc = _answers_doc(study, key, "ben", ["recognised"] * 10)
    doc["answers"][3].update(typed="NOSE", comment="hand too low")
    doc["checksum"] = web.checksum(doc)
    f = _write(tmp_path / "ben.json", doc)
    assert main(["review-import-web", str(f), "--study", str(sessions / "study.json"), "-o", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    dst = out / web.session_name(study, "ben")
    assert line == f"{f}: 10 answers of ben -> {dst}"
    s = Session.open(dst)
    assert s.reviewer == "ben" and s.finished and s.order == study.order("ben") and not s.recovery.damaged
    got = [s.answers[t.id] for t in s.order]
    assert [a.source for a in got] == ["web"] * 10 and got[3].typed == "NOSE" and got[3].comment == "hand too low"
    assert [round(a.response_s, 3) for a in got] == [1.5 + 0.01 * i for i in range(10)]
    before = dst.read_bytes()
    assert main(["review-import-web", str(f), "--study", str(sessions / "study.json"), "-o", str(out)]) == 0
    assert "unchanged" in capsys.readouterr().out and dst.read_bytes() == before
    other = _write(tmp_path / "ben-again.json", _answers_doc(study, key, "ben", ["unsure"] * 10))
    assert main(["review-import-web", str(other), "--study", str(sessions / "study.json"), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists with other answers of ben" in err[0] and dst.read_bytes() == before
    from core.cli.cmd_review_report import build_result
    res = build_result(sorted(out.glob("*.review.jsonl")), recognizer=False, say=lambda m: None)
    assert res["answers"] == 20 and res["reviewers"] == ["anna", "ben"]
    src = {s["source"]: s for s in res["sources"]}
    assert set(src) == {"desktop", "web"} and src["web"]["answers"] == 10 and src["web"]["reviewers"] == ["ben"]
    lisa = src["web"]["targets"][0]
    missed = study.order("ben")[3].condition                    # NOSE typed: not recognised
    other = ({"direct", "retargeted"} - {missed}).pop()
    assert lisa[missed]["rate"] == pytest.approx(4 / 5) and lisa[other]["rate"] == 1.0 and lisa[other]["n"] == 5
    assert res["agreement"]["kappa"] is not None and res["agreement"]["subjects"] == 10
    assert {r["reviewer"]: r["sources"] for r in res["per_reviewer"]} == {"anna": ["desktop"], "ben": ["web"]}
    # the ELAN export names where each answer came from
    from core.review.elan import export_study
    from core.review.merge import merge_sessions
    from core.review.stimuli import prepare, study_library
    m = merge_sessions(sorted(out.glob("*.review.jsonl")))
    eaf = export_study(tmp_path / "s.eaf", m.study, m.answers, prepare(study_library(m.study), m.study), False)
    import pympi
    e = pympi.Elan.Eaf(str(eaf))
    assert "source@ben" in e.tiers and "source@anna" not in e.tiers and "answer@anna" in e.tiers
    assert {v for _s, _e, v, *_r in e.get_ref_annotation_data_for_tier("source@ben")} == {"web"}


def _bad_files(study, key, tmp_path) -> dict:
    """name -> (path, expected fragment of the one-line message)."""
    good = _answers_doc(study, key, "rosa", ["recognised", "unsure"] * 5)
    raw = json.dumps(good, indent=1)
    out = {}
    out["damaged"] = (tmp_path / "damaged.json", "not UTF-8")
    out["damaged"][0].write_bytes(raw[:200].encode() + b"\xff\xfe\x00garbage" + raw[200:].encode())
    out["truncated"] = (tmp_path / "truncated.json", "invalid JSON")
    out["truncated"][0].write_text(raw[: len(raw) // 2], "utf-8")
    out["empty"] = (tmp_path / "empty.json", "invalid JSON")
    out["empty"][0].write_text("", "utf-8")
    dup = json.loads(raw)
    dup["answers"][4] = dict(dup["answers"][3])
    dup["checksum"] = web.checksum(dup)
    out["duplicated"] = (_write(tmp_path / "duplicated.json", dup), "answered twice")
    foreign_study = Study(words=["EYE", "CHIN"], targets=["Jali"], conditions=["direct", "retargeted"], seed=3)
    foreign = _answers_doc(foreign_study, {**key, "secret": "ab" * 16}, "rosa", ["unsure"] * 4)
    out["foreign"] = (_write(tmp_path / "foreign.json", foreign), f"not of this study ({study.id})")
    edited = json.loads(raw)
    edited["answers"][2]["answer"] = "recognised" if edited["answers"][2]["answer"] != "recognised" else "unsure"
    out["hand-edited"] = (_write(tmp_path / "edited.json", edited), "checksum does not match")
    swapped = json.loads(raw)
    swapped["order"][0], swapped["order"][1] = swapped["order"][1], swapped["order"][0]
    swapped["checksum"] = web.checksum(swapped)
    out["reordered"] = (_write(tmp_path / "reordered.json", swapped), "trial order is not")
    who = json.loads(raw)
    who["reviewer"] = "mallory"
    who["checksum"] = web.checksum(who)
    out["unknown reviewer"] = (_write(tmp_path / "mallory.json", who), "not a reviewer of this web study")
    future = _answers_doc(study, key, "rosa", ["unsure"] * 3, start=datetime.now(timezone.utc) + timedelta(days=3))
    out["future"] = (_write(tmp_path / "future.json", future), "is not between the export")
    back = _answers_doc(study, key, "rosa", ["unsure"] * 3)
    back["answers"][2]["at"] = "2000-01-01T00:00:00.000Z"
    back["checksum"] = web.checksum(back)
    out["old time"] = (_write(tmp_path / "old.json", back), "is not between the export")
    naive = _answers_doc(study, key, "rosa", ["unsure"] * 2)
    naive["answers"][1]["at"] = naive["answers"][1]["at"].rstrip("Z")
    naive["checksum"] = web.checksum(naive)
    out["no time zone"] = (_write(tmp_path / "naive.json", naive), "no time zone")
    big = _answers_doc(study, key, "rosa", ["unsure"] * 2)
    big["answers"][0]["comment"] = "x" * 5000
    big["checksum"] = web.checksum(big)
    out["long comment"] = (_write(tmp_path / "long.json", big), "comment")
    extra = json.loads(raw)
    extra["answers"][0]["condition"] = "direct"
    out["extra field"] = (_write(tmp_path / "extra.json", extra), "condition")
    typ = json.loads(raw)
    typ["answers"][0]["replays"] = "2"
    out["wrong type"] = (_write(tmp_path / "type.json", typ), "replays")
    huge = tmp_path / "huge.json"
    huge.write_bytes(b" " * (web.MAX_ANSWERS_BYTES + 1))
    out["too large"] = (huge, "too large")
    return out


def test_bad_answers_files_are_one_line_each_and_nothing_is_merged(exported, tmp_path, capsys):
    study, key, sessions = exported["study"], exported["key"], exported["sessions"]
    good = _write(tmp_path / "good.json", _answers_doc(study, key, "ben", ["unsure"] * 10))
    before = _hashes(sessions)
    for name, (path, why) in _bad_files(study, key, tmp_path).items():
        for argv in ([str(path)], [str(good), str(path)]):     # alone, and after a good file
            rc = main(["review-import-web", *argv, "--study", str(sessions / "study.json")])
            cap = capsys.readouterr()
            err = cap.err.strip().splitlines()
            assert rc == 2, name
            assert len(err) == 1 and str(path) in err[0] and why in err[0], (name, err)
            assert _hashes(sessions) == before, name            # nothing merged, sessions untouched
    rc = main(["review-import-web", str(good), str(good), "--study", str(sessions / "study.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "also in" in err[0] and _hashes(sessions) == before
    rc = main(["review-import-web", str(good), "--study", str(sessions / "study.json"),
               "--key", str(tmp_path / "missing-key.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "missing-key.json" in err[0] and _hashes(sessions) == before


def test_the_page_checksum_is_the_import_checksum():
    """app.js's FNV-1a over the same fields (UTF-8 text included) -- the Python side; the browser
    test imports a file the page wrote, which fails unless both agree."""
    doc = {"study": "0123456789ab", "reviewer": "r01", "order": ["t001", "t002"],
           "answers": [{"trial": "t001", "answer": "unsure", "typed": "ÉCOLE", "comment": "手 ✋",
                        "replays": 2, "response_ms": 1234, "at": "2026-12-25T06:00:00.000Z"}]}
    assert re.fullmatch(r"fnv1a32:[0-9a-f]{8}", web.checksum(doc))
    assert web.checksum(doc) != web.checksum({**doc, "reviewer": "r02"})


# ---- the page in a real browser -----------------------------------------------------------------
def _browser():
    sync = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (the test extra)")
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    return sync.sync_playwright


JS_VIDEO_PLAYS = ("() => { const v = document.getElementById('video');"
                  " return v.getAttribute('src') && v.readyState >= 2 && (v.currentTime > 0 || v.ended); }")


def _trial_state(page) -> dict:
    return page.evaluate("""() => ({counter: document.getElementById('counter').textContent,
        src: document.getElementById('video').getAttribute('src'),
        text: document.body.innerText,
        message: document.getElementById('message').textContent,
        trialHidden: document.getElementById('trial').hidden,
        paused: !document.getElementById('cover').hidden})""")


def _answer_trial(page, plan, mode, trial_of):
    """One trial by keyboard or by taps: plan = (answer, typed?, comment?, replays)."""
    kind, typed, comment, replays = plan
    sid = Path(page.evaluate("document.getElementById('video').getAttribute('src')")).stem
    word = trial_of[sid].split("|")[0]
    for _ in range(replays):
        page.keyboard.press("Space") if mode == "keys" else page.tap("#replay")
    t = word.lower() if typed else ""
    if typed:
        if mode == "keys":
            page.keyboard.press("w")
            assert page.evaluate("document.activeElement.id") == "word"
            page.keyboard.type(t)
            page.keyboard.press("Enter")
        else:
            page.tap("#word")
            page.keyboard.type(t)
    if comment:
        if mode == "keys":
            page.keyboard.press("c")
            page.keyboard.type(comment)
            page.keyboard.press("Escape")
        else:
            page.tap("#comment")
            page.keyboard.type(comment)
    if mode == "keys":
        assert page.evaluate("document.activeElement === document.body")
        page.keyboard.press({"recognised": "r", "not-recognised": "n", "unsure": "u"}[kind])
    else:
        page.tap(f"button[data-answer={kind}]")
    return {"trial": trial_of[sid], "answer": kind, "typed": t, "comment": comment, "replays": replays}


PLAN = [("recognised", True, "", 0), ("not-recognised", False, "", 1), ("unsure", False, "too fast", 0),
        ("recognised", False, "", 2), ("recognised", True, "", 0),
        ("not-recognised", False, "", 0), ("recognised", True, "hand shape", 1), ("unsure", False, "", 0),
        ("recognised", False, "", 0), ("not-recognised", True, "", 3)]


def test_a_reviewer_answers_ten_trials_in_chromium_by_keys_and_taps_reloads_and_downloads(exported, tmp_path, capsys):
    sync_playwright = _browser()
    study, out, sessions = exported["study"], exported["out"], exported["sessions"]
    trial_of, data = exported["trials"], _page_data(out)
    requests, errors, done = [], [], []
    t0 = time.perf_counter()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        try:
            ctx = browser.new_context(viewport={"width": 390, "height": 844}, has_touch=True, is_mobile=True,
                                      device_scale_factor=2, accept_downloads=True)
            ctx.on("request", lambda r: requests.append(r.url))
            def open_page():
                pg = ctx.new_page()
                pg.on("pageerror", lambda e: errors.append(str(e)))
                pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
                pg.goto((out / "index.html").as_uri())
                return pg
            page = open_page()
            assert page.is_visible("#intro") and not page.is_visible("#trial")
            assert not _leaks(page.evaluate("document.body.innerText"), study)
            page.tap("#start")                                    # no consent, no id: refused
            assert "agree" in page.inner_text("#intro-error") and page.is_visible("#intro")
            page.tap("#consent")
            page.fill("#reviewer", "nobody")
            page.tap("#start")
            assert "not part of the study" in page.inner_text("#intro-error")
            page.fill("#reviewer", " Rosa ")                        # the id, case and spaces forgiven
            page.tap("#start")
            texts = {}
            for k, plan in enumerate(PLAN):
                if k == 5:      # mid-study: a replay on trial 6, then the page is reloaded
                    page.keyboard.press("Space")
                    page.reload()
                    page.wait_for_function(JS_VIDEO_PLAYS, timeout=20000)
                    assert "Welcome back" in page.inner_text("#message")
                if k == 7:      # the tab is closed and the page opened again
                    page.close()
                    page = open_page()
                page.wait_for_function(JS_VIDEO_PLAYS, timeout=20000)    # the H.264 video plays
                st = _trial_state(page)
                assert not st["trialHidden"] and st["counter"] == f"Trial {k + 1} of 10"
                assert st["src"] == f"v/{data['reviewers']['rosa'][k]}.mp4"
                assert not _leaks(st["text"], study), st["text"]
                condition = trial_of[Path(st["src"]).stem].split("|")[2]
                # the same page in every condition, but for the counter (and "welcome back" once)
                texts.setdefault(condition, set()).add(st["text"].replace(st["counter"], "").replace(st["message"], ""))
                if k == 2:      # pause: blank, answers blocked, continue
                    page.keyboard.press("p")
                    assert _trial_state(page)["paused"] and not page.is_visible("#video")
                    page.keyboard.press("r")
                    assert _trial_state(page)["counter"] == "Trial 3 of 10"
                    page.keyboard.press("p")
                    assert not _trial_state(page)["paused"]
                if k == 8:      # one video watched to its end
                    page.wait_for_function("document.getElementById('video').ended", timeout=20000)
                done.append(_answer_trial(page, plan, "keys" if k < 5 else "taps", trial_of))
            assert page.is_visible("#done") and "All 10 trials" in page.inner_text("#done")
            assert len({frozenset(v) for v in texts.values()}) == 1 and set(texts) == {"direct", "retargeted"}
            page.screenshot(path=str(tmp_path / "phone-done.png"))
            with page.expect_download() as dl:
                page.tap("#download")
            answers = tmp_path / dl.value.suggested_filename
            dl.value.save_as(answers)
            page.reload()        # finished: stays finished
            assert page.is_visible("#done")
            # a laptop-sized window, the second reviewer, keys only
            lap = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
            lap.on("request", lambda r: requests.append(r.url))
            pg = lap.new_page()
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.goto((out / "index.html").as_uri())
            pg.click("#consent")
            pg.fill("#reviewer", "ben")
            pg.press("#reviewer", "Enter")
            for k in range(10):
                pg.wait_for_function(JS_VIDEO_PLAYS, timeout=20000)
                assert pg.inner_text("#counter") == f"Trial {k + 1} of 10"
                pg.keyboard.press("r" if k % 3 else "n")
            with pg.expect_download() as dl2:
                pg.click("#download")
            answers2 = tmp_path / dl2.value.suggested_filename
            dl2.value.save_as(answers2)
        finally:
            browser.close()
    TIMINGS["browser"] = time.perf_counter() - t0
    print(f"browser part: {TIMINGS['browser']:.1f} s")
    assert not errors, errors
    assert requests and all(u.startswith("file://") for u in requests), [u for u in requests if not u.startswith("file://")]
    assert answers.name == f"answers-{study.id}-rosa.json"
    before = (sessions / "anna.review.jsonl").read_bytes()
    assert main(["review-import-web", str(answers), str(answers2), "--study", str(sessions / "study.json")]) == 0
    capsys.readouterr()
    assert (sessions / "anna.review.jsonl").read_bytes() == before
    _h, got, _e, rec = read_events(sessions / web.session_name(study, "rosa"))
    assert not rec.damaged and len(got) == 10
    assert [{"trial": a.trial.id, "answer": a.answer, "typed": a.typed, "comment": a.comment,
             "replays": a.replays} for a in got] == done
    assert [a.trial for a in got] == study.order("rosa")
    assert all(0 < a.response_s < 600 and a.source == "web" for a in got)
    ats = [datetime.fromisoformat(a.at) for a in got]
    assert ats == sorted(ats) and datetime.now(timezone.utc) - ats[0] < timedelta(minutes=30)
    # the report counts the page's answers beside the desktop's
    rc = main(["review-report", str(sessions / "anna.review.jsonl"), str(sessions / web.session_name(study, "rosa")),
               str(sessions / web.session_name(study, "ben")), "--no-recognizer", "--csv", str(tmp_path / "r.csv")])
    text = capsys.readouterr().out
    assert rc == 0 and "30 answers from 3 reviewers (anna, ben, rosa)" in text and "reviewer rosa (web)" in text
    import csv
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    web_rows = {(r["target"], r["condition"]): r for r in rows if r["scope"] == "source" and r["source"] == "web"}
    want = [d for d in done if d["trial"].endswith("|retargeted")]
    hit = sum(d["answer"] == "recognised" and (not d["typed"] or d["typed"].upper() == d["trial"].split("|")[0])
              for d in want)
    ben = [a for a in read_events(sessions / web.session_name(study, "ben"))[1] if a.trial.condition == "retargeted"]
    assert int(web_rows[("Lisa", "retargeted")]["n"]) == 10
    assert int(web_rows[("Lisa", "retargeted")]["recognised"]) == hit + sum(a.answer == "recognised" for a in ben)


# ---- Review > Export study for the web... -------------------------------------------------------
@pytest.mark.gui
def test_the_review_menu_exports_a_study_for_the_web(qtbot, tmp_path):
    pytest.importorskip("pyvista")
    from app.main_window import MainWindow
    from app.review.web_export import TEXT, export_web
    from core.io.atomic import write_json_atomic
    study = Study(words=["EYE", "CHIN"], targets=["Lisa"], conditions=["direct", "retargeted"], seed=2)
    write_json_atomic(tmp_path / "study.json", study.to_dict())
    w = MainWindow(load_bundled=False)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    texts = [a.text() for a in w.review.menu.actions()]
    assert texts.index(TEXT) == texts.index("Export s&tudy to ELAN...") + 1
    assert w.review.actions["review_export_web"].text() == TEXT
    got = []
    state = export_web(w.review, tmp_path / "study.json", "gina,hugo", tmp_path / "web", size=(128, 96), fps=4,
                       on_done=got.append)
    qtbot.waitUntil(lambda: bool(got), timeout=120000)
    r = got[0]
    assert r["trials"] == 4 and r["reviewers"] == ["gina", "hugo"] and not state["timer"].isActive()
    assert sorted(p.name for p in (tmp_path / "web" / "v").iterdir()) == ["t001.mp4", "t002.mp4", "t003.mp4", "t004.mp4"]
    assert (tmp_path / "study.web-key.json").is_file()
    assert set(_page_data(tmp_path / "web")["reviewers"]) == {"gina", "hugo"}
    # a bad reviewer list is one error, nothing written
    errors = []
    w.error = errors.append
    assert export_web(w.review, tmp_path / "study.json", "a b", tmp_path / "web2") is None
    assert len(errors) == 1 and not (tmp_path / "web2").exists()
    w.close()


def test_export_without_the_gui_extras_is_one_line(exported, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(web, "gui_available", lambda: False)
    rc = main(["review-study", "export-web", str(exported["sessions"] / "study.json"), "-o", str(tmp_path / "w"),
               "--reviewers", "rosa", "--key", str(tmp_path / "k.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "pip install 'signretarget[gui]'" in err[0]
    assert not (tmp_path / "w").exists() and not (tmp_path / "k.json").exists()
    for bad, why in (("0", "between 1 and 1000"), ("a b", "reviewer id"), ("ann,Ann", "given twice")):
        rc = main(["review-study", "export-web", str(exported["sessions"] / "study.json"), "-o",
                   str(tmp_path / "w"), "--reviewers", bad])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and why in err[0], (bad, err)


def test_a_cancelled_export_leaves_nothing(tmp_path):
    pytest.importorskip("pyvista")
    from app.review.web_render import render_steps
    study = Study(words=["EYE", "CHIN"], targets=["Lisa"], conditions=["direct", "retargeted"], seed=2)
    out = tmp_path / "web"
    gen = web.export_steps(study, out, ["a"], tmp_path / "k.json", size=(64, 64), fps=2, render=render_steps)
    while next(gen)[2] != "rendering the videos":
        pass
    next(gen)
    gen.close()
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["k.json"]
