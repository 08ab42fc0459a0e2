"""The review files through the validation layer (issues 25 part 2 and 27 items 4, 5, 9, 10).

ELAN import: bounded parse, no DTD, every attribute and reference checked,
REF_ANNOTATION chains without cycles, times in range, real EAF versions; one
line naming the file and the element, exit 2, and ``reviews.json`` byte for
byte as it was.  Review sessions and specs: targets contained like library
entries, ``reviews.json`` symlinks out of the library refused, short writes and
full disks an error naming the file, ``--save-spec`` staged until the command
succeeds.

The import commands run in a subprocess with a time limit: on the old code a
self-referring annotation never returned.
"""

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from core.cli import main
from core.errors import FormatError, SignRetargetError
from core.review import elan
from core.review.elan import export_reviews, import_reviews, review_items
from core.model.reviews import WordReview, load_reviews
from core.review.session import Session, read_events
from core.review.study import Study

import core

ROOT = Path(core.__file__).resolve().parents[1]   # the checkout whose code is tested
BUDGET_S = 60   # generous for a loaded machine; the fixed import takes well under a second


def cli(*argv, timeout=BUDGET_S, env=None, pre=""):
    """Run ``python -m core ARGV`` (after the shell commands ``pre``); (rc, stdout, stderr)."""
    cmd = " ".join(_q(a) for a in [sys.executable, "-m", "core", *map(str, argv)])
    e = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONDONTWRITEBYTECODE": "1", **(env or {})}
    try:
        p = subprocess.run(["bash", "-c", f"{pre}{cmd}"], capture_output=True, text=True, timeout=timeout,
                           cwd=ROOT, env=e)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{' '.join(map(str, argv))} did not return within {timeout} s (a hang)")
    return p.returncode, p.stdout, p.stderr


def _q(s):
    return "'" + str(s).replace("'", "'\\''") + "'"


@pytest.fixture
def exported(small_library, tmp_path):
    """A library with reviews, its reviews.json bytes, and an .eaf exported from it (text)."""
    store = load_reviews(small_library.folder)
    store.set(WordReview("EYE", "Joe", "needs-work", "anna", note="on the nose", aspects=("contact",)))
    store.set(WordReview("FIGHT", "Joe", "approved", "ben"))
    store.save()
    eaf = export_reviews(tmp_path / "r.eaf", review_items(small_library, store), series=False)
    # a colleague's edit: anna now approves EYE (so a successful import would change reviews.json)
    text = eaf.read_text(encoding="utf-8").replace(">needs-work<", ">approved<")
    return small_library, store.path, store.path.read_bytes(), text


def _import(exported, tmp_path, text, name="bad.eaf"):
    lib, rpath, before, _ = exported
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    rc, out, err = cli("review-import-eaf", f, "--library", lib.folder)
    assert rpath.read_bytes() == before, "a refused import changed reviews.json"
    return rc, out, err, f


def _refused(exported, tmp_path, text, *words):
    rc, out, err, f = _import(exported, tmp_path, text)
    assert rc == 2, (rc, out, err)
    line = err.strip()
    assert "\n" not in line and "Traceback" not in line, err
    assert str(f) in line, line
    for w in words:
        assert w in line, line
    return line


def test_the_edited_export_imports(exported, tmp_path):
    """The control: the unmutated edit is imported (so the refusals below are the mutations')."""
    lib, rpath, before, text = exported
    f = tmp_path / "ok.eaf"
    f.write_text(text, encoding="utf-8")
    rc, out, err = cli("review-import-eaf", f, "--library", lib.folder)
    assert rc == 0, err
    assert load_reviews(lib.folder).get("EYE", "Joe").status == "approved"


def _first_ref(text, tier):
    """(id, ref) of the first REF_ANNOTATION of ``tier`` in the exported text."""
    part = text[text.index(f'TIER_ID="{tier}"'):]
    i = part.index('<REF_ANNOTATION ANNOTATION_ID="')
    head = part[i:part.index(">", i)]
    aid = head.split('ANNOTATION_ID="')[1].split('"')[0]
    ref = head.split('ANNOTATION_REF="')[1].split('"')[0]
    return aid, ref


