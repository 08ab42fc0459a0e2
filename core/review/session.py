"""The session file of one reviewer: append-only JSON lines, one fsynced line per answer.

Format ``signretarget-review-session`` version 1 (``*.review.jsonl``,
``docs/review.md``).  Line 1 is the header (the study, the reviewer and the
blind order); every further line is one event:

* ``{"kind": "answer", "trial": {...}, "answer": "recognised", "typed": "EYE",
  "comment": "", "replays": 1, "response_s": 3.2, "at": "...", "reviewer": "anna",
  "session": "...", "study": "..."}`` -- answers carry their trial, reviewer and
  study, so each line stands on its own;
* ``{"kind": "pause", "at": ...}`` and ``{"kind": "resume", "at": ...}``.

Each line is written with one ``write`` of the whole line, flushed and
fsynced before :meth:`Session.answer` returns, so a crash loses at most the
answer being written.  Reading never fails on damage: every complete line that
parses is kept, the rest is reported in :class:`Recovery` (line, bytes, why).
"""

from __future__ import annotations

import json
import os
import uuid
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from .. import io
from ..model.clip import now_iso
from ..errors import FormatError, SignRetargetError
from ..version import software
from .study import CONDITIONS, SCHEMA as STUDY_SCHEMA, Study, Trial

FORMAT = "signretarget-review-session"
VERSION = 1
EXTENSION = ".review.jsonl"
ANSWERS = ("recognised", "not-recognised", "unsure")
_TEXT = {"type": "string"}
HEADER_SCHEMA = {
    "type": "object", "required": ["kind", "format", "version", "session", "reviewer", "study", "order"],
    "properties": {"format": {"const": FORMAT}, "version": {"type": "integer", "minimum": 1, "maximum": VERSION},
                   "session": _TEXT, "reviewer": {"type": "string", "minLength": 1}, "study": STUDY_SCHEMA,
                   "order": {"type": "array", "items": _TEXT}}}
ANSWER_SCHEMA = {
    "type": "object", "required": ["kind", "trial", "answer", "reviewer"],
    "properties": {
        "trial": {"type": "object", "required": ["word", "target", "condition"],
                  "properties": {"word": _TEXT, "target": _TEXT, "condition": {"enum": list(CONDITIONS)}}},
        "answer": {"enum": list(ANSWERS)}, "reviewer": {"type": "string", "minLength": 1},
        "typed": _TEXT, "comment": _TEXT, "replays": {"type": "integer", "minimum": 0},
        "response_s": {"type": "number", "minimum": 0}, "at": _TEXT, "session": _TEXT, "study": _TEXT,
        "source": _TEXT}}
#: where an answer was given: the desktop trial window, or the exported web page (core.review.web)
SOURCES = ("desktop", "web")


def stamp() -> str:
    """Now, UTC, ISO 8601 with milliseconds (answers of one second stay ordered)."""
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


@dataclass(frozen=True)
class Answer:
    """One reviewer's answer to one trial.

    ``replays`` counts plays after the first; ``response_s`` is the time from
    the start of the trial to the answer, seconds, paused time excluded;
    ``typed`` the word the reviewer typed (empty: none); ``source`` where it
    was given (:data:`SOURCES`; written to the file only when not ``desktop``).
    """

    trial: Trial
    answer: str
    reviewer: str
    typed: str = ""
    comment: str = ""
    replays: int = 0
    response_s: float = 0.0
    at: str = ""
    session: str = ""
    study: str = ""
    source: str = "desktop"

    def __post_init__(self):
        if self.answer not in ANSWERS:
            raise ValueError(f"answer must be one of {', '.join(ANSWERS)}, got {self.answer!r}")

    def to_dict(self) -> dict:
        d = {"kind": "answer", "trial": self.trial.to_dict(), "answer": self.answer,
             "typed": self.typed, "comment": self.comment, "replays": int(self.replays),
             "response_s": round(float(self.response_s), 3), "at": self.at,
             "reviewer": self.reviewer, "session": self.session, "study": self.study}
        if self.source != "desktop":
            d["source"] = self.source
        return d

    @classmethod
    def from_dict(cls, d) -> "Answer":
        return cls(trial=Trial.from_dict(d["trial"]), answer=str(d["answer"]),
                   reviewer=str(d["reviewer"]), typed=str(d.get("typed", "")),
                   comment=str(d.get("comment", "")), replays=int(d.get("replays", 0)),
                   response_s=float(d.get("response_s", 0.0)), at=str(d.get("at", "")),
                   session=str(d.get("session", "")), study=str(d.get("study", "")),
                   source=str(d.get("source", "desktop")))


