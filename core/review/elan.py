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

Import (:func:`import_reviews`) does not use pympi's reader: :func:`read_eaf`
parses with expat under limits (size before parsing, depth and element count
while parsing; no DTD, no entity declarations, no external entities) and checks
what the import relies on -- the EAF version, every required attribute, unique
ids, every reference (time slots, tiers, linguistic types, annotations), times
as whole milliseconds in range, REF_ANNOTATION chains without cycles and at
most :data:`MAX_REF_DEPTH` long.  A fault is one
:class:`~core.errors.FormatError` line naming the file, the element and its
line; the reviews it returns are valid for ``reviews.json``.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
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


# ---- import: a bounded, validating EAF reader -------------------------------------------
#: an .eaf larger than this is refused before it is parsed
MAX_EAF_BYTES = 64 * 1024 * 1024
#: elements nested deeper than this are refused while parsing (EAF needs 5)
MAX_EAF_DEPTH = 16
#: at most this many elements in one file
MAX_EAF_ELEMENTS = 1_000_000
#: the longest chain of REF_ANNOTATIONs followed to its time-aligned annotation
MAX_REF_DEPTH = 32
#: the largest TIME_VALUE accepted, ms (about 24.8 days)
MAX_TIME_MS = 2 ** 31 - 1
#: EAF versions this reader accepts (those pympi reads and ELAN writes; elan-eaf.md)
EAF_VERSIONS = ("2.7", "2.8", "3.0")
WHAT_EAF = "ELAN file"
#: required attributes of the EAF elements this reader checks (EAFv2.8/3.0 xsd, elan-eaf.md)
REQUIRED = {
    "ANNOTATION_DOCUMENT": ("AUTHOR", "DATE", "VERSION"),
    "MEDIA_DESCRIPTOR": ("MEDIA_URL", "MIME_TYPE"),
    "LINKED_FILE_DESCRIPTOR": ("LINK_URL", "MIME_TYPE"),
    "TIME_SLOT": ("TIME_SLOT_ID",),
    "TIER": ("TIER_ID", "LINGUISTIC_TYPE_REF"),
    "ALIGNABLE_ANNOTATION": ("ANNOTATION_ID", "TIME_SLOT_REF1", "TIME_SLOT_REF2"),
    "REF_ANNOTATION": ("ANNOTATION_ID", "ANNOTATION_REF"),
    "LINGUISTIC_TYPE": ("LINGUISTIC_TYPE_ID",),
    "CONSTRAINT": ("STEREOTYPE",),
    "CONTROLLED_VOCABULARY": ("CV_ID",),
    "LANGUAGE": ("LANG_ID",),
    "LOCALE": ("LANGUAGE_CODE",),
}
_UINT = re.compile(r"[0-9]{1,10}")


class _Node:
    __slots__ = ("tag", "attrib", "children", "text", "line")

    def __init__(self, tag, attrib, line):
        self.tag, self.attrib, self.children, self.text, self.line = tag, attrib, [], [], line


def _parse_xml(data: bytes, path) -> _Node:
    """The element tree of ``data``, parsed by expat with no DTD, no entity declarations and
    no external entities; depth and element count bounded while parsing."""
    from xml.parsers import expat

    def refuse(problem):
        raise FormatError(f"{WHAT_EAF}: {problem}", path, p.CurrentLineNumber or None)

    stack, count, root = [], [0], []

    def start(tag, attrib):
        count[0] += 1
        if count[0] > MAX_EAF_ELEMENTS:
            refuse(f"more than {MAX_EAF_ELEMENTS} elements")
        if len(stack) >= MAX_EAF_DEPTH:
            refuse(f"<{tag}>: elements nested deeper than {MAX_EAF_DEPTH} levels")
        n = _Node(tag, attrib, p.CurrentLineNumber)
        (stack[-1].children if stack else root).append(n)
        stack.append(n)

    def end(_tag):
        stack.pop()

    def text(t):
        if stack:
            stack[-1].text.append(t)

    def doctype(*_a):
        refuse("a DOCTYPE (DTD) is not allowed in an ELAN file")

    def entity(*_a):
        refuse("entity declarations are not allowed in an ELAN file")

    def external(*_a):
        refuse("external entities are not allowed in an ELAN file")

    p = expat.ParserCreate()
    p.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    p.StartElementHandler, p.EndElementHandler, p.CharacterDataHandler = start, end, text
    p.StartDoctypeDeclHandler, p.EntityDeclHandler, p.ExternalEntityRefHandler = doctype, entity, external
    p.UnparsedEntityDeclHandler = entity
    try:
        p.Parse(data, True)
    except expat.ExpatError as e:
        raise FormatError(f"not an ELAN file: invalid XML ({expat.ErrorString(e.code)}, column "
                          f"{e.offset + 1})", path, e.lineno) from None
    except (ValueError, LookupError, UnicodeError) as e:   # an encoding expat or Python cannot take
        raise FormatError(f"not an ELAN file: invalid XML ({e})", path) from None
    if not root:
        raise FormatError("not an ELAN file: no root element", path)
    return root[0]


