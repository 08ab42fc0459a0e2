"""Fuzzing the review files: ELAN imports, session files, study specs and reviews.json.

The default run tries a few hundred mutated inputs in all (well under 30 s);
``pytest -m fuzz tests/test_fuzz_review.py -s`` tries 10,000 per surface and
prints the counts.  Seeds: the project's own exports (an ``.eaf`` of word
reviews by two reviewers, a session file with answers and pauses, a
``--save-spec`` study, a ``reviews.json``) and an ``.eaf`` made with the
minimal pympi sequence of ``elan-eaf.md`` (tier ``words``, ``rating@expertA``),
written as EAF 3.0.  Mutations: bytes (as ``tests/test_fuzz.py``), and for the
XML its attributes (deleted; set to another id, the element's own id, empty,
negative, not a number, too large, another version), elements (deleted,
duplicated), references rewired into cycles, DTDs and entities; for JSON,
values replaced at random paths.

Each input runs under a hang budget (``SIGALRM``).  The contract checked:

* the command (run in process through :func:`core.cli.main`) exits 0 or 2,
  never 1 (an internal error), and an exit 2 prints one line naming the file;
  a reader returns or raises :class:`core.errors.FormatError`, nothing else;
* no input runs past the budget;
* nothing is written after a refusal (``reviews.json``, the spec byte for byte
  as they were, no session file);
* whatever was accepted can be read back by the app's reader (``reviews.json``
  after an import or a review, a session file after ``review-study new``), and
  every target an accepted study names is contained.
"""

import contextlib
import io as _io
import json
import os
import random
import re
import shutil
import signal
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from core.cli import main
from core.errors import FormatError
from core.model.characters import bundled_names
from core.model.reviews import WordReview, load_reviews
from core.review.session import Session, read_events
from core.review.study import Study

SHORT = {"eaf": 200, "session": 100, "spec": 80, "reviews": 80}
LONG = 10_000
BUDGET_S = 10.0   # per input; the readers take milliseconds

SPECIAL = [b"NaN", b"1e400", b"-1", b"0", b"9" * 400, b'"abc"', b"[]", b"{}", b"null", b"true",
           b'"\\ud800"', b"[" * 300, b"\x00", b"\xff\xfe", b'"/dev/zero"', b'"../../etc/passwd"',
           b'"/etc/passwd"', b'"../outside/X.character.json"', b"\n", b"}", b"]", b"<", b"&", b"&x;",
           b"]]>", b"<!--", b'"', b"'"]
ATTR_VALUES = ["", "-1", "-400", "abc", "4e2", "99999999999", "2147483648", "1.0", "99.9", "3.0", "2.7",
               " 400", "400 ", "0", "gloss", "target", "ts1", "a1", "&amp;", "&lt;", "\u00e9", "x" * 300]
VALUES = ["", " ", "splendid", "approved", "needs-work", "unreviewed", "contact, movement", "nope nope",
          "EYE", "eye", "Joe", "Lisa", "\u00e9\u00e8", "x" * 500, "&amp;", "&lt;"]
JSON_VALUES = [None, True, 0, -1, 1.5, 10 ** 30, "", "EYE", "/etc/passwd", "../outside/X.character.json",
               "Lisa", "mine.character.json", [], {}, ["Lisa"], ["/etc/passwd"], ["../x.character.json"],
               [""], ["direct"], ["mirror"], "approved", "needs-work", ["contact", "contact"], "\u00e9",
               {"a": [1, {"b": []}]}, "signretarget-reviews", 1, 2, 99]


class Hang(BaseException):
    """The input ran past its budget (a BaseException: no ``except Exception`` swallows it)."""


def _alarm(_sig, _frame):
    raise Hang()


@contextlib.contextmanager
def budget(seconds=BUDGET_S):
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Tally:
    surface: str
    tried: int = 0
    accepted: int = 0
    refused: int = 0
    exceptions: list = field(default_factory=list)
    hangs: list = field(default_factory=list)
    written_after_refusal: list = field(default_factory=list)
    unreadable_after: list = field(default_factory=list)
    bad_messages: list = field(default_factory=list)

    def line(self) -> str:
        return (f"{self.surface}: {self.tried} inputs, {self.accepted} accepted, {self.refused} refused; "
                f"{len(self.exceptions)} exceptions, {len(self.hangs)} hangs, "
                f"{len(self.written_after_refusal)} written after a refusal, "
                f"{len(self.unreadable_after)} unreadable afterwards, "
                f"{len(self.bad_messages)} messages not one line naming the file")

    def check(self):
        print(self.line())
        for name in ("exceptions", "hangs", "written_after_refusal", "unreadable_after", "bad_messages"):
            got = getattr(self, name)
            assert not got, f"{self.line()}; first {name}: {got[:3]}"


