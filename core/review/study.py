"""A blind recognition study: which words, on which characters, in which conditions.

As in the paper's Tables 1 and 2: viewers watch a sign played on a target
character and say whether they recognise it.  A trial is one (word, target,
condition) triple; the conditions are

* ``direct`` -- the joint angles copied onto the target (the paper's "before
  retargeting"),
* ``retargeted`` -- the clip retargeted to the target ("after"),
* ``standard`` -- the standard clip on the library's own character (once per
  word, a control; its ``target`` is the library's character).

Each reviewer sees every trial once, in an order drawn from the study seed and
the reviewer id (reproducible, different per reviewer), rearranged so that the
same word never plays twice in a row where that can be avoided.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..model.clip import CONTACT_CLASSES, now_iso
from ..errors import SignRetargetError

CONDITIONS = ("direct", "retargeted", "standard")
SELECTIONS = ("all", "sample", "class")
_NAMES = {"type": "array", "items": {"type": "string", "minLength": 1}}
#: JSON schema of a study (a ``--save-spec`` file, and the ``study`` of a session header)
SCHEMA = {
    "type": "object", "required": ["words", "targets", "conditions"],
    "properties": {"words": {**_NAMES, "minItems": 1}, "targets": _NAMES,
                   "conditions": {"type": "array", "minItems": 1, "items": {"enum": list(CONDITIONS)}},
                   "seed": {"type": "integer"}, "library": {"type": "string"}, "source": {"type": "string"},
                   "selection": {"type": "object"}, "name": {"type": "string"}, "created": {"type": "string"},
                   "id": {"type": "string"}}}


@dataclass(frozen=True)
class Trial:
    """One stimulus: ``word`` played on ``target`` in ``condition``."""

    word: str
    target: str
    condition: str

    @property
    def id(self) -> str:
        """Stable id, the same in every reviewer's session of a study."""
        return f"{self.word}|{self.target}|{self.condition}"

    def to_dict(self) -> dict:
        return {"id": self.id, "word": self.word, "target": self.target, "condition": self.condition}

    @classmethod
    def from_dict(cls, d) -> "Trial":
        return cls(str(d["word"]), str(d["target"]), str(d["condition"]))


@dataclass
class Study:
    """A resolved study: the word list is fixed when the study is made.

    ``library`` is the library folder (``""``: the bundled library) and
    ``source`` its character; ``selection`` records how the words were chosen.
    """

    words: list
    targets: list
    conditions: list
    seed: int = 0
    library: str = ""
    source: str = "Joe"
    selection: dict = field(default_factory=lambda: {"mode": "all"})
    name: str = ""
    created: str = ""

    def __post_init__(self):
        bad = [c for c in self.conditions if c not in CONDITIONS]
        if bad:
            raise SignRetargetError(f"unknown condition {bad[0]!r} (known: {', '.join(CONDITIONS)})")
        if not self.words:
            raise SignRetargetError("the study has no words")
        if not self.conditions:
            raise SignRetargetError("the study has no conditions")
        if not self.targets and any(c != "standard" for c in self.conditions):
            raise SignRetargetError("the study has no target characters")

    @property
    def id(self) -> str:
        """Content hash of what is shown: sessions with the same id belong to one study."""
        key = json.dumps([self.source, self.words, self.targets, sorted(self.conditions), self.seed],
                         ensure_ascii=False)
        return hashlib.sha1(key.encode("utf-8")).hexdigest()[:12]

    def trials(self) -> list:
        """Every trial of the study, in a canonical (not the viewing) order."""
        out = []
        for w in self.words:
            if "standard" in self.conditions:
                out.append(Trial(w, self.source, "standard"))
            for t in self.targets:
                out += [Trial(w, t, c) for c in self.conditions if c != "standard"]
        return out

    def order(self, reviewer: str) -> list:
        """The trials in the blind order of ``reviewer`` (seeded by study seed and reviewer)."""
        trials = self.trials()
        random.Random(f"{self.seed}:{reviewer}").shuffle(trials)
        return spread_words(trials)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["id"] = self.id
        return d

    @classmethod
    def load(cls, path) -> "Study":
        """A study file (``--save-spec``), read and checked through :mod:`core.io`."""
        from .. import io
        from ..errors import FormatError
        d = io.load_json(path, "study file", schema=SCHEMA)
        try:
            study = cls.from_dict(d)
        except FormatError:
            raise
        except SignRetargetError as e:   # no words, no targets: the file's fault, one line naming it
            raise FormatError(f"study file: {e}", path) from None
        check_targets(study.targets, path, "study file")
        return study

    @classmethod
    def from_dict(cls, d) -> "Study":
        return cls(words=[str(w) for w in d["words"]], targets=[str(t) for t in d["targets"]],
                   conditions=[str(c) for c in d["conditions"]], seed=int(d.get("seed", 0)),
                   library=str(d.get("library", "")), source=str(d.get("source", "Joe")),
                   selection=dict(d.get("selection") or {"mode": "all"}), name=str(d.get("name", "")),
                   created=str(d.get("created", "")))