@dataclass
class _Ann:
    id: str
    tier: str
    value: str
    line: int
    slots: tuple = ()     # (TIME_SLOT_REF1, TIME_SLOT_REF2) of an ALIGNABLE_ANNOTATION
    ref: str | None = None   # ANNOTATION_REF of a REF_ANNOTATION (None: time-aligned)
    prev: str | None = None  # its PREVIOUS_ANNOTATION


@dataclass
class EafDocument:
    """What the import needs of an .eaf, every reference checked.

    ``times``: time slot id -> ms or None (unaligned); ``tiers``: tier id ->
    list of annotation ids in file order; ``annotations``: id -> :class:`_Ann`;
    ``root``: annotation id -> the id of the time-aligned annotation its
    REF_ANNOTATION chain ends at (itself for a time-aligned one).
    """

    path: str
    version: str
    times: dict
    tiers: dict
    annotations: dict
    root: dict

    def span(self, aid: str) -> tuple:
        a = self.annotations[self.root[aid]]
        return self.times[a.slots[0]], self.times[a.slots[1]]


def _check_attrs(n: _Node, path) -> None:
    for k in REQUIRED.get(n.tag, ()):
        if k not in n.attrib:
            raise FormatError(f"{WHAT_EAF}: <{n.tag}>: missing the attribute {k}", path, n.line)


def _value(n: _Node, path) -> str:
    vals = [c for c in n.children if c.tag == "ANNOTATION_VALUE"]
    if len(vals) != 1:
        raise FormatError(f"{WHAT_EAF}: <{n.tag} ANNOTATION_ID={n.attrib.get('ANNOTATION_ID', '')[:40]!r}>"
                          f": needs exactly one ANNOTATION_VALUE, found {len(vals)}",
                          path, n.line)
    return "".join(vals[0].text)


