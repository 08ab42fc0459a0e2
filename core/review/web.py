"""A blind study as a self-contained web folder for remote reviewers, and their answers back in.

Export (:func:`export_steps`, ``signretarget review-study export-web``) writes a
folder that opens from ``file://`` or any static host, with no server and no
network::

    index.html  app.js  style.css      the page (resources/review_web/, plain HTML/CSS/JS)
    study.js                           window.SIGNRETARGET_STUDY = {...}: per reviewer the
                                       blind order of the stimuli, the vocabulary
    v/t001.mp4 ...                     one H.264 video per trial, drawn like the desktop
                                       trial window (app.review.web_render)

The stimulus names are neutral: the trials ranked by an HMAC of their id
under a secret, numbered ``t001``...  Nothing in the folder tells which video
is which word or condition; the mapping and the secret are in the **key
file** (``<study>.web-key.json`` beside the study file, or ``--key``), which
stays with whoever runs the study and is needed to import the answers.

The page's answers file (``signretarget-web-answers``) is checked strictly by
:func:`read_answers` (its study, reviewer and trial order must match the key,
each trial answered once and in order, timestamps plausible, sizes limited,
its checksum intact) and :func:`import_answers` writes each as a session
file of the study (``source: "web"`` on the header and every answer), so
``review-report``, the results dialog and the ELAN export count remote and
desktop answers alike.  Formats: ``docs/review.md``.

Rendering needs the GUI stack, which core never imports: the renderer is a
parameter (the GUI passes :func:`app.review.web_render.render_steps`); the
command line uses :func:`subprocess_renderer`, which runs
``python -m app.review.web_render`` in a child process.
"""

from __future__ import annotations

import hashlib
import hmac
import importlib.util
import json
import os
import re
import secrets
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

from .. import io
from ..errors import FormatError, SignRetargetError
from ..io.atomic import make_temp_folder, replace_folder, write_bytes_atomic, write_json_atomic
from ..io.progress import run_to_end
from ..io.resources import resources_dir
from ..version import software
from .session import ANSWERS, EXTENSION, FORMAT as SESSION_FORMAT, VERSION as SESSION_VERSION, Answer, Session
from .study import SCHEMA as STUDY_SCHEMA, Study, check_targets

PAGE_FORMAT = "signretarget-web-study"
ANSWERS_FORMAT = "signretarget-web-answers"
KEY_FORMAT = "signretarget-web-key"
VERSION = 1
SIZE = (640, 480)          # pixels, 4:3 like the trial pane; multiples of 16 (H.264 macro blocks); any phone plays it
VIDEOS = "v"
PAGE_FILES = ("index.html", "app.js", "style.css")
TITLE = "Sign recognition study"
SOURCE = "web"
MAX_ANSWERS_BYTES = 4 * 1024 * 1024
MAX_TYPED, MAX_COMMENT, MAX_REPLAYS = 100, 2000, 1000
MAX_RESPONSE_MS = 24 * 3600 * 1000
CLOCK_SKEW = timedelta(days=1)      # a phone's clock may be off by this much
BACKWARDS = timedelta(seconds=60)   # answers of one file may go back in time this much (clock adjusted)
REVIEWER = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,39}$")
GUI_MISSING = ("export-web renders the videos with the GUI extras (PySide6, pyvista, imageio-ffmpeg), "
               "which are not installed: pip install 'signretarget[gui]'")
_SID = {"type": "string", "pattern": "^t[0-9]{2,6}$"}
_TIME = {"type": "string", "minLength": 1, "maxLength": 40}
KEY_SCHEMA = {
    "type": "object", "required": ["format", "version", "study", "secret", "reviewers", "exported"],
    "properties": {"format": {"const": KEY_FORMAT}, "version": {"type": "integer", "minimum": 1, "maximum": VERSION},
                   "study": STUDY_SCHEMA, "secret": {"type": "string", "pattern": "^[0-9a-f]{32,128}$"},
                   "reviewers": {"type": "array", "items": {"type": "string", "pattern": REVIEWER.pattern}},
                   "exported": _TIME}}
