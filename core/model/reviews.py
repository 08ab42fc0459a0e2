"""Word reviews of a library (``reviews.json``), beside it or in the user's data folder.

A review says, for one word of a library on one target character, whether an
expert approved it or found it needs work, who said so and when, a free note
and the aspects at fault.  ``target`` is the name of the character the word
was judged on: the library's own character for the standard clip, a target's
name for the clip retargeted to it.

File format ``signretarget-reviews`` version 1 (``docs/review.md``)::

    {"format": "signretarget-reviews", "version": 1,
     "reviews": [{"gloss": "EYE", "target": "Lisa", "status": "needs-work",
                  "reviewer": "anna", "date": "2026-12-15T03:40:00+00:00",
                  "note": "index lands on the nose", "aspects": ["contact"]}, ...]}

Where the file lives (:func:`reviews_file`): in the library folder when the user
may write there; for the bundled library (the installed resources are never
written) and any read-only library, in the user's data folder
(:func:`core.io.userdata.user_data_dir`), ``reviews/<library>/reviews.json``.
A read-only library may ship its own ``reviews.json``: it is read until the
first review is saved, which writes the user's copy.

Saved atomically (:func:`core.io.atomic.write_json_atomic`); read and validated
through :mod:`core.io` with :data:`SCHEMA`, any fault a one-line
:class:`core.errors.FormatError`.
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from .. import io
from ..io.atomic import write_json_atomic
from ..io.resources import library_dir
from ..io.userdata import is_writable, user_data_dir
from .clip import now_iso

FORMAT = "signretarget-reviews"
VERSION = 1
FILE = "reviews.json"
WHAT = "reviews file"
STATUSES = ("unreviewed", "approved", "needs-work")
ASPECTS = ("contact", "handshape", "orientation", "location", "movement", "non-manual")

SCHEMA = {
    "type": "object",
    "required": ["format", "version", "reviews"],
    "properties": {
        "format": {"const": FORMAT},
        "version": {"type": "integer", "minimum": 1, "maximum": VERSION},
        "reviews": {"type": "array", "items": {
            "type": "object", "required": ["gloss", "target", "status"],
            "properties": {
                "gloss": {"type": "string", "minLength": 1},
                "target": {"type": "string", "minLength": 1},
                "status": {"enum": list(STATUSES)},
                "reviewer": {"type": "string"}, "date": {"type": "string"},
                "note": {"type": "string"},
                "aspects": {"type": "array", "items": {"enum": list(ASPECTS)}, "uniqueItems": True},
                "carried_from": {"type": "string"}}}}},
}


@dataclass(frozen=True)
class WordReview:
    """The review of word ``gloss`` on character ``target``.

    ``aspects`` is a tuple of names from :data:`ASPECTS` (in that order);
    ``date`` an ISO 8601 UTC time stamp; ``carried_from`` the library folder a
    batch copied the review from (empty when made here).
    """

    gloss: str
    target: str
    status: str = "unreviewed"
    reviewer: str = ""
    date: str = ""
    note: str = ""
    aspects: tuple = ()
    carried_from: str = ""

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"review status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        bad = [a for a in self.aspects if a not in ASPECTS]
        if bad:
            raise ValueError(f"unknown review aspect {bad[0]!r} (known: {', '.join(ASPECTS)})")
        object.__setattr__(self, "aspects", tuple(a for a in ASPECTS if a in self.aspects))

    @property
    def key(self) -> tuple:
        return (self.gloss.lower(), self.target.lower())

    def to_dict(self) -> dict:
        d = {"gloss": self.gloss, "target": self.target, "status": self.status,
             "reviewer": self.reviewer, "date": self.date, "note": self.note,
             "aspects": list(self.aspects)}
        if self.carried_from:
            d["carried_from"] = self.carried_from
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "WordReview":
        return cls(gloss=d["gloss"], target=d["target"], status=d["status"],
                   reviewer=d.get("reviewer", ""), date=d.get("date", ""), note=d.get("note", ""),
                   aspects=tuple(d.get("aspects", ())), carried_from=d.get("carried_from", ""))


def _library_key(folder: Path) -> str:
    """The user-data subfolder name of a library that cannot hold its reviews: ``bundled``
    for the bundled library (stable across reinstalls), else the folder's name and a
    hash of its absolute path."""
    folder = folder.resolve()
    if folder == library_dir().resolve():
        return "bundled"
    name = re.sub(r"[^A-Za-z0-9._-]+", "_", folder.name)[:60] or "library"
    return f"{name}-{hashlib.sha1(str(folder).encode()).hexdigest()[:10]}"


def reviews_file(folder) -> Path:
    """Where the reviews of library ``folder`` are saved: ``folder/reviews.json`` when
    the folder is writable, else ``<user data>/reviews/<key>/reviews.json``."""
    folder = Path(folder)
    if is_writable(folder):
        return folder / FILE
    return user_data_dir() / "reviews" / _library_key(folder) / FILE


@dataclass
class ReviewStore:
    """All reviews of one library folder, keyed by (gloss, target), case-insensitive."""

    folder: Path
    reviews: dict = field(default_factory=dict)

    @property
    def path(self) -> Path:
        """The file :meth:`save` writes (:func:`reviews_file`)."""
        return reviews_file(self.folder)

    def get(self, gloss: str, target: str) -> WordReview:
        """The review of ``gloss`` on ``target``; an unreviewed one when there is none."""
        return self.reviews.get((gloss.lower(), target.lower())) or WordReview(gloss, target)

    def set(self, review: WordReview, stamp: bool = True) -> WordReview:
        """Store ``review`` (dated now when ``stamp``); an ``unreviewed`` one removes the entry."""
        if stamp:
            review = replace(review, date=now_iso(), carried_from="")
        if review.status == "unreviewed" and not review.note and not review.aspects:
            self.reviews.pop(review.key, None)
        else:
            self.reviews[review.key] = review
        return review

    def status(self, gloss: str, target: str | None = None) -> str:
        """Status of ``gloss`` on ``target``; with ``target=None`` over every target:
        ``needs-work`` if any says so, else ``approved`` if any approves, else ``unreviewed``."""
        if target is not None:
            return self.get(gloss, target).status
        found = {r.status for k, r in self.reviews.items() if k[0] == gloss.lower()}
        for s in ("needs-work", "approved"):
            if s in found:
                return s
        return "unreviewed"

    def all(self) -> list:
        return sorted(self.reviews.values(), key=lambda r: r.key)

    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": VERSION, "reviews": [r.to_dict() for r in self.all()]}

    def check(self) -> dict:
        """The document :meth:`save` writes, validated against :data:`SCHEMA` (FormatError naming
        :attr:`path` when it could not be read back)."""
        return io.check(self.to_dict(), SCHEMA, self.path, WHAT)

    def save(self) -> Path:
        """Write ``reviews.json`` atomically (its folder made when missing); returns its path.

        The document is validated against :data:`SCHEMA` -- the schema
        :func:`load_reviews` reads with -- before anything is written: a store
        that could not be read back raises :class:`core.errors.FormatError` and
        the file on disk stays as it was.
        """
        path = self.path
        doc = self.check()
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(path, doc)
        return path


def load_reviews(folder) -> ReviewStore:
    """The reviews of library ``folder`` (``folder`` may also be its index file): read
    from :func:`reviews_file`, else from a ``reviews.json`` the library ships; an
    empty store when there is neither."""
    folder = Path(folder)
    if folder.is_file():
        folder = folder.parent
    path = next((p for p in (reviews_file(folder), folder / FILE) if os.path.lexists(p)), None)
    if path is None:
        return ReviewStore(folder)
    # contained like library.json: a reviews.json that is (or links to) something outside the
    # library's folder -- or outside the user's reviews folder -- is refused, never followed
    base = path.parent
    io.contained_file(FILE, base, [base], path, WHAT)
    d = io.load_json(path, WHAT, schema=SCHEMA)
    store = ReviewStore(folder)
    for r in d["reviews"]:
        store.set(WordReview.from_dict(r), stamp=False)
    return store


def carry_reviews(source_folder, out_folder, target: str) -> int:
    """Copy the reviews made on ``target`` in library ``source_folder`` into the library
    ``out_folder`` (a batch's output for that target); returns how many were copied.

    The copies keep reviewer, date, note and aspects and name the source library
    in ``carried_from``; reviews already in ``out_folder`` are kept unless a carried
    review of the same word and target replaces them.
    """
    src = load_reviews(source_folder)
    picked = [r for r in src.all() if r.target.lower() == target.lower()]
    if not picked:
        return 0
    out = load_reviews(out_folder)
    for r in picked:
        out.set(replace(r, carried_from=r.carried_from or str(Path(source_folder))), stamp=False)
    out.save()
    return len(picked)