@dataclass
class Recovery:
    """What reading a session file kept and lost.

    ``lost`` lists ``(line, n_bytes, reason)`` for every line that could not
    be used; ``duplicates`` the answers to a trial already answered in the
    file (kept out of the results, first answer wins).
    """

    path: str
    lines: int = 0
    lost: list = field(default_factory=list)
    duplicates: list = field(default_factory=list)
    header_lost: bool = False

    @property
    def damaged(self) -> bool:
        return bool(self.lost)

    def summary(self) -> str:
        """One line per problem; empty when the file was whole."""
        out = [f"{self.path}:{ln}: {why}; {n} bytes not used" for ln, n, why in self.lost]
        if self.header_lost:
            out.append(f"{self.path}: the header is lost: the blind order is unknown, "
                       "the answers are kept")
        out += [f"{self.path}: trial {a.trial.id} answered again ({a.at}); the first answer counts"
                for a in self.duplicates]
        return "\n".join(out)


def _parse_lines(data: bytes, rec: Recovery) -> list:
    """``(line, bytes, object)`` of the complete, well-formed JSON-object lines of ``data``."""
    parts = data.split(b"\n")
    tail = parts.pop()  # after the last newline: empty, or a line cut short
    out = []
    for ln, raw in enumerate(parts, 1):
        if not raw.strip():
            continue
        try:
            obj = io.parse_json(raw.decode("utf-8"), what="session line")
        except UnicodeDecodeError:
            rec.lost.append((ln, len(raw) + 1, "not UTF-8 text"))
        except FormatError as e:
            rec.lost.append((ln, len(raw) + 1, f"not a JSON line ({e.message})"))
        else:
            if isinstance(obj, dict):
                out.append((ln, len(raw) + 1, obj))
            else:
                rec.lost.append((ln, len(raw) + 1, "not a JSON object"))
    if tail.strip(b"\x00 \t\r"):
        rec.lost.append((len(parts) + 1, len(tail), "incomplete last line (file cut short)"))
    rec.lines = len(parts) + (1 if tail else 0)
    return out


def read_events(path) -> tuple:
    """``(header or None, [Answer], other events, Recovery)`` of a session file.

    Never raises on damaged content (only when the file cannot be read at all:
    missing, not a regular file, too large).  Lines are decoded strictly and
    checked against :data:`HEADER_SCHEMA` / :data:`ANSWER_SCHEMA` through
    :mod:`core.io`.
    """
    path = Path(path)
    data = io.read_bytes(path, "session file")
    rec = Recovery(str(path))
    header, answers, events, seen = None, [], [], {}
    for ln, size, obj in _parse_lines(data, rec):
        kind = obj.get("kind")
        if kind == "session" and header is None:
            try:
                io.check(obj, HEADER_SCHEMA, what="header")
                Study.from_dict(obj["study"])
                header = obj
            except (FormatError, SignRetargetError) as e:
                rec.lost.append((ln, size, f"unreadable session header ({e})"))
            continue
        if kind == "answer":
            try:
                a = Answer.from_dict(io.check(obj, ANSWER_SCHEMA, what="answer line"))
            except (FormatError, ValueError) as e:
                rec.lost.append((ln, size, f"unreadable answer ({e})"))
                continue
            if a.trial.id in seen:
                rec.duplicates.append(a)
            else:
                seen[a.trial.id] = a
                answers.append(a)
        elif kind in ("pause", "resume"):
            events.append(obj)
        else:
            rec.lost.append((ln, size, f"unknown line kind {kind!r}"))
    rec.lost.sort()
    if header is None and data.strip():
        rec.header_lost = True
    return header, answers, events, rec