def read_eaf(path) -> EafDocument:
    """Read and check an .eaf file for :func:`import_reviews`.

    Bounded (:data:`MAX_EAF_BYTES` before parsing, :data:`MAX_EAF_DEPTH`,
    :data:`MAX_EAF_ELEMENTS` while parsing); no DTD, entity declaration or
    external entity; the version one of :data:`EAF_VERSIONS`; every required
    attribute present, ids unique, every time slot, tier, linguistic type and
    annotation a file refers to present, time values whole numbers in
    0..:data:`MAX_TIME_MS`, REF_ANNOTATION chains acyclic and at most
    :data:`MAX_REF_DEPTH` long.

    Raises
    ------
    FormatError
        one line naming the file, the element and its line.
    """
    from .. import io
    path = Path(path)
    data = io.read_bytes(path, WHAT_EAF, MAX_EAF_BYTES)
    doc = _parse_xml(data, path)

    def bad(n, problem):
        raise FormatError(f"{WHAT_EAF}: <{n.tag}>: {problem}", path, n.line)

    if doc.tag != "ANNOTATION_DOCUMENT":
        raise FormatError(f"not an ELAN file: the root element is <{doc.tag[:40]}>, not "
                          "<ANNOTATION_DOCUMENT>", path, doc.line)
    _check_attrs(doc, path)
    for k in ("VERSION", "FORMAT"):
        v = doc.attrib.get(k)
        if v is not None and v not in EAF_VERSIONS:
            bad(doc, f"{k} {v[:20]!r} is not a supported ELAN format version "
                     f"({', '.join(EAF_VERSIONS)})")
    times, tiers, tier_nodes, anns, types = {}, {}, {}, {}, set()
    for n in doc.children:
        _check_attrs(n, path)
        for c in n.children:
            _check_attrs(c, path)
        if n.tag == "TIME_ORDER":
            for ts in n.children:
                if ts.tag != "TIME_SLOT":
                    continue
                tid = ts.attrib["TIME_SLOT_ID"]
                if tid in times:
                    bad(ts, f"time slot id {tid[:40]!r} is used twice")
                v = ts.attrib.get("TIME_VALUE")
                if v is not None and (not _UINT.fullmatch(v) or int(v) > MAX_TIME_MS):
                    bad(ts, f"TIME_VALUE {v[:20]!r} of {tid[:40]!r} is not a whole number of ms in "
                            f"0..{MAX_TIME_MS}")
                times[tid] = None if v is None else int(v)
        elif n.tag == "LINGUISTIC_TYPE":
            types.add(n.attrib["LINGUISTIC_TYPE_ID"])
        elif n.tag == "TIER":
            tid = n.attrib["TIER_ID"]
            if tid in tiers:
                bad(n, f"tier id {tid[:40]!r} is used twice")
            tiers[tid], tier_nodes[tid] = [], n
            for a in n.children:
                if a.tag != "ANNOTATION":
                    continue
                kids = [k for k in a.children if k.tag in ("ALIGNABLE_ANNOTATION", "REF_ANNOTATION")]
                if len(kids) != 1:
                    bad(a, "needs exactly one ALIGNABLE_ANNOTATION or REF_ANNOTATION, "
                           f"found {len(kids)}")
                k = kids[0]
                _check_attrs(k, path)
                aid = k.attrib["ANNOTATION_ID"]
                if aid in anns:
                    bad(k, f"annotation id {aid[:40]!r} is used twice")
                if k.tag == "ALIGNABLE_ANNOTATION":
                    anns[aid] = _Ann(aid, tid, _value(k, path), k.line,
                                     slots=(k.attrib["TIME_SLOT_REF1"], k.attrib["TIME_SLOT_REF2"]))
                else:
                    anns[aid] = _Ann(aid, tid, _value(k, path), k.line, ref=k.attrib["ANNOTATION_REF"],
                                     prev=k.attrib.get("PREVIOUS_ANNOTATION"))
                tiers[tid].append(aid)
    # references
    for tid, n in tier_nodes.items():
        if n.attrib["LINGUISTIC_TYPE_REF"] not in types:
            bad(n, f"tier {tid[:40]!r} names the linguistic type {n.attrib['LINGUISTIC_TYPE_REF'][:40]!r}, "
                   "which the file does not define")
        parent = n.attrib.get("PARENT_REF")
        if parent is not None and parent not in tiers:
            bad(n, f"tier {tid[:40]!r} names the parent tier {parent[:40]!r}, which the file does not hold")

    def ann_bad(a, problem):
        kind = "REF_ANNOTATION" if a.ref is not None else "ALIGNABLE_ANNOTATION"
        raise FormatError(f"{WHAT_EAF}: <{kind} ANNOTATION_ID={a.id[:40]!r}>: {problem}",
                          path, a.line)

    for a in anns.values():
        if a.ref is not None:
            if a.ref not in anns:
                ann_bad(a, f"ANNOTATION_REF {a.ref[:40]!r} names no annotation of the file")
            if a.prev is not None and a.prev not in anns:
                ann_bad(a, f"PREVIOUS_ANNOTATION {a.prev[:40]!r} names no annotation of the file")
        else:
            for s in a.slots:
                if s not in times:
                    ann_bad(a, f"time slot {s[:40]!r} is not in the TIME_ORDER")
            t0, t1 = times[a.slots[0]], times[a.slots[1]]
            if t0 is not None and t1 is not None and t1 < t0:
                ann_bad(a, f"ends ({t1} ms) before it starts ({t0} ms)")
    root, depth = {}, {}
    for a in anns.values():
        chain, seen, cur = [], set(), a
        while cur.ref is not None and cur.id not in root:
            chain.append(cur.id)
            seen.add(cur.id)
            if len(chain) > MAX_REF_DEPTH:
                ann_bad(a, f"its chain of ANNOTATION_REFs is longer than {MAX_REF_DEPTH}")
            cur = anns[cur.ref]
            if cur.id in seen:
                ann_bad(a, f"its ANNOTATION_REFs form a cycle (through {cur.id[:40]!r})")
        if cur.id not in root:   # a time-aligned annotation
            root[cur.id], depth[cur.id] = cur.id, 0
        for k, i in enumerate(reversed(chain), 1):
            root[i], depth[i] = root[cur.id], depth[cur.id] + k
            if depth[i] > MAX_REF_DEPTH:
                ann_bad(anns[i], f"its chain of ANNOTATION_REFs is longer than {MAX_REF_DEPTH}")
    return EafDocument(str(path), doc.attrib["VERSION"], times, tiers, anns, root)