def test_a_self_reference_is_refused_not_followed_forever(exported, tmp_path):
    text = exported[3]
    aid, ref = _first_ref(text, "status@anna")
    bad = text.replace(f'ANNOTATION_ID="{aid}" ANNOTATION_REF="{ref}"',
                       f'ANNOTATION_ID="{aid}" ANNOTATION_REF="{aid}"')
    _refused(exported, tmp_path, bad, "REF_ANNOTATION", aid, "cycle")


def test_a_cycle_of_references_is_refused(exported, tmp_path):
    text = exported[3]
    a1, r1 = _first_ref(text, "status@anna")
    a2, r2 = _first_ref(text, "note@anna")
    bad = text.replace(f'ANNOTATION_ID="{a1}" ANNOTATION_REF="{r1}"', f'ANNOTATION_ID="{a1}" ANNOTATION_REF="{a2}"')
    bad = bad.replace(f'ANNOTATION_ID="{a2}" ANNOTATION_REF="{r2}"', f'ANNOTATION_ID="{a2}" ANNOTATION_REF="{a1}"')
    _refused(exported, tmp_path, bad, "REF_ANNOTATION", "cycle")


def test_a_chain_longer_than_the_limit_is_refused(exported, tmp_path, monkeypatch):
    """A legal but long chain: followed up to MAX_REF_DEPTH, refused beyond (in process)."""
    text = exported[3]
    aid, ref = _first_ref(text, "status@anna")
    n = elan.MAX_REF_DEPTH + 5
    chain = "".join(f'<ANNOTATION><REF_ANNOTATION ANNOTATION_ID="c{k}" ANNOTATION_REF="{"c%d" % (k - 1) if k else ref}">'
                    f"<ANNOTATION_VALUE>x</ANNOTATION_VALUE></REF_ANNOTATION></ANNOTATION>" for k in range(n))
    bad = text.replace('<TIER TIER_ID="note@anna"', f'<TIER TIER_ID="chain" LINGUISTIC_TYPE_REF="assoc-lt">{chain}'
                       '</TIER><TIER TIER_ID="note@anna"')
    f = tmp_path / "long.eaf"
    f.write_text(bad, encoding="utf-8")
    with pytest.raises(FormatError, match="longer than"):
        import_reviews(f)


@pytest.mark.parametrize("how", ["no TIME_VALUE", "negative", "not a number", "too large"])
def test_a_gloss_time_that_is_missing_or_no_whole_number_in_range_is_refused(exported, tmp_path, how):
    text = exported[3]
    old = 'TIME_SLOT_ID="ts3" TIME_VALUE="400"'
    assert old in text
    new = {"no TIME_VALUE": 'TIME_SLOT_ID="ts3"', "negative": 'TIME_SLOT_ID="ts3" TIME_VALUE="-400"',
           "not a number": 'TIME_SLOT_ID="ts3" TIME_VALUE="4e2"',
           "too large": 'TIME_SLOT_ID="ts3" TIME_VALUE="99999999999"'}[how]
    line = _refused(exported, tmp_path, text.replace(old, new))
    assert "ts3" in line and ("TIME_SLOT" in line or "ALIGNABLE_ANNOTATION" in line), line


@pytest.mark.parametrize("element,attr", [("REF_ANNOTATION", "ANNOTATION_REF"), ("TIER", "TIER_ID"),
                                          ("TIME_SLOT", "TIME_SLOT_ID"), ("ALIGNABLE_ANNOTATION", "TIME_SLOT_REF1"),
                                          ("REF_ANNOTATION", "ANNOTATION_ID"), ("TIER", "LINGUISTIC_TYPE_REF")])