ANSWERS_SCHEMA = {
    "type": "object", "additionalProperties": False,
    "required": ["format", "version", "study", "reviewer", "order", "answers", "checksum"],
    "properties": {
        "format": {"const": ANSWERS_FORMAT}, "version": {"const": VERSION},
        "study": {"type": "string", "pattern": "^[0-9a-f]{12}$"},
        "reviewer": {"type": "string", "minLength": 1, "maxLength": 40},
        "order": {"type": "array", "maxItems": 100000, "items": _SID},
        "started": _TIME, "finished": _TIME, "exported": _TIME, "consent": _TIME,
        "user_agent": {"type": "string", "maxLength": 1000},
        "answers": {"type": "array", "maxItems": 100000, "items": {
            "type": "object", "additionalProperties": False,
            "required": ["trial", "answer", "typed", "comment", "replays", "response_ms", "at"],
            "properties": {"trial": _SID, "answer": {"enum": list(ANSWERS)},
                           "typed": {"type": "string", "maxLength": MAX_TYPED},
                           "comment": {"type": "string", "maxLength": MAX_COMMENT},
                           "replays": {"type": "integer", "minimum": 0, "maximum": MAX_REPLAYS},
                           "response_ms": {"type": "integer", "minimum": 0, "maximum": MAX_RESPONSE_MS},
                           "at": _TIME}}},
        "checksum": {"type": "string", "pattern": "^fnv1a32:[0-9a-f]{8}$"}}}


# ---- study, key, stimulus names ---------------------------------------------------------------
def load_study(path) -> Study:
    """The study of a study file (``--save-spec``) or of a session file (its header)."""
    p = Path(path)
    return Session.open(p).study if p.name.endswith(EXTENSION) else Study.load(p)


def key_path(study_path) -> Path:
    """The default key file of a study file: ``<name>.web-key.json`` beside it."""
    p = Path(study_path)
    name = p.name
    for suffix in (EXTENSION, ".json"):
        if name.endswith(suffix) and len(name) > len(suffix):
            name = name[: -len(suffix)]
            break
    return p.with_name(name + ".web-key.json")


def parse_reviewers(text: str) -> list:
    """``"anna,ben"`` -> the ids; ``"12"`` -> ``r01`` ... ``r12``.  Ids are letters, digits, ``._-``."""
    text = str(text).strip()
    if text.isdigit():
        n = int(text)
        if not 1 <= n <= 1000:
            raise SignRetargetError("give between 1 and 1000 reviewers")
        return [f"r{k:0{max(2, len(str(n)))}d}" for k in range(1, n + 1)]
    out = [r.strip() for r in text.split(",") if r.strip()]
    if not out:
        raise SignRetargetError("give the reviewer ids (A,B,...) or their number")
    bad = [r for r in out if not REVIEWER.match(r)]
    if bad:
        raise SignRetargetError(f"reviewer id {bad[0]!r}: use up to 40 letters, digits, '.', '_' or '-'")
    low = [r.lower() for r in out]
    dup = sorted({r for r in low if low.count(r) > 1})
    if dup:
        raise SignRetargetError(f"reviewer id {dup[0]!r} is given twice")
    return out


def stimulus_names(study: Study, secret: str) -> dict:
    """``{trial id: "t001"}``: the trials ranked by HMAC-SHA256(secret, trial id), numbered."""
    def rank(t):
        return hmac.new(secret.encode("ascii"), t.id.encode("utf-8"), hashlib.sha256).hexdigest()
    trials = sorted(study.trials(), key=rank)
    width = max(3, len(str(len(trials))))
    return {t.id: f"t{k + 1:0{width}d}" for k, t in enumerate(trials)}


def load_key(path, study: Study | None = None) -> dict:
    """A key file, checked (and, given ``study``, that it is that study's)."""
    key = io.load_json(path, "web study key file", schema=KEY_SCHEMA)
    s = Study.from_dict(key["study"])
    if study is not None and s.id != study.id:
        raise FormatError(f"web study key file of study {s.id}, not of study {study.id}", path)
    key["_study"] = s
    return key


