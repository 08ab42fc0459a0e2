"""ELAN (``.eaf``) export of word reviews and study answers, and import of word reviews.

Layout (``docs/review.md``; schema notes in ``elan-eaf.md`` of the reference
material).  The items -- (word, target) pairs for word reviews, trials for a
study -- are laid end to end on the time line, each as long as its clip, with
``GAP_MS`` between them:

* ``gloss`` -- time-aligned, one annotation per item, the word;
* ``target`` (and ``condition`` for a study) -- ``Symbolic_Association`` children;
* per reviewer R: ``status@R`` (word reviews, vocabulary ``review-status``) or
  ``answer@R`` (studies, vocabulary ``recognition``), ``aspects@R`` (the aspects
  at fault, space-separated, from vocabulary ``review-aspect``), ``note@R`` and
  ``date@R`` (``perceived@R`` and ``comment@R`` for studies).  Tier
  ``ANNOTATOR`` = R.

The key-pair distance of each relation (hands, right hand-head, left hand-head;
cm, per frame of the clip shown) goes to ``<name>_distances.csv`` (header as a
``#`` comment, time in seconds), linked as a secondary file together with a
track configuration ``<name>_tsconf.xml`` for ELAN's time series viewer.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..io.atomic import write_text_atomic
from ..model.clip import now_iso
from ..errors import FormatError
from ..version import software
from ..model.reviews import ASPECTS, STATUSES, WordReview
from .session import ANSWERS

GAP_MS = 500
LANG = "eng"
MIME = {".mp4": "video/mp4", ".mpg": "video/mpeg", ".mpeg": "video/mpeg", ".wav": "audio/x-wav"}
RELATION_COLUMNS = (("hands", "hands_cm"), ("r-head", "right_hand_head_cm"), ("l-head", "left_hand_head_cm"))


# ---- building blocks -------------------------------------------------------------------
def _new_eaf(author: str):
    from pympi import Elan
    eaf = Elan.Eaf(author=author)
    eaf.add_language(LANG, "http://cdb.iso.org/lg/CDB-00138502-001", "English (eng)")
    eaf.add_linguistic_type("gloss-lt")
    eaf.add_linguistic_type("assoc-lt", constraints="Symbolic_Association", timealignable=False)
    return eaf


def _vocabulary(eaf, cv_id: str, values, description: str) -> str:
    """A controlled vocabulary and a Symbolic_Association tier type using it; returns the type id."""
    eaf.add_controlled_vocabulary(cv_id)
    eaf.add_cv_description(cv_id, LANG, description)
    for k, v in enumerate(values):
        eaf.add_cv_entry(cv_id, f"{cv_id}-{k}", [(v, LANG, None)])
    lt = f"{cv_id}-lt"
    eaf.add_linguistic_type(lt, constraints="Symbolic_Association", timealignable=False)
    eaf.linguistic_types[lt]["CONTROLLED_VOCABULARY_REF"] = cv_id
    return lt


def _spans(clips) -> list:
    """(start_ms, end_ms) of each clip laid end to end with GAP_MS between them."""
    out, t = [], 0
    for c in clips:
        d = max(1, int(round(1000.0 * c.n_frames / c.fps)))
        out.append((t, t + d))
        t += d + GAP_MS
    return out


def _child(eaf, tier: str, lt: str, span, value: str, annotator: str = "") -> None:
    if tier not in eaf.tiers:
        eaf.add_tier(tier, lt, parent="gloss", ann=annotator or None)
    eaf.add_ref_annotation(tier, "gloss", (span[0] + span[1]) // 2, value)


def distances(clip) -> np.ndarray:
    """(N, 3) key-pair distance of each relation (:data:`RELATION_COLUMNS`) of ``clip``, cm."""
    from ..model.characters import get_character
    from ..model.kinematics import forward
    from ..retarget.analysis import analyse
    ch = get_character(clip.character)
    tracks = analyse(forward(ch, clip.dof).points, ch.hand_length())
    return np.column_stack([100.0 * tracks[r].d1 for r, _ in RELATION_COLUMNS])


def _write_series(eaf, path: Path, clips, spans) -> None:
    """The distances CSV and its ELAN track configuration, linked to ``eaf``."""
    csv_path = path.with_name(path.stem + "_distances.csv")
    conf_path = path.with_name(path.stem + "_tsconf.xml")
    buf = io.StringIO()
    buf.write("# time_s," + ",".join(c for _, c in RELATION_COLUMNS) + "\n")
    w = csv.writer(buf, lineterminator="\n")
    hi = 1.0
    for clip, (start, _end) in zip(clips, spans):
        d = distances(clip)
        hi = max(hi, float(np.nanmax(np.where(np.isfinite(d), d, 0))))
        for i, row in enumerate(d):
            w.writerow([f"{(start + 1000.0 * i / clip.fps) / 1000.0:.4f}"] + [f"{v:.3f}" for v in row])
    write_text_atomic(csv_path, buf.getvalue())
    write_text_atomic(conf_path, _tsconf(csv_path, hi))
    eaf.add_secondary_linked_file(csv_path.resolve().as_uri(), relpath="./" + csv_path.name,
                                  mimetype="text/plain")
    eaf.add_secondary_linked_file(conf_path.resolve().as_uri(), relpath="./" + conf_path.name,
                                  mimetype="text/xml")


def _tsconf(csv_path: Path, hi: float) -> str:
    colours = ("255,140,0", "46,125,50", "21,101,192")
    tracks = "".join(
        f'<track derivative="0" name={quoteattr(name)}><sample-position><pos col="{k + 1}" row="0"/>'
        f'</sample-position><description/><units>cm</units><range min="0.0" max="{hi:.1f}"/>'
        f"<color>{colours[k]}</color></track>" for k, (_, name) in enumerate(RELATION_COLUMNS))
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<timeseries date={quoteattr(now_iso())} version="1.0">'
            f'<tracksource sample-type="Discontinuous Rate" source-url={quoteattr(csv_path.resolve().as_uri())} '
            'time-column="0"><property key="provider" '
            'value="mpi.eudico.client.annotator.timeseries.csv.CSVServiceProvider"/>'
            f"{tracks}</tracksource></timeseries>\n")


def _save(eaf, path: Path) -> Path:
    from pympi import Elan
    eaf.remove_tier("default")
    write_text_atomic(path, Elan.to_string(eaf))
    return path


# ---- word reviews ------------------------------------------------------------------------
def _link_media(eaf, path: Path, media) -> None:
    """Link each media file (e.g. the word's MP4) with a path relative to the ``.eaf`` where possible."""
    for m in media:
        m = Path(m).resolve()
        try:
            rel = "./" + m.relative_to(path.resolve().parent).as_posix()
        except ValueError:
            rel = None
        eaf.add_linked_file(m.as_uri(), relpath=rel, mimetype=MIME.get(m.suffix.lower(), "video/*"))


def export_reviews(path, items, series: bool = True, media=()) -> Path:
    """Write word reviews to ``path`` (``.eaf``).

    ``items`` is a list of ``(WordReview, Clip)``: the review and the clip it
    judged (on the review's target).  Unreviewed items get a gloss and target
    annotation only.  ``media``: video files to link as the document's media
    (e.g. :func:`app.review.video.word_video_steps`' MP4 of a single word).
    """
    path = Path(path)
    eaf = _new_eaf(software())
    _link_media(eaf, path, media)
    status_lt = _vocabulary(eaf, "review-status", STATUSES, "Word review status")
    eaf.add_controlled_vocabulary("review-aspect")
    eaf.add_cv_description("review-aspect", LANG, "Aspects at fault (space-separated in aspects@ tiers)")
    for k, a in enumerate(ASPECTS):
        eaf.add_cv_entry("review-aspect", f"review-aspect-{k}", [(a, LANG, None)])
    eaf.add_tier("gloss", "gloss-lt")
    eaf.add_tier("target", "assoc-lt", parent="gloss")
    spans = _spans([c for _, c in items])
    for (r, _clip), span in zip(items, spans):
        eaf.add_annotation("gloss", span[0], span[1], r.gloss)
        _child(eaf, "target", "assoc-lt", span, r.target)
        if r.status == "unreviewed" and not r.note and not r.aspects:
            continue
        who = r.reviewer or "unknown"
        _child(eaf, f"status@{who}", status_lt, span, r.status, who)
        _child(eaf, f"aspects@{who}", "assoc-lt", span, " ".join(r.aspects), who)
        _child(eaf, f"note@{who}", "assoc-lt", span, r.note, who)
        _child(eaf, f"date@{who}", "assoc-lt", span, r.date, who)
    if series:
        _write_series(eaf, path, [c for _, c in items], spans)
    return _save(eaf, path)


def _by_span(eaf, tier: str) -> dict:
    if tier not in eaf.tiers:
        return {}
    return {(s, e): v for s, e, v, *_ in eaf.get_ref_annotation_data_for_tier(tier)}


def import_reviews(path) -> tuple:
    """Word reviews in an ``.eaf`` file made by :func:`export_reviews` (and edited in ELAN).

    Returns ``(reviews, problems)``: a list of WordReview and one line per
    annotation that could not be used (an unknown status or aspect).  A review
    whose ``date@`` annotation is empty is dated now.
    """
    from pympi import Elan
    path = Path(path)
    try:
        eaf = Elan.Eaf(str(path), suppress_version_warning=True)
    except Exception as e:  # noqa: BLE001 -- pympi raises anything from xml.etree on bad input
        raise FormatError(f"not an ELAN file: {type(e).__name__}: {e}", path) from None
    if "gloss" not in eaf.tiers:
        raise FormatError("no 'gloss' tier: not a SignRetarget review export", path)
    glosses = {(s, e): v for s, e, v, *_ in eaf.get_annotation_data_for_tier("gloss")}
    targets = _by_span(eaf, "target")
    reviews, problems = [], []
    for tier in sorted(t for t in eaf.get_tier_names() if t.startswith("status@")):
        who = tier.split("@", 1)[1]
        aspects, notes, dates = (_by_span(eaf, f"{k}@{who}") for k in ("aspects", "note", "date"))
        for span, status in sorted(_by_span(eaf, tier).items()):
            gloss, target = glosses.get(span, ""), targets.get(span, "")
            try:
                reviews.append(WordReview(gloss=gloss, target=target, status=status.strip(), reviewer=who,
                                          date=dates.get(span, "").strip() or now_iso(),
                                          note=notes.get(span, ""),
                                          aspects=tuple(aspects.get(span, "").replace(",", " ").split())))
            except ValueError as e:
                problems.append(f"{path}: {tier} at {span[0]} ms ({gloss} on {target}): {e}")
    return reviews, problems


# ---- studies ----------------------------------------------------------------------------
def export_study(path, study, answers, clips, series: bool = True) -> Path:
    """Write a study's trials and every reviewer's answers to ``path`` (``.eaf``).

    ``answers`` are :class:`~core.review.session.Answer` (e.g. ``merge_sessions(...).answers``);
    ``clips`` is :func:`core.review.stimuli.prepare`'s ``{trial id: Clip}``.
    """
    path = Path(path)
    eaf = _new_eaf(software())
    answer_lt = _vocabulary(eaf, "recognition", ANSWERS, "Blind recognition answer")
    eaf.add_tier("gloss", "gloss-lt")
    for t in ("target", "condition"):
        eaf.add_tier(t, "assoc-lt", parent="gloss")
    trials = study.trials()
    spans = _spans([clips[t.id] for t in trials])
    where = {t.id: s for t, s in zip(trials, spans)}
    for t, span in zip(trials, spans):
        eaf.add_annotation("gloss", span[0], span[1], t.word)
        _child(eaf, "target", "assoc-lt", span, t.target)
        _child(eaf, "condition", "assoc-lt", span, t.condition)
    for a in sorted(answers, key=lambda a: a.reviewer):
        span = where.get(a.trial.id)
        if span is None:
            continue
        _child(eaf, f"answer@{a.reviewer}", answer_lt, span, a.answer, a.reviewer)
        _child(eaf, f"perceived@{a.reviewer}", "assoc-lt", span, a.typed, a.reviewer)
        _child(eaf, f"comment@{a.reviewer}", "assoc-lt", span, a.comment, a.reviewer)
        if a.source != "desktop":   # answered on the exported web page (core.review.web)
            _child(eaf, f"source@{a.reviewer}", "assoc-lt", span, a.source, a.reviewer)
    if series:
        _write_series(eaf, path, [clips[t.id] for t in trials], spans)
    return _save(eaf, path)


def review_items(library, store, targets=None, words=None, reviewed_only: bool = True) -> list:
    """``(WordReview, Clip)`` pairs for :func:`export_reviews` from a library's review store.

    The clip is the word on the review's target: the library's own clip when
    the target is the library's character, else the clip retargeted to it.
    """
    from ..model.characters import get_character
    from ..retarget import retarget_batch
    words = list(words) if words else library.glosses()
    if targets is None:
        targets = sorted({r.target for r in store.all()}) or [library.character]
    pairs = [(w, t) for t in targets for w in words]
    if reviewed_only:
        pairs = [(w, t) for w, t in pairs if store.get(w, t).status != "unreviewed" or store.get(w, t).note]
    source = get_character(library.character)
    clips = {w: library.load(w) for w in {w for w, _ in pairs}}
    shown = {}
    for t in {t for _, t in pairs}:
        ws = sorted({w for w, tt in pairs if tt == t})
        if t.lower() == library.character.lower():
            shown.update({(w, t): clips[w] for w in ws})
        else:
            done = retarget_batch([clips[w] for w in ws], source, get_character(t))
            shown.update({(w, t): r.clip for w, r in zip(ws, done)})
    return [(store.get(w, t), shown[(w, t)]) for w, t in pairs]