def test_a_missing_required_attribute_is_refused_naming_the_element(exported, tmp_path, element, attr):
    text = exported[3]
    i = text.index(f"<{element} ")
    j = text.index(">", i)
    head = text[i:j]
    k = head.index(f' {attr}="')
    end = head.index('"', k + len(attr) + 3)
    bad = text[:i] + head[:k] + head[end + 1:] + text[j:]
    _refused(exported, tmp_path, bad, element, attr)


@pytest.mark.parametrize("what", ["ANNOTATION_REF", "empty ANNOTATION_REF", "TIME_SLOT_REF2", "PARENT_REF"])
def test_a_reference_to_a_missing_id_is_refused(exported, tmp_path, what):
    text = exported[3]
    if what == "empty ANNOTATION_REF":   # found by the 10,000-input fuzz run (IndexError)
        aid, ref = _first_ref(text, "target")
        bad = text.replace(f'ANNOTATION_ID="{aid}" ANNOTATION_REF="{ref}"', f'ANNOTATION_ID="{aid}" ANNOTATION_REF=""')
        _refused(exported, tmp_path, bad, "REF_ANNOTATION", "ANNOTATION_REF")
        return
    if what == "ANNOTATION_REF":
        aid, ref = _first_ref(text, "target")
        bad = text.replace(f'ANNOTATION_ID="{aid}" ANNOTATION_REF="{ref}"', f'ANNOTATION_ID="{aid}" ANNOTATION_REF="nope"')
    elif what == "TIME_SLOT_REF2":
        bad = text.replace('TIME_SLOT_REF2="ts3"', 'TIME_SLOT_REF2="ts99"')
    else:
        bad = text.replace('PARENT_REF="gloss"', 'PARENT_REF="glosses"', 1)
    assert bad != text
    _refused(exported, tmp_path, bad, "nope" if what == "ANNOTATION_REF" else "ts99" if "TIME" in what else "glosses")


@pytest.mark.parametrize("version", ["1.0", "99.9", "", "abc"])
def test_an_eaf_version_that_is_no_real_elan_version_is_refused(exported, tmp_path, version):
    text = exported[3]
    bad = text.replace('VERSION="2.8" FORMAT="2.8"', f'VERSION="{version}"')
    assert bad != text
    _refused(exported, tmp_path, bad, "ANNOTATION_DOCUMENT", "VERSION")


@pytest.mark.parametrize("version", ["2.7", "3.0"])
def test_the_other_real_versions_still_import(exported, tmp_path, version):
    lib, rpath, _b, text = exported
    f = tmp_path / "v.eaf"
    f.write_text(text.replace('VERSION="2.8" FORMAT="2.8"', f'VERSION="{version}" FORMAT="{version}"'), encoding="utf-8")
    reviews, problems = import_reviews(f)
    assert problems == [] and len(reviews) == 2


def test_a_dtd_is_refused_even_without_external_entities(exported, tmp_path):
    """Safe today for external entities (expat never fetched them); now no DTD at all."""
    text = exported[3]
    bad = '<?xml version="1.0"?><!DOCTYPE ANNOTATION_DOCUMENT [<!ENTITY w "EYE">]>' + text.replace(">EYE<", ">&w;<")
    _refused(exported, tmp_path, bad, "DOCTYPE")