def make_key(path, study: Study, reviewers) -> dict:
    """Load the key file of ``study`` at ``path`` (its secret is kept, the reviewers added), or a new
    one; written atomically."""
    path = Path(path)
    if path.exists():
        key = load_key(path, study)
        key.pop("_study")
        have = {r.lower() for r in key["reviewers"]}
        key["reviewers"] += [r for r in reviewers if r.lower() not in have]
    else:
        key = {"format": KEY_FORMAT, "version": VERSION, "study": study.to_dict(),
               "secret": secrets.token_hex(16), "reviewers": list(reviewers),
               "exported": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    names = stimulus_names(study, key["secret"])
    key["stimuli"] = {sid: tid for tid, sid in sorted(names.items(), key=lambda kv: kv[1])}
    key["note"] = ("Keep this file away from the reviewers: it says which video shows which trial. "
                   "review-import-web needs it.")
    write_json_atomic(path, key)
    return key


def page_data(study: Study, key: dict, reviewers, vocabulary) -> dict:
    """What ``study.js`` holds: per reviewer the stimulus names in that reviewer's blind order."""
    names = stimulus_names(study, key["secret"])
    return {"format": PAGE_FORMAT, "version": VERSION, "study": study.id, "title": TITLE,
            "trials": len(names), "videos": f"{VIDEOS}/", "exported": key["exported"],
            "reviewers": {r: [names[t.id] for t in study.order(r)] for r in reviewers},
            "vocabulary": sorted({str(v) for v in vocabulary})}


def page_dir() -> Path:
    return resources_dir() / "review_web"


# ---- export -------------------------------------------------------------------------------
def gui_available() -> bool:
    """Whether the renderer's packages are installed (looked up, not imported)."""
    return all(importlib.util.find_spec(m) is not None for m in ("app", "pyvista", "PySide6", "imageio_ffmpeg"))


def _check_folder(out: Path) -> None:
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / "study.js").is_file())):
        raise SignRetargetError(f"{out} exists and is not a web study folder; choose a new folder")


def export_steps(study: Study, out, reviewers, key_file, library=None, size=SIZE, fps=None, render=None,
                 clips=None):
    """Export ``study`` for ``reviewers`` to the folder ``out``; yields ``(done, total, message)``.

    ``render(jobs, folder, size, fps)`` draws the videos (a generator of
    ``(frames done, frames total)``; default :func:`subprocess_renderer`).
    ``fps`` below the clips' frame rate drops frames (smaller files, same speed); ``clips``:
    :func:`core.review.stimuli.prepare`'s result, when already made (else made here).
    The folder appears complete or not at all (built beside it, then swapped in);
    the key file is written first.  Returns a summary dict.
    """
    from .stimuli import prepare_steps, study_library
    t0 = time.perf_counter()
    out = Path(out)
    render = render or subprocess_renderer
    w, h = (int(size[0]), int(size[1]))
    if w < 64 or h < 64 or w > 1920 or h > 1920 or w % 16 or h % 16:
        raise SignRetargetError(f"video size {w}x{h}: use multiples of 16 between 64 and 1920")
    if fps is not None and not 1 <= float(fps) <= 120:
        raise SignRetargetError(f"frame rate {fps}: use 1 to 120")
    _check_folder(out)
    lib = study_library(study, library)
    key = make_key(key_file, study, reviewers)
    names = stimulus_names(study, key["secret"])
    if clips is None:
        clips = yield from prepare_steps(lib, study)
    tmp = make_temp_folder(out)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)   # mkdtemp's folder is private; the page is for a web host
        jobs = sorted(({"name": names[t.id] + ".mp4", "character": clips[t.id].character,
                        "dof": clips[t.id].dof, "fps": float(clips[t.id].fps)} for t in study.trials()),
                      key=lambda j: j["name"])
        frames = render(jobs, tmp / VIDEOS, (w, h), fps)
        try:
            for done, total in frames:
                yield done, total, "rendering the videos"
        finally:   # cancelled: the renderer stops (its encoder, its child process) before the folder goes
            getattr(frames, "close", lambda: None)()
        for name in PAGE_FILES:
            shutil.copyfile(page_dir() / name, tmp / name)
        data = page_data(study, key, key["reviewers"], lib.glosses())
        (tmp / "study.js").write_text("window.SIGNRETARGET_STUDY = " + json.dumps(data, indent=1, ensure_ascii=True)
                                      + ";\n", encoding="ascii")
        _check_folder(out)
        replace_folder(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"folder": str(out), "trials": len(names), "reviewers": list(key["reviewers"]),
            "key": str(key_file), "size": [w, h], "seconds": time.perf_counter() - t0,
            "bytes": sum(p.stat().st_size for p in out.rglob("*") if p.is_file())}


def export(study, out, reviewers, key_file, **kw) -> dict:
    """:func:`export_steps` run to the end."""
    return run_to_end(export_steps(study, out, reviewers, key_file, **kw))