def run_cli(*argv):
    """(rc, stderr) of ``signretarget ARGV`` run in this process under the hang budget."""
    err = _io.StringIO()
    with contextlib.redirect_stdout(_io.StringIO()), contextlib.redirect_stderr(err), budget():
        rc = main([str(a) for a in argv])
    return rc, err.getvalue()


def _one_line_naming(err: str, path) -> bool:
    lines = [ln for ln in err.splitlines() if ln.startswith("signretarget: error:")]
    return len(lines) == 1 and str(path) in lines[0]


# ---- mutations ----------------------------------------------------------------------------------
def mutate_bytes(data: bytes, rnd: random.Random) -> bytes:
    b = bytearray(data)
    for _ in range(rnd.randint(1, 4)):
        i = rnd.randint(0, len(b))
        kind = rnd.choice(("flip", "insert", "delete", "truncate", "dup"))
        if kind == "flip" and b:
            b[min(i, len(b) - 1)] = rnd.randint(0, 255)
        elif kind == "insert":
            b[i:i] = rnd.choice(SPECIAL)
        elif kind == "delete":
            del b[i:i + rnd.randint(1, 200)]
        elif kind == "truncate":
            del b[i:]
        elif kind == "dup":
            b[i:i] = b[i:i + rnd.randint(1, 400)]
    return bytes(b)


_ATTR = re.compile(r'(\s)([A-Za-z_:]+)="([^"]*)"')
_ELEMENT = re.compile(r"<(ANNOTATION|TIME_SLOT|TIER|LINGUISTIC_TYPE|ANNOTATION_VALUE|HEADER|TIME_ORDER)\b"
                      r"[^>]*?(/>|>.*?</\1>)", re.S)


def mutate_xml(text: str, rnd: random.Random) -> str:
    """Attribute, element and reference mutations of an .eaf text."""
    for _ in range(rnd.randint(1, 3)):
        kind = rnd.choice(("attr-delete", "attr-set", "attr-set", "attr-id", "element-delete", "element-dup",
                           "cycle", "self", "value", "dtd", "bytes"))
        attrs = list(_ATTR.finditer(text))
        ids = [m.group(3) for m in attrs if m.group(2).endswith("_ID")]
        if kind == "attr-delete" and attrs:
            m = rnd.choice(attrs)
            text = text[:m.start()] + text[m.end():]
        elif kind in ("attr-set", "attr-id") and attrs:
            m = rnd.choice(attrs)
            v = rnd.choice(ids) if kind == "attr-id" and ids else rnd.choice(ATTR_VALUES)
            text = text[:m.start(3)] + v + text[m.end(3):]
        elif kind in ("element-delete", "element-dup"):
            els = list(_ELEMENT.finditer(text))
            if els:
                m = rnd.choice(els)
                text = text[:m.start()] + (m.group() * 2 if kind == "element-dup" else "") + text[m.end():]
        elif kind in ("cycle", "self"):
            refs = [m for m in attrs if m.group(2) == "ANNOTATION_REF"]
            if refs:
                m = rnd.choice(refs)
                head = text[text.rfind("<", 0, m.start()):m.start()]
                own = re.search(r'ANNOTATION_ID="([^"]*)"', head)
                if kind == "self" and own:
                    v = own.group(1)
                else:   # point it at another REF_ANNOTATION: chains, and cycles when that one points back
                    others = [re.search(r'ANNOTATION_ID="([^"]*)"', text[text.rfind("<", 0, r.start()):r.start()])
                              for r in refs]
                    v = rnd.choice([o.group(1) for o in others if o] or ["a1"])
                text = text[:m.start(3)] + v + text[m.end(3):]
        elif kind == "value":
            vals = list(re.finditer(r"<ANNOTATION_VALUE>([^<]*)</ANNOTATION_VALUE>", text))
            if vals:
                m = rnd.choice(vals)
                text = text[:m.start(1)] + rnd.choice(VALUES).replace("&", "&amp;") + text[m.end(1):]
        elif kind == "dtd":
            decl = rnd.choice(['<!DOCTYPE ANNOTATION_DOCUMENT [<!ENTITY w "EYE">]>',
                               '<!DOCTYPE ANNOTATION_DOCUMENT SYSTEM "file:///etc/passwd">',
                               '<!DOCTYPE x [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;">]>',
                               '<!DOCTYPE x [<!ENTITY s SYSTEM "file:///etc/passwd">]>'])
            text = decl + text.replace(">EYE<", ">&w;<", 1)
        else:
            text = mutate_bytes(text.encode("utf-8"), rnd).decode("utf-8", "replace")
    return text