def test_an_external_entity_is_never_resolved(exported, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    text = exported[3]
    bad = (f'<?xml version="1.0"?><!DOCTYPE ANNOTATION_DOCUMENT [<!ENTITY s SYSTEM "{secret.as_uri()}">]>'
           + text.replace(">on the nose<", ">&s;<"))
    line = _refused(exported, tmp_path, bad)
    assert "TOPSECRET" not in line


def test_size_and_depth_limits_are_applied_before_and_while_parsing(exported, tmp_path, monkeypatch):
    text = exported[3]
    f = tmp_path / "big.eaf"
    f.write_text(text, encoding="utf-8")
    monkeypatch.setattr(elan, "MAX_EAF_BYTES", len(text.encode()) - 1)
    with pytest.raises(FormatError, match="too large"):
        import_reviews(f)
    monkeypatch.undo()
    deep = text.replace("<ANNOTATION_VALUE>on the nose</ANNOTATION_VALUE>",
                        "<ANNOTATION_VALUE>on the nose" + "<x>" * 200 + "</x>" * 200 + "</ANNOTATION_VALUE>")
    f.write_text(deep, encoding="utf-8")
    with pytest.raises(FormatError, match="nested deeper"):
        import_reviews(f)


def test_an_import_never_writes_a_reviews_json_the_app_cannot_read(exported, tmp_path):
    """An emptied target annotation made the old import write target "" (schema: minLength 1)."""
    lib, rpath, _before, text = exported
    aid, _ref = _first_ref(text, "target")
    i = text.index(f'ANNOTATION_ID="{aid}"')
    j = text.index("<ANNOTATION_VALUE>", i) + len("<ANNOTATION_VALUE>")
    k = text.index("</ANNOTATION_VALUE>", j)
    f = tmp_path / "empty-target.eaf"
    f.write_text(text[:j] + text[k:], encoding="utf-8")
    rc, _out, err = cli("review-import-eaf", f, "--library", lib.folder)
    assert rc in (0, 2), err
    load_reviews(lib.folder)   # readable by the app's reader, whatever the import did
    if rc == 0:
        assert "target" in err   # the skipped annotation is reported


def test_the_store_validates_before_it_writes(small_library):
    store = load_reviews(small_library.folder)
    store.set(WordReview("EYE", "Joe", "approved", "anna"))
    store.save()
    before = store.path.read_bytes()
    store.reviews[("", "joe")] = WordReview("", "Joe", "approved", "anna")
    with pytest.raises(FormatError, match="reviews"):
        store.save()
    assert store.path.read_bytes() == before


# ---- issue 27 item 4: what a study or a reviews.json names is contained -----------------------
@pytest.mark.parametrize("target", ["/etc/passwd", "../outside/X.character.json"])
def test_a_study_target_outside_its_folder_is_refused(tmp_path, target):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "X.character.json").write_text("{}")
    spec = tmp_path / "studies" / "study.json"
    spec.parent.mkdir()
    spec.write_text(json.dumps({"words": ["EYE"], "targets": ["Lisa", target], "conditions": ["direct"]}))
    out = tmp_path / "studies" / "n.review.jsonl"
    rc, _o, err = cli("review-study", "new", "--spec", spec, "--reviewer", "anna", "-o", out)
    assert rc == 2, err
    assert str(spec) in err and "targets[1]" in err and err.strip().count("\n") == 0
    assert not out.exists()


def test_a_session_header_naming_a_target_outside_is_not_used(tmp_path):
    st = Study(words=["EYE"], targets=["Lisa"], conditions=["direct"])
    s = Session.create(tmp_path / "a.review.jsonl", st, "anna")
    line = s.path.read_text().replace('"targets": ["Lisa"]', '"targets": ["/etc/passwd"]')
    s.path.write_text(line)
    header, _a, _e, rec = read_events(s.path)
    assert header is None and "targets[0]" in rec.summary()
    with pytest.raises(FormatError):
        Session.open(s.path)


def test_a_character_file_beside_the_study_is_still_a_target(tmp_path):
    import shutil
    from core.io.resources import characters_dir
    shutil.copy(next(characters_dir().glob("*.character.json")), tmp_path / "mine.character.json")
    spec = tmp_path / "study.json"
    spec.write_text(json.dumps({"words": ["EYE"], "targets": ["mine.character.json"], "conditions": ["direct"]}))
    assert Study.load(spec).targets == ["mine.character.json"]


def test_a_reviews_json_linking_out_of_the_library_is_refused(small_library, tmp_path):
    elsewhere = tmp_path / "elsewhere.json"
    elsewhere.write_text(json.dumps({"format": "signretarget-reviews", "version": 1, "reviews": []}))
    link = small_library.folder / "reviews.json"
    link.symlink_to(elsewhere)
    rc, _o, err = cli("review-word", "--library", small_library.folder)
    assert rc == 2 and "reviews.json" in err and "outside" in err, err
    with pytest.raises(FormatError, match="outside"):
        load_reviews(small_library.folder)
    assert link.is_symlink() and elsewhere.read_text().startswith("{")


