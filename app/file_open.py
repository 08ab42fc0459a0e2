"""File > Open off the GUI thread: what a file holds, read and made ready to show.

:func:`read_file` is the job the window runs in its opening worker
(:class:`app.word_open.WordOpener`) for a clip (``.sgclip``), a BVH file or a library
folder, through the format registry :mod:`core.formats`: it reads and validates the
file, imports a BVH's motion onto its own skeleton, prepares the body of the clip's
character and computes the poses of the whole clip on it and of its direct copy on the
target (the forward kinematics of a long motion-capture take costs seconds), reporting
the fraction done. The window then shows the result in one step. :class:`OpenProgress`
is the status-bar progress bar with its Cancel button, shown only when a read takes
longer than :data:`SHOW_AFTER_MS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import QHBoxLayout, QProgressBar, QToolButton, QWidget

from core import formats
from core.errors import FormatError
from core.io.progress import part, report
from core.model.characters import STANDARD, get_character
from core.retarget import direct

from .character_actor import load_prepared, prepared_body
from .progress import advance
from .viewport import Motion, motion
from .worker_priority import lower_this_thread

#: the progress bar and its Cancel button appear when a read takes longer than this
SHOW_AFTER_MS = 300
#: share of a clip's progress taken by reading it; the poses take the rest
READ_SHARE = 0.8


@dataclass(eq=False)
class FileRequest:
    """One File > Open request: the ``path``, its ``kind`` (the name of its format in
    :mod:`core.formats`: ``"library"``, ``"bvh"``, ``"clip"`` ...; ``"unknown"``: none reads
    it, which reading it says) and whether the library's first word is to be opened after
    it (``first_word``)."""

    path: Path
    kind: str
    first_word: bool = False

    @classmethod
    def of(cls, path, first_word: bool = False) -> "FileRequest":
        p = Path(path)
        try:
            kind = formats.format_for(p).name
        except FormatError:   # read_file says what is wrong with it, off the GUI thread
            kind = "unknown"
        return cls(p, kind, first_word)

    @property
    def name(self) -> str:
        """What the status bar calls it: the file's or the library folder's name."""
        p = self.path.parent if self.kind == "library" and self.path.is_file() else self.path
        return p.name or str(p)


@dataclass
class Shown:
    """A clip's poses made ready off the GUI thread: the source pane's (on the clip's
    character), and the direct copy with its poses on ``target`` (None: no target)."""

    source: Motion
    target: object
    direct: object = None
    direct_poses: Motion | None = None


@dataclass
class OpenedFile:
    """What :func:`read_file` read: a ``library``, or a ``clip`` with the ``character`` it
    plays on (None: its character could not be loaded; the window says so and plays it
    on the standard one), a BVH import's ``report`` and its poses (``shown``)."""

    library: object = None
    clip: object = None
    character: object = None
    report: dict | None = None
    shown: Shown | None = None


def read_file(request: FileRequest, target, progress=None) -> OpenedFile:
    """Read what ``request`` names and make it ready to show with ``target`` as the
    target character (thread-safe; at background priority).

    ``progress``: called with the fraction done (0..1), see :mod:`core.io.progress`;
    what it raises (:class:`core.errors.Cancelled`) propagates.  Raises
    :class:`core.errors.FormatError` for a malformed file.
    """
    lower_this_thread()
    if request.kind == "library":
        return OpenedFile(library=formats.load_library(request.path, progress=progress))
    reading = part(progress, 0.0, READ_SHARE)
    clip, character, bvh_report = formats.load_motion(request.path, progress=reading)
    if character is not None:   # recorded on its own skeleton (a BVH file)
        prepared_body(character)
    else:
        try:
            character = load_prepared(clip.character or STANDARD)
        except Exception:  # noqa: BLE001 - the window plays it on the standard character
            character = None
    shown = shown_poses(clip, character or get_character(STANDARD), target,
                        part(progress, READ_SHARE, 1.0))
    return OpenedFile(clip=clip, character=character, report=bvh_report, shown=shown)


def shown_poses(clip, source, target, progress=None) -> Shown:
    """The poses of ``clip`` on ``source`` and of its direct copy on ``target``."""
    shown = Shown(motion(source, clip.dof, clip.root), target)
    report(progress, 0.5)
    if target is not None:
        shown.direct = direct(clip, target)
        shown.direct_poses = motion(target, shown.direct.dof, shown.direct.root)
    report(progress, 1.0)
    return shown


def dropped_path(mime) -> Path | None:
    """The first local file or folder of a drag's ``QMimeData``, or None."""
    for url in mime.urls() if mime.hasUrls() else ():
        if url.isLocalFile():
            return Path(url.toLocalFile())
    return None


def imported_message(name: str, opened: OpenedFile) -> str:
    """The status-bar line after a BVH file is shown: its name and the unit used."""
    unit = opened.report.get("units") if isinstance(opened.report, dict) else None
    return f"Imported {name}" + (f" (units: {unit})" if unit else "")


class OpenProgress(QWidget):
    """A progress bar and a Cancel button for the status bar, shown while a word or file
    is read once that took :data:`SHOW_AFTER_MS` (a quick read shows nothing); the bar is
    a busy indicator until a fraction comes (a word reports none).  ``cancelled`` is
    emitted when the button is pressed."""

    cancelled = Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("openProgress")
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.bar = QProgressBar(self, objectName="openProgressBar")
        self.bar.setMaximumWidth(160)
        self.button = QToolButton(self, objectName="openCancel", text="Cancel")
        self.button.setToolTip("Stop reading the file; what is open now stays as it is")
        self.button.clicked.connect(self.cancelled)
        lay.addWidget(self.bar)
        lay.addWidget(self.button)
        self._timer = QTimer(self, singleShot=True)
        self._timer.timeout.connect(self.show)
        self.hide()

    def begin(self) -> None:
        """A read starts: show the bar if it is still running after :data:`SHOW_AFTER_MS`."""
        self.bar.setRange(0, 0)
        self._timer.start(SHOW_AFTER_MS)

    def set_fraction(self, fraction: float) -> None:
        """The fraction done (0..1): the bar shows it from now on."""
        if self.bar.maximum() == 0:
            self.bar.setRange(0, 1000)
            self.bar.setValue(0)
        advance(self.bar, 1000 * fraction)

    def end(self) -> None:
        """The read is over (shown, failed or cancelled)."""
        self._timer.stop()
        self.hide()