def subprocess_renderer(jobs, folder, size, fps):
    """Render in a child process, ``python -m app.review.web_render JOB.npz`` (the GUI stack stays
    out of core); yields its progress."""
    import numpy as np
    if not gui_available():
        raise SignRetargetError(GUI_MISSING)
    if getattr(sys, "frozen", False):   # no `python -m` in the frozen app: its menu renders in-process
        raise SignRetargetError("export-web renders in a Python process; in the SignRetarget application "
                                "use Review > Export study for the web...")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    job = folder.parent / ".render-job.npz"
    meta = {"folder": str(folder), "size": list(size), "fps": fps,
            "jobs": [{"name": j["name"], "character": j["character"], "fps": j["fps"], "key": f"dof_{k}"}
                     for k, j in enumerate(jobs)]}
    np.savez(job, meta=np.array(json.dumps(meta)),
             **{f"dof_{k}": np.asarray(j["dof"], np.float64) for k, j in enumerate(jobs)})
    with tempfile.TemporaryFile("w+", encoding="utf-8", errors="replace") as err:
        proc = subprocess.Popen([sys.executable, "-m", "app.review.web_render", str(job)],
                                stdout=subprocess.PIPE, stderr=err, text=True)
        try:
            for line in proc.stdout:
                parts = line.split()
                if len(parts) == 3 and parts[0] == "progress":
                    yield int(parts[1]), int(parts[2])
            rc = proc.wait()
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            proc.stdout.close()
            job.unlink(missing_ok=True)
        if rc:
            err.seek(0)
            text = err.read()
            if "No module named" in text or "cannot open display" in text.lower():
                last = [ln for ln in text.splitlines() if ln.strip()][-1:]
                raise SignRetargetError(GUI_MISSING + (f" ({last[0].strip()})" if last else ""))
            lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
            raise SignRetargetError("rendering the videos failed: " + (lines[-1] if lines else f"exit status {rc}"))


# ---- answers back in ------------------------------------------------------------------------
def checksum(doc: dict) -> str:
    """FNV-1a (32 bit) of the answers file's content, as ``app.js`` computes it: the study, the
    reviewer, the order and every answer's fields, joined with ASCII separators, UTF-8."""
    recs = [doc["study"], doc["reviewer"], ",".join(doc["order"])]
    for a in doc["answers"]:
        recs.append("\x1f".join([a["trial"], a["answer"], a["typed"], a["comment"], str(a["replays"]),
                                 str(a["response_ms"]), a["at"]]))
    h = 0x811C9DC5
    for b in "\x1e".join(recs).encode("utf-8"):
        h = ((h ^ b) * 0x01000193) & 0xFFFFFFFF
    return f"fnv1a32:{h:08x}"


def _when(text: str, path, what: str) -> datetime:
    try:   # the page writes "...Z", which fromisoformat reads only from Python 3.11
        t = datetime.fromisoformat(text[:-1] + "+00:00" if text.endswith(("Z", "z")) else text)
    except ValueError:
        raise FormatError(f"{what}: {text!r} is not an ISO 8601 time", path) from None
    if t.tzinfo is None:
        raise FormatError(f"{what}: {text!r} has no time zone", path)
    return t.astimezone(timezone.utc)