def _paths(doc, prefix=()):
    yield prefix
    if isinstance(doc, dict):
        for k, v in list(doc.items())[:40]:
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for k, v in list(enumerate(doc))[:8]:
            yield from _paths(v, prefix + (k,))


def mutate_json_doc(doc, rnd: random.Random):
    doc = json.loads(json.dumps(doc))
    for _ in range(rnd.randint(1, 3)):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = rnd.choice(paths)
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if rnd.random() < 0.2:
            del parent[path[-1]]
        else:
            parent[path[-1]] = rnd.choice(JSON_VALUES)
    return doc


def mutate_json_text(text: str, rnd: random.Random) -> bytes:
    if rnd.random() < 0.5:
        return mutate_bytes(text.encode("utf-8"), rnd)
    return json.dumps(mutate_json_doc(json.loads(text), rnd), ensure_ascii=False).encode("utf-8")


def mutate_session(data: bytes, rnd: random.Random) -> bytes:
    lines = data.split(b"\n")
    kind = rnd.choice(("bytes", "line", "line", "drop", "dup", "target"))
    k = rnd.randrange(len(lines) - 1) if len(lines) > 1 else 0
    if kind == "bytes":
        return mutate_bytes(data, rnd)
    if kind == "target":   # the header names a character file (the study's targets are paths then)
        header = json.loads(lines[0])
        header["study"]["targets"][rnd.randrange(2)] = rnd.choice(
            ["/etc/passwd", "../outside/X.character.json", "mine.character.json", "/dev/zero", "", "Lisa",
             "sub/../../x.bvh", "~/x.character.json"])
        lines[0] = json.dumps(header).encode()
        return b"\n".join(lines)
    if kind == "drop":
        del lines[k]
    elif kind == "dup":
        lines.insert(k, lines[k])
    else:
        try:
            lines[k] = json.dumps(mutate_json_doc(json.loads(lines[k]), rnd), ensure_ascii=False).encode()
        except ValueError:
            lines[k] = mutate_bytes(lines[k], rnd)
    return b"\n".join(lines)


# ---- seeds ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def seeds():
    """A small library with reviews and the seed files, in a temporary folder."""
    import sys
    sys.path.insert(0, str(Path(__file__).parent))
    from conftest import sweep_clip
    from core.model.library import write_library
    from core.review.elan import export_reviews, review_items
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        clips = [sweep_clip(12, gloss=g) for g in ("EYE", "FIGHT", "HUMAN")]
        lib = write_library(d / "lib", clips, name="t", character="Joe", provenance={"kind": "authored"})
        store = load_reviews(lib.folder)
        store.set(WordReview("EYE", "Joe", "needs-work", "anna", note="on the nose", aspects=("contact",)))
        store.set(WordReview("FIGHT", "Joe", "approved", "ben"))
        store.set(WordReview("HUMAN", "Joe", "needs-work", "ben", aspects=("movement", "location")))
        store.save()
        eaf = export_reviews(d / "r.eaf", review_items(lib, store), series=False).read_text("utf-8")
        study = Study(words=["EYE", "FIGHT"], targets=["Lisa", "Jali"], conditions=["direct", "retargeted"],
                      library=str(lib.folder), source="Joe")
        s = Session.create(d / "s.review.jsonl", study, "anna")
        for k, t in enumerate(s.order[:3]):
            s.answer(t, ("recognised", "unsure", "not-recognised")[k], typed="EYE", comment="c", replays=k)
            s.mark("pause")
            s.mark("resume")
        yield {"dir": d, "lib": lib.folder, "reviews": store.path.read_bytes(),
               "eaf": [eaf, _reference_eaf(d)], "session": s.path.read_bytes(),
               "spec": json.dumps(study.to_dict(), indent=1)}