def import_reviews(path) -> tuple:
    """Word reviews in an ``.eaf`` file made by :func:`export_reviews` (and edited in ELAN).

    The file is read and checked by :func:`read_eaf` (a fault is a one-line
    :class:`~core.errors.FormatError` and nothing is returned).  Returns
    ``(reviews, problems)``: a list of WordReview and one line per annotation
    that could not be used (an unknown status or aspect, a rating not attached
    to a gloss, a gloss without a word or a target).  A review whose ``date@``
    annotation is empty is dated now.  Every review returned is valid for
    ``reviews.json`` (:data:`core.model.reviews.SCHEMA`).
    """
    eaf = read_eaf(path)
    if "gloss" not in eaf.tiers:
        raise FormatError("no 'gloss' tier: not a SignRetarget review export", path)
    glosses = {aid: eaf.annotations[aid].value.strip() for aid in eaf.tiers["gloss"]
               if eaf.annotations[aid].ref is None}
    for aid in glosses:
        a = eaf.annotations[aid]
        for s in a.slots:
            if eaf.times[s] is None:
                raise FormatError(f"{WHAT_EAF}: <ALIGNABLE_ANNOTATION ANNOTATION_ID={aid[:40]!r}>"
                                  f": gloss time slot {s[:40]!r} has no TIME_VALUE",
                                  path, a.line)

    def by_gloss(tier):
        out = {}
        for aid in eaf.tiers.get(tier, ()):
            out.setdefault(eaf.root[aid], eaf.annotations[aid].value)
        return out

    targets = by_gloss("target")
    reviews, problems = [], []
    for tier in sorted(t for t in eaf.tiers if t.startswith("status@")):
        who = tier.split("@", 1)[1]
        aspects, notes, dates = (by_gloss(f"{k}@{who}") for k in ("aspects", "note", "date"))
        for aid in eaf.tiers[tier]:
            a, g = eaf.annotations[aid], eaf.root[aid]
            where = f"{path}:{a.line}: {tier} annotation {aid[:40]!r}"
            if g not in glosses:
                problems.append(f"{where}: not attached to an annotation of the gloss tier; skipped")
                continue
            gloss, target = glosses[g], targets.get(g, "").strip()
            if not gloss or not target:
                problems.append(f"{where}: its gloss has no " + ("word" if not gloss else "target")
                                + "; skipped")
                continue
            try:
                reviews.append(WordReview(gloss=gloss, target=target, status=a.value.strip(), reviewer=who,
                                          date=dates.get(g, "").strip() or now_iso(),
                                          note=notes.get(g, ""),
                                          aspects=tuple(aspects.get(g, "").replace(",", " ").split())))
            except ValueError as e:
                problems.append(f"{path}: {tier} at {eaf.span(g)[0]} ms ({gloss} on {target}): {e}")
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