#: file names that make a study's target a character file rather than a bundled name
TARGET_SUFFIXES = (".character.json", ".bvh")


def check_targets(targets, path, what: str = "study file", prefix: str = "") -> None:
    """Check the target characters a study file (a spec, a session header) names.

    A target is a bundled character's name, or a character file
    (``*.character.json``, ``*.bvh``) named relative to the file and inside its
    folder -- contained like library entries (:func:`core.io.contained_file`):
    no absolute path, no ``..``, symlinks followed and kept inside, a regular
    file that exists.  Anything else raises a one-line FormatError naming
    ``path`` and the field (``targets[k]``); nothing is opened.
    """
    from .. import io
    from ..model.characters import bundled_names
    names = {n.lower() for n in bundled_names()}
    base = Path(path).parent
    for k, t in enumerate(targets):
        t = str(t)
        if t.lower() in names:
            continue
        where = f"{prefix}targets[{k}]"
        shown = repr(t[:80])
        if os.path.isabs(t) or ".." in Path(t).parts or t.startswith("~"):
            io.fail(path, what, where, f"{shown} points outside the folder of the file (a target is a "
                                       "bundled character or a character file beside it)")
        if not t.lower().endswith(TARGET_SUFFIXES):
            io.fail(path, what, where, f"no bundled character named {shown} (bundled: "
                                       f"{', '.join(sorted(bundled_names()))}) and not a character file")
        io.contained_file(t, base, [base], path, what, where, must_exist=True)


def spread_words(trials: list) -> list:
    """Reorder so no word plays twice in a row where another word can go between."""
    out = list(trials)
    for i in range(1, len(out)):
        if out[i].word != out[i - 1].word:
            continue
        for j in range(i + 1, len(out)):
            if out[j].word != out[i - 1].word:
                out[i], out[j] = out[j], out[i]
                break
    return out


def select_words(library, mode: str = "all", n: int = 10, classes=(), seed: int = 0) -> list:
    """Glosses of ``library`` chosen by ``mode``.

    ``all``: every word; ``sample``: ``n`` words drawn with ``seed`` (in library
    order); ``class``: the words whose contact class is in ``classes``, then a
    sample of ``n`` of them when ``n`` is smaller than their number.
    """
    if mode not in SELECTIONS:
        raise SignRetargetError(f"unknown word selection {mode!r} (known: {', '.join(SELECTIONS)})")
    entries = list(library.entries)
    if mode == "class":
        bad = [c for c in classes if c not in CONTACT_CLASSES]
        if bad or not classes:
            raise SignRetargetError(f"choose contact classes from {', '.join(CONTACT_CLASSES)}")
        entries = [e for e in entries if e.contact_class in classes]
    if mode == "sample" or (mode == "class" and n and n < len(entries)):
        if n < 1:
            raise SignRetargetError("a sample needs at least one word")
        keep = set(random.Random(seed).sample(range(len(entries)), min(n, len(entries))))
        entries = [e for k, e in enumerate(entries) if k in keep]
    if not entries:
        raise SignRetargetError("no word of the library matches the selection")
    return [e.gloss for e in entries]


def make_study(library, targets, conditions=("direct", "retargeted"), mode="all", n=10,
               classes=(), seed=0, name="", library_path="") -> Study:
    """A study on ``library`` (a :class:`core.model.library.Library`); see :func:`select_words`."""
    words = select_words(library, mode, n, classes, seed)
    sel = {"mode": mode}
    if mode != "all":
        sel["n"] = n
    if mode == "class":
        sel["classes"] = list(classes)
    return Study(words=words, targets=[str(t) for t in targets], conditions=list(conditions), seed=seed,
                 library=str(library_path), source=library.character, selection=sel,
                 name=name or f"{library.name} recognition study", created=now_iso())