def _reference_eaf(d: Path) -> str:
    """The minimal sequence of elan-eaf.md (rating tier of expert A on a words tier), as EAF 3.0,
    with the tiers our import reads added the same way (gloss, target, status@expertA)."""
    from pympi import Elan
    eaf = Elan.Eaf(author="fuzz")
    eaf.add_language("eng", "http://cdb.iso.org/lg/CDB-00138502-001", "English (eng)")
    eaf.add_controlled_vocabulary("rating")
    eaf.add_cv_entry("rating", "cveid0", [("approved", "eng", None)])
    eaf.add_linguistic_type("words-lt")
    eaf.add_linguistic_type("rating-lt", constraints="Symbolic_Association", timealignable=False)
    eaf.linguistic_types["rating-lt"]["CONTROLLED_VOCABULARY_REF"] = "rating"
    for tier, parent in (("gloss", None), ("words", None)):
        eaf.add_tier(tier, "words-lt", part="signer")
    for tier in ("rating@expertA", "target", "status@expertA"):
        eaf.add_tier(tier, "rating-lt", parent="gloss", part="signer", ann="expertA")
    for k, (w, s0, s1) in enumerate((("EYE", 0, 400), ("HUMAN", 900, 1300))):
        eaf.add_annotation("gloss", s0, s1, w)
        eaf.add_annotation("words", s0, s1, w)
        mid = (s0 + s1) // 2
        eaf.add_ref_annotation("rating@expertA", "gloss", mid, "approved")
        eaf.add_ref_annotation("target", "gloss", mid, "Joe")
        eaf.add_ref_annotation("status@expertA", "gloss", mid, ("approved", "needs-work")[k])
    eaf.remove_tier("default")
    text = Elan.to_string(eaf)
    return text.replace('VERSION="2.8" FORMAT="2.8"', 'VERSION="3.0" FORMAT="3.0"')


# ---- the surfaces -----------------------------------------------------------------------------------
def fuzz_eaf(seeds, n, seed=0) -> Tally:
    rnd, tally = random.Random(seed), Tally("review-import-eaf")
    lib, rpath = seeds["lib"], Path(seeds["lib"]) / "reviews.json"
    f = seeds["dir"] / "in.eaf"
    for k in range(n):
        text = mutate_xml(rnd.choice(seeds["eaf"]), rnd)
        rpath.write_bytes(seeds["reviews"])
        f.write_bytes(text.encode("utf-8", "surrogateescape"))
        tally.tried += 1
        try:
            rc, err = run_cli("review-import-eaf", f, "--library", lib)
        except Hang:
            tally.hangs.append(k)
            continue
        if rc == 2:
            tally.refused += 1
            if rpath.read_bytes() != seeds["reviews"]:
                tally.written_after_refusal.append(k)
            if not _one_line_naming(err, f):
                tally.bad_messages.append((k, err[-300:]))
        elif rc == 0:
            tally.accepted += 1
            try:
                load_reviews(lib)
            except FormatError as e:
                tally.unreadable_after.append((k, str(e)))
        else:
            tally.exceptions.append((k, rc, err[-300:]))
    rpath.write_bytes(seeds["reviews"])
    return tally


def _contained(study: Study, base: Path) -> bool:
    names = {n.lower() for n in bundled_names()}
    for t in study.targets:
        if t.lower() in names:
            continue
        p = (base / t).resolve()
        if os.path.isabs(t) or not str(p).startswith(str(base.resolve()) + os.sep) or not p.is_file():
            return False
    return True


