"""The document being edited: a clip with its character, pins and retargeting settings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.clip import Clip
from .stack import CommandStack


@dataclass
class Document:
    """A clip open for editing.

    Attributes
    ----------
    clip : Clip
        The motion (``clip.pins`` are its contact pins).  Commands replace
        ``clip.dof`` in place or by a new array; nothing else holds it.
    character : Character
        The character the clip plays on; its limits clamp every edit, and its
        sensitive points and user points are edited by the point commands (a
        private copy: bundled characters are shared and never modified).
    settings : dict
        Retargeting settings (``core.retarget.RetargetSettings`` fields) saved
        with the document's retargeted version.
    path : str
        Where the clip was loaded from or last saved ("" for a new one).
    library : str
        The library folder the clip belongs to ("" when it is a single file).
    extra_points : list of ExtraPoint
        The character's user points (the same list as ``character.extra_points``;
        given here, they replace the character's).
    """

    clip: Clip
    character: object
    settings: dict = field(default_factory=dict)
    path: str = ""
    library: str = ""
    extra_points: list = field(default_factory=list)
    stack: CommandStack = field(init=False, repr=False)
    character_modified: bool = False

    def __post_init__(self):
        self.character = self.character.copy()
        if self.extra_points:
            self.character.extra_points = list(self.extra_points)
        self.extra_points = self.character.extra_points
        self.clip.dof = np.array(self.clip.dof, dtype=np.float64)
        self.path = self.path or self.clip.path
        self.stack = CommandStack(self)

    @property
    def modified(self) -> bool:
        return not self.stack.is_clean()

    @property
    def limits(self) -> np.ndarray:
        """(n_dof, 2) joint limits of the character, radians."""
        return self.character.limits

    def clamp(self, values: np.ndarray, cols) -> np.ndarray:
        """``values`` (..., len(cols)) clamped to the limits of DOF ``cols``."""
        lim = self.limits[np.asarray(cols, dtype=np.int64)]
        return np.clip(values, lim[:, 0], lim[:, 1])

    @property
    def title(self) -> str:
        """The name to show: the gloss, else the file stem, else 'untitled'."""
        return self.clip.gloss or (Path(self.path).stem if self.path else "untitled")

    def state(self) -> tuple:
        """Everything commands change, as comparable bytes (for tests and autosave checks)."""
        c, ch = self.clip, self.character
        return (c.dof.tobytes(), c.dof.shape, None if c.root is None else c.root.tobytes(),
                float(c.fps), repr([p.to_dict() for p in c.pins]),
                ch.point_joint.tobytes(), ch.point_offset.tobytes(),
                repr([(p.name, p.to_dict()) for p in self.extra_points]))


def open_document(clip: Clip, character=None, **kw) -> Document:
    """A document for ``clip`` on ``character`` (default: the clip's own character)."""
    if character is None:
        from ..model.characters import STANDARD, get_character
        try:
            character = get_character(clip.character or STANDARD)
        except Exception:
            character = get_character(STANDARD)
    return Document(clip=clip, character=character, **kw)