def read_answers(path, study: Study, key: dict, now: datetime | None = None) -> tuple:
    """``(reviewer, [Answer], doc)`` of one answers file, or FormatError (one line naming it)."""
    now = now or datetime.now(timezone.utc)
    data = io.read_bytes(path, "web answers file", max_bytes=MAX_ANSWERS_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise FormatError("web answers file: not UTF-8 text", path) from None
    doc = io.check(io.parse_json(text, path=path, what="web answers file"), ANSWERS_SCHEMA, path,
                   what="web answers file")
    if doc["study"] != study.id:
        raise FormatError(f"answers of study {doc['study']}, not of this study ({study.id})", path)
    if checksum(doc) != doc["checksum"]:
        raise FormatError("the checksum does not match the answers: the file was edited or damaged", path)
    by_low = {r.lower(): r for r in key["reviewers"]}
    reviewer = by_low.get(doc["reviewer"].lower())
    if reviewer is None:
        raise FormatError(f"reviewer {doc['reviewer']!r} is not a reviewer of this web study", path)
    names = stimulus_names(study, key["secret"])
    order = study.order(reviewer)
    if doc["order"] != [names[t.id] for t in order]:
        raise FormatError(f"the trial order is not this study's order for reviewer {reviewer}", path)
    answers = doc["answers"]
    if len(answers) > len(order):
        raise FormatError(f"{len(answers)} answers for {len(order)} trials", path)
    seen = set()
    exported = _when(key["exported"], path, "export time")
    prev = None
    out = []
    sid = _session_id(study, reviewer, doc["checksum"])
    for k, (a, t) in enumerate(zip(answers, order)):
        where = f"answer {k + 1}"
        if a["trial"] in seen:
            raise FormatError(f"{where}: trial {a['trial']} is answered twice", path)
        seen.add(a["trial"])
        if a["trial"] != names[t.id]:
            raise FormatError(f"{where} is for trial {a['trial']}, the order says {names[t.id]}", path)
        at = _when(a["at"], path, where)
        if at < exported - CLOCK_SKEW or at > now + CLOCK_SKEW:
            raise FormatError(f"{where}: time {a['at']} is not between the export ({key['exported']}) and now",
                              path)
        if prev is not None and at < prev - BACKWARDS:
            raise FormatError(f"{where}: time {a['at']} is earlier than the answer before it", path)
        prev = at
        if any(ord(c) < 32 for c in a["typed"] + a["comment"]):
            raise FormatError(f"{where}: control characters in the typed word or comment", path)
        out.append(Answer(trial=t, answer=a["answer"], reviewer=reviewer, typed=a["typed"].strip(),
                          comment=a["comment"].strip(), replays=a["replays"], response_s=a["response_ms"] / 1000.0,
                          at=at.isoformat(timespec="milliseconds"), session=sid, study=study.id, source=SOURCE))
    return reviewer, out, doc


def _session_id(study: Study, reviewer: str, check: str) -> str:
    """The imported session's id: the same for the same answers (importing twice changes nothing)."""
    return hashlib.sha1(f"{study.id}:{reviewer}:{check}".encode()).hexdigest()[:32]


def session_name(study: Study, reviewer: str) -> str:
    return f"web-{reviewer}-{study.id}{EXTENSION}"


def session_bytes(study: Study, reviewer: str, answers, doc: dict, source_name: str) -> bytes:
    """A session file of ``study`` holding the imported ``answers`` (same bytes for the same answers)."""
    sid = _session_id(study, reviewer, doc["checksum"])
    header = {"kind": "session", "format": SESSION_FORMAT, "version": SESSION_VERSION, "session": sid,
              "reviewer": reviewer, "study": study.to_dict(), "order": [t.id for t in study.order(reviewer)],
              "created": (answers[-1].at if answers else doc.get("finished", "")), "software": software(),
              "source": SOURCE, "answers_file": source_name, "checksum": doc["checksum"]}
    lines = [header] + [a.to_dict() for a in answers]
    return "".join(json.dumps(x, ensure_ascii=False, allow_nan=False) + "\n" for x in lines).encode("utf-8")


def import_answers(paths, study: Study, key: dict, out_dir) -> list:
    """Check every answers file, then write one session file per file into ``out_dir``.

    Nothing is written unless every file passes.  Returns ``[(answers path, session path,
    reviewer, n answers, "written" | "unchanged")]``.
    """
    out_dir = Path(out_dir)
    plans, by_reviewer = [], {}
    for p in paths:
        reviewer, answers, doc = read_answers(p, study, key)
        if reviewer in by_reviewer:
            raise FormatError(f"answers of reviewer {reviewer} are also in {by_reviewer[reviewer]}; "
                              "give one file per reviewer", p)
        by_reviewer[reviewer] = str(p)
        target = out_dir / session_name(study, reviewer)
        # the session file names the study's targets: contained beside it, or the app
        # could not read it back (the header check of core.review.session)
        check_targets(study.targets, target, "study")
        data = session_bytes(study, reviewer, answers, doc, Path(p).name)
        state = "written"
        if target.exists():
            old = target.read_bytes()
            if old.split(b"\n", 1)[1:] == data.split(b"\n", 1)[1:]:   # the same answers (the header
                # names the software, which may have been updated since)
                state = "unchanged"
            else:
                raise FormatError(f"{target} exists with other answers of {reviewer}; move it away to "
                                  "import these", p)
        plans.append((str(p), target, reviewer, len(answers), state, data))
    for _p, target, _r, _n, state, data in plans:
        if state == "written":
            write_bytes_atomic(target, data)
    return [(p, str(t), r, n, s) for p, t, r, n, s, _d in plans]
