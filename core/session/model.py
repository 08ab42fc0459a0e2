"""The :class:`Session`: one object that says what is open, with change events.

Like napari's ``ViewerModel``, it holds state only; what shows it (the window, its panels)
subscribes to its events and what changes it (the controllers) calls its methods.  It
never computes: results are computed elsewhere (the window's worker for a whole clip, the
editing updater for an edit) and handed in with :meth:`Session.set_result`, so whoever
listens to ``result_changed`` sees every result, however it was computed.

Events (each an :class:`core.session.events.Event`, called on the changing thread):

``clip_opened(clip)``
    another word, file or take is open (its clip, source and gloss are set; the result is
    cleared first, with its own ``result_changed``)
``clip_changed(clip)``
    the clip on show changed in place of the open one (an edit, a save giving it a path)
``document_changed(document)``
    the editable document of the open clip (a :class:`core.editing.Document`) or ``None``
``source_changed(character)`` / ``target_changed(character)``
    the character the clip plays on / the character it is retargeted onto
``result_changed(result, how)``
    the latest retargeted result (a ``core.retarget`` result) or ``None`` (cleared);
    ``how`` is :data:`RESULT_WHOLE` or :data:`RESULT_INCREMENTAL` (``""`` when cleared)
``library_changed(library)`` / ``reviews_changed(store)``
    the open library (a :class:`core.model.library.Library` or ``None``) / its word
    reviews (a :class:`core.model.reviews.ReviewStore` or ``None``)
"""

from __future__ import annotations

from pathlib import Path

from .events import Event

#: how a result was computed: the whole clip, or only the frames an edit can change
RESULT_WHOLE = "whole"
RESULT_INCREMENTAL = "incremental"

EVENTS = ("clip_opened", "clip_changed", "document_changed", "source_changed", "target_changed",
          "result_changed", "library_changed", "reviews_changed")


class Session:
    """What the app has open.  Read the attributes, change them only with the methods (they
    emit the events); the events themselves cannot be replaced.

    Parameters
    ----------
    source : Character, optional
        The character a clip plays on until one is open (the app passes the standard one).
    """

    def __init__(self, source=None):
        self.clip = None          # the clip on show (a copy safe to hand to a worker)
        self.gloss = ""           # the library word it was opened from, if any
        self.document = None
        self.source = source
        self.target = None
        self.target_spec = ""     # the name or file the target was chosen by
        self.result = None
        self.result_how = ""
        self.library = None
        self.reviews = None
        for name in EVENTS:
            setattr(self, name, Event(name))

    def __setattr__(self, name, value):
        if name in EVENTS and name in self.__dict__:
            raise AttributeError(f"Session.{name} is an event; connect to it")
        object.__setattr__(self, name, value)

    # ---- the open clip -----------------------------------------------------------
    def open_clip(self, clip, source=None, gloss: str = "") -> None:
        """Open ``clip`` on ``source`` (default: the current source); ``gloss``: the
        library word it came from.  Clears the result of the previous clip."""
        self.clear_result()
        if source is not None and source is not self.source:
            self.source = source
            self.source_changed.emit(source)
        self.clip, self.gloss = clip, gloss
        self.clip_opened.emit(clip)

    def edit_clip(self, clip) -> None:
        """The open clip, edited: ``clip`` is on show now (the same word, file or take)."""
        self.clip = clip
        self.clip_changed.emit(clip)

    def set_clip_path(self, path) -> None:
        """The open clip was saved as ``path``."""
        if self.clip is not None:
            self.clip.path = str(path)
            self.clip_changed.emit(self.clip)

    def set_document(self, document) -> None:
        self.document = document
        self.document_changed.emit(document)

    def set_source(self, character) -> None:
        """The open clip plays on ``character`` now (e.g. its sensitive points were edited)."""
        self.source = character
        self.source_changed.emit(character)

    def word(self) -> str:
        """The open clip's word in the open library (its gloss there), or ``""``."""
        if self.library is None or self.clip is None or not self.clip.gloss:
            return ""
        try:
            return self.library.entry(self.clip.gloss).gloss
        except KeyError:
            return ""

    def in_library(self) -> str:
        """The open library's folder if the open clip's file lies in it, else ``""``."""
        clip, lib = self.clip, self.library
        if clip is None or not clip.path or lib is None:
            return ""
        return str(lib.folder) if Path(clip.path).parent == Path(lib.folder) else ""

    # ---- target and result ----------------------------------------------------------
    def set_target(self, character, spec: str = "") -> None:
        """Retarget onto ``character`` (chosen as ``spec``); the result is cleared only by
        whoever starts the next retargeting."""
        self.target, self.target_spec = character, str(spec or (character.name if character else ""))
        self.target_changed.emit(character)

    def set_result(self, result, how: str = RESULT_WHOLE) -> None:
        """The latest retargeted result of the open clip on the target."""
        if how not in (RESULT_WHOLE, RESULT_INCREMENTAL):
            raise ValueError(f"unknown result kind {how!r}")
        self.result, self.result_how = result, how
        self.result_changed.emit(result, how)

    def clear_result(self) -> None:
        """No result (a new clip, target or length is being retargeted)."""
        if self.result is None and not self.result_how:
            return
        self.result, self.result_how = None, ""
        self.result_changed.emit(None, "")

    # ---- library and reviews ----------------------------------------------------------
    def set_library(self, library) -> None:
        """Open ``library`` (or ``None``); its reviews are set by whoever loads them."""
        self.library = library
        self.library_changed.emit(library)

    def set_reviews(self, store) -> None:
        self.reviews = store
        self.reviews_changed.emit(store)

    def __repr__(self) -> str:
        name = lambda x: getattr(x, "name", None)   # noqa: E731
        return (f"Session(clip={getattr(self.clip, 'gloss', None)!r}, source={name(self.source)!r}, "
                f"target={name(self.target)!r}, result={'yes' if self.result is not None else 'no'}, "
                f"library={name(self.library)!r})")
