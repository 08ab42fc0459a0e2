"""Merge the session files of several reviewers (and machines) into one study's answers."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import FormatError, SignRetargetError
from .session import read_events
from .study import Study


@dataclass
class Merged:
    """The answers of one study from several session files.

    ``answers`` holds one answer per (reviewer, trial): the earliest.  A trial a
    reviewer answered again in another session file is listed in ``duplicates``
    as ``(kept, dropped)`` and not counted (one answered again within a file is in
    that file's recovery).
    ``recoveries`` are the per-file :class:`~core.review.session.Recovery`.
    """

    study: Study
    answers: list = field(default_factory=list)
    duplicates: list = field(default_factory=list)
    recoveries: list = field(default_factory=list)
    files: list = field(default_factory=list)

    @property
    def reviewers(self) -> list:
        return sorted({a.reviewer for a in self.answers})

    def problems(self) -> list:
        """Human-readable lines: damage, lost headers, answers given twice."""
        out = [line for r in self.recoveries for line in r.summary().splitlines()]
        out += [f"{d.reviewer}: trial {d.trial.id} answered twice ({k.at} in session {k.session[:8]}, "
                f"{d.at} in session {d.session[:8]}); the first answer counts" for k, d in self.duplicates
                if (k.session, k.at) != (d.session, d.at)]
        same = sum((k.session, k.at) == (d.session, d.at) for k, d in self.duplicates)
        if same:
            out.append(f"{same} answers read twice (the same session file given twice); counted once")
        return out


def merge_sessions(paths) -> Merged:
    """Read and merge session files; raises SignRetargetError when they belong to different studies."""
    study, by_id, files, recs, answers = None, {}, [], [], []
    for p in paths:
        header, ans, _events, rec = read_events(p)
        recs.append(rec)
        files.append(str(p))
        if header is not None:
            s = Study.from_dict(header["study"])
            by_id.setdefault(s.id, (s, str(p)))
            study = study or s
        answers += [(a, str(p)) for a in ans]
    if study is None:
        raise FormatError("no session file has a readable header: the study is unknown",
                          ", ".join(files) or None)
    ids = set(by_id) | {a.study for a, _ in answers if a.study}
    if len(ids) > 1:
        names = "; ".join(f"{i} ({by_id[i][1]})" if i in by_id else i for i in sorted(ids))
        raise SignRetargetError(f"the session files belong to different studies: {names}")
    m = Merged(study=study, recoveries=recs, files=files)
    kept = {}
    for a, _p in sorted(answers, key=lambda ap: ap[0].at):   # stable: ties keep file order
        key = (a.reviewer, a.trial.id)
        if key in kept:
            m.duplicates.append((kept[key], a))
        else:
            kept[key] = a
            m.answers.append(a)
    return m