def _append(path: Path, obj: dict) -> None:
    """Append one JSON line with a single write, then flush and fsync."""
    line = (json.dumps(obj, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8")
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        if os.fstat(fd).st_size and not _ends_with_newline(path):
            line = b"\n" + line   # a cut-short last line stays on its own line, reported on read
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


def _ends_with_newline(path: Path) -> bool:
    with open(path, "rb") as f:
        f.seek(-1, os.SEEK_END)
        return f.read(1) == b"\n"


class Session:
    """One reviewer's pass through a study, backed by its session file.

    Make a new one with :meth:`create`, continue one with :meth:`open`.
    ``order`` is the blind order; :meth:`next_trial` the first trial not yet
    answered (resume continues there).
    """

    def __init__(self, path, header: dict, answers: list, recovery: Recovery):
        self.path = Path(path)
        self.header = header
        self.study = Study.from_dict(header["study"])
        self.reviewer = str(header["reviewer"])
        self.id = str(header["session"])
        ids = {t.id: t for t in self.study.trials()}
        self.order = [ids[i] for i in header["order"] if i in ids]
        self.answers = {a.trial.id: a for a in answers}
        self.recovery = recovery

    @classmethod
    def create(cls, path, study: Study, reviewer: str) -> "Session":
        """Start a session of ``reviewer`` on ``study`` in the new file ``path``."""
        path = Path(path)
        reviewer = reviewer.strip()
        if not reviewer:
            raise SignRetargetError("a session needs a reviewer id")
        if path.exists() and path.stat().st_size:
            raise SignRetargetError(f"{path} exists; open it to resume, or choose another file")
        header = {"kind": "session", "format": FORMAT, "version": VERSION, "session": uuid.uuid4().hex,
                  "reviewer": reviewer, "study": study.to_dict(),
                  "order": [t.id for t in study.order(reviewer)], "created": now_iso(),
                  "software": software()}
        path.parent.mkdir(parents=True, exist_ok=True)
        _append(path, header)
        return cls(path, header, [], Recovery(str(path)))

    @classmethod
    def open(cls, path) -> "Session":
        """Continue the session in ``path``; damage is in :attr:`recovery`, never fatal
        unless the header (study and order) is lost."""
        header, answers, _events, rec = read_events(path)
        if header is None:
            raise FormatError("not a review session file (no readable header line)"
                              + (f"; {len(answers)} answers are readable by review-report" if answers else ""),
                              path)
        if int(header.get("version", 0)) > VERSION:
            raise FormatError(f"unsupported session version {header.get('version')!r}", path)
        return cls(path, header, answers, rec)

    @property
    def done(self) -> int:
        return sum(t.id in self.answers for t in self.order)

    @property
    def total(self) -> int:
        return len(self.order)

    @property
    def finished(self) -> bool:
        return self.next_trial() is None

    def next_trial(self) -> Trial | None:
        """The first trial of the blind order without an answer, or None when all are answered."""
        for t in self.order:
            if t.id not in self.answers:
                return t
        return None

    def answer(self, trial: Trial, answer: str, typed: str = "", comment: str = "",
               replays: int = 0, response_s: float = 0.0) -> Answer:
        """Record an answer: appended, flushed and fsynced before this returns."""
        if trial.id in self.answers:
            raise SignRetargetError(f"trial {trial.id} is already answered in this session")
        a = Answer(trial=trial, answer=answer, reviewer=self.reviewer, typed=typed.strip(),
                   comment=comment.strip(), replays=int(replays), response_s=float(response_s),
                   at=stamp(), session=self.id, study=self.study.id)
        _append(self.path, a.to_dict())
        self.answers[trial.id] = a
        return a

    def mark(self, kind: str) -> None:
        """Append a ``pause`` or ``resume`` event."""
        if kind not in ("pause", "resume"):
            raise ValueError(kind)
        _append(self.path, {"kind": kind, "at": stamp(), "session": self.id})