# ---- issue 27 item 5: short writes, full disks ------------------------------------------------
def test_review_study_new_under_a_file_size_limit_fails_naming_the_file(tmp_path):
    out = tmp_path / "n.review.jsonl"
    rc, _o, err = cli("review-study", "new", "--reviewer", "anna", "-o", out, pre="ulimit -f 1; ")
    assert rc == 2, err
    assert str(out) in err and err.strip().count("\n") == 0, err
    assert not out.exists() or out.stat().st_size == 0


class _FileSizeLimit:
    """RLIMIT_FSIZE lowered in this process for a moment (Python ignores SIGXFSZ: writes fail
    with EFBIG after a short write)."""

    def __init__(self, n):
        self.n = n

    def __enter__(self):
        self.old = resource.getrlimit(resource.RLIMIT_FSIZE)
        resource.setrlimit(resource.RLIMIT_FSIZE, (self.n, self.old[1]))

    def __exit__(self, *exc):
        resource.setrlimit(resource.RLIMIT_FSIZE, self.old)


def test_an_answer_that_cannot_be_written_whole_is_an_error_and_not_recorded(tmp_path):
    from core.io.atomic import WriteError
    st = Study(words=["EYE", "FIGHT", "HUMAN"], targets=["Lisa"], conditions=["direct", "retargeted"])
    s = Session.create(tmp_path / "a.review.jsonl", st, "anna")
    t = s.next_trial()
    size = s.path.stat().st_size
    with _FileSizeLimit(size + 20), pytest.raises(WriteError) as ei:
        s.answer(t, "recognised", comment="x" * 200)
    e = ei.value
    assert isinstance(e, OSError) and isinstance(e, SignRetargetError)   # the trial window catches OSError
    assert str(s.path) in str(e) and e.filename == str(s.path)
    assert s.path.stat().st_size == size, "a partial line stayed in the session file"
    assert s.next_trial() == t and s.done == 0
    a = s.answer(t, "recognised")   # the reviewer answers again once the disk has room
    assert read_events(s.path)[1] == [a]


def test_a_full_disk_is_an_error_naming_the_file(tmp_path):
    from core.io.atomic import WriteError
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    st = Study(words=["EYE"], targets=["Lisa"], conditions=["direct"])
    s = Session.create(tmp_path / "a.review.jsonl", st, "anna")
    s.path = Path("/dev/full")
    with pytest.raises(WriteError, match="/dev/full"):
        s.answer(s.next_trial(), "unsure")
    assert s.done == 0


# ---- issue 27 item 9: a failed review-study new leaves the spec as it was -----------------------
def test_a_failed_review_study_new_does_not_rewrite_the_spec(small_library, tmp_path, capsys):
    spec = tmp_path / "study.json"
    spec.write_text('{"words": ["EYE"], "targets": ["Lisa"], "conditions": ["direct"]}\n')
    before = spec.read_bytes()
    taken = tmp_path / "taken.review.jsonl"
    taken.write_text("not empty\n")
    rc = main(["review-study", "new", "--library", str(small_library.folder), "--targets", "Jali",
               "--reviewer", "ben", "-o", str(taken), "--save-spec", str(spec)])
    assert rc == 2
    assert spec.read_bytes() == before and taken.read_text() == "not empty\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib", "study.json", "taken.review.jsonl"]
    # and the same command to a free file writes both
    rc = main(["review-study", "new", "--library", str(small_library.folder), "--targets", "Jali",
               "--reviewer", "ben", "-o", str(tmp_path / "ben.review.jsonl"), "--save-spec", str(spec)])
    assert rc == 0 and Study.load(spec).targets == ["Jali"]