def fuzz_session(seeds, n, seed=0) -> Tally:
    rnd, tally = random.Random(seed), Tally("session files")
    f = seeds["dir"] / "in.review.jsonl"
    for k in range(n):
        data = mutate_session(seeds["session"], rnd)
        f.write_bytes(data)
        tally.tried += 1
        try:
            with budget():
                try:
                    header, _answers, _events, rec = read_events(f)
                    rec.summary()
                except FormatError:
                    tally.refused += 1
                    continue
                try:
                    s = Session.open(f)
                except FormatError:
                    tally.refused += 1
                else:
                    tally.accepted += 1
                    s.next_trial(), s.total, s.done, s.recovery.summary()
                    if not _contained(s.study, f.parent):
                        tally.unreadable_after.append((k, f"target not contained: {s.study.targets}"))
        except Hang:
            tally.hangs.append(k)
        except Exception as e:  # noqa: BLE001 -- what the contract forbids
            tally.exceptions.append((k, f"{type(e).__name__}: {e}"[:300]))
        if f.read_bytes() != data:
            tally.written_after_refusal.append(k)
    return tally


def fuzz_spec(seeds, n, seed=0) -> Tally:
    rnd, tally = random.Random(seed), Tally("review-study new --spec")
    spec, out = seeds["dir"] / "in-study.json", seeds["dir"] / "out.review.jsonl"
    for k in range(n):
        data = mutate_json_text(seeds["spec"], rnd)
        spec.write_bytes(data)
        if out.exists():
            out.unlink()
        tally.tried += 1
        try:
            rc, err = run_cli("review-study", "new", "--spec", spec, "--reviewer", "anna", "-o", out)
        except Hang:
            tally.hangs.append(k)
            continue
        if rc == 2:
            tally.refused += 1
            if out.exists() or spec.read_bytes() != data:
                tally.written_after_refusal.append(k)
            if not _one_line_naming(err, spec):
                tally.bad_messages.append((k, err[-300:]))
        elif rc == 0:
            tally.accepted += 1
            try:
                with budget():
                    s = Session.open(out)
                if not _contained(s.study, spec.parent):
                    tally.unreadable_after.append((k, f"target not contained: {s.study.targets}"))
            except (FormatError, Hang) as e:
                tally.unreadable_after.append((k, str(e)))
        else:
            tally.exceptions.append((k, rc, err[-300:]))
    return tally


def fuzz_reviews(seeds, n, seed=0) -> Tally:
    rnd, tally = random.Random(seed), Tally("reviews.json")
    lib = Path(seeds["lib"])
    rpath = lib / "reviews.json"
    for k in range(n):
        data = mutate_json_text(seeds["reviews"].decode("utf-8"), rnd)
        rpath.write_bytes(data)
        tally.tried += 1
        try:
            rc, err = run_cli("review-word", "EYE", "--library", lib, "--target", "Lisa", "--status", "approved")
        except Hang:
            tally.hangs.append(k)
            continue
        if rc == 2:
            tally.refused += 1
            if rpath.read_bytes() != data:
                tally.written_after_refusal.append(k)
            if not _one_line_naming(err, rpath):
                tally.bad_messages.append((k, err[-300:]))
        elif rc == 0:
            tally.accepted += 1
            try:
                got = load_reviews(lib)
                assert got.get("EYE", "Lisa").status == "approved"
            except (FormatError, AssertionError) as e:
                tally.unreadable_after.append((k, str(e)))
        else:
            tally.exceptions.append((k, rc, err[-300:]))
    rpath.write_bytes(seeds["reviews"])
    return tally


SURFACES = {"eaf": fuzz_eaf, "session": fuzz_session, "spec": fuzz_spec, "reviews": fuzz_reviews}


def test_the_seeds_are_accepted(seeds):
    """The unmutated seeds pass (so refusals are the mutations', not a broken seed)."""
    f = seeds["dir"] / "seed.eaf"
    for text in seeds["eaf"]:
        f.write_text(text, encoding="utf-8")
        assert run_cli("review-import-eaf", f, "--library", seeds["lib"], "--dry-run")[0] == 0
    assert Session.open(seeds["dir"] / "s.review.jsonl").done == 3


@pytest.mark.parametrize("surface", sorted(SURFACES))
def test_review_files(seeds, surface):
    SURFACES[surface](seeds, SHORT[surface]).check()


@pytest.mark.fuzz
@pytest.mark.parametrize("surface", sorted(SURFACES))
def test_fuzz_review_files(seeds, surface):
    SURFACES[surface](seeds, LONG, seed=1).check()
