"""Undoable commands and the command stack (no Qt).

Every change to a :class:`~core.editing.document.Document` is a
:class:`Command` with ``do`` and ``undo``.  Commands keep exact copies of what
they overwrite, so undo gives back the document bit for bit.  The stack keeps a
*clean index* (the position at the last save) from which the document's
"modified" flag follows, merges consecutive commands with the same
``merge_id`` (the steps of one drag) into one undo step, caps its length, and
groups commands into one step with :meth:`CommandStack.macro`.
"""

from __future__ import annotations

from contextlib import contextmanager


class Command:
    """One undoable change.

    Subclasses implement :meth:`do` and :meth:`undo` (both take the document)
    and may set ``merge_id`` and override :meth:`merge` so that consecutive
    steps of one interaction become one undo step.  ``text`` is what an Edit
    menu shows ("Undo Set keys").  ``frames`` is the frame range
    ``(start, end)`` inclusive that the command changed, or ``None`` for the
    whole clip (or nothing frame-bound), so a view can update only those.
    """

    text = "Edit"
    merge_id = None
    frames = None

    def do(self, doc) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def undo(self, doc) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def merge(self, later: "Command") -> bool:
        """Absorb ``later`` (already done) into this command; True when merged."""
        return False


class Macro(Command):
    """Several commands as one undo step (undone in reverse order)."""

    def __init__(self, text: str, commands=()):
        self.text = text
        self.commands = list(commands)
        self.frames = _union_frames(c.frames for c in self.commands)

    def do(self, doc) -> None:
        for c in self.commands:
            c.do(doc)

    def undo(self, doc) -> None:
        for c in reversed(self.commands):
            c.undo(doc)


def _union_frames(ranges):
    out = None
    for r in ranges:
        if r is None:
            return None
        out = r if out is None else (min(out[0], r[0]), max(out[1], r[1]))
    return out


class CommandStack:
    """Done and undone commands of one document.

    Parameters
    ----------
    doc : Document
        What the commands act on.
    cap : int
        Most undo steps kept; the oldest are dropped (a save point dropped
        that way can no longer be reached by undo, so the document stays
        "modified").
    """

    def __init__(self, doc, cap: int = 500):
        self.doc = doc
        self.cap = int(cap)
        self._done: list[Command] = []
        self._undone: list[Command] = []
        self._clean = 0            # len(self._done) at the last save; -1: unreachable
        self._macro: list | None = None
        self._merge_open = True
        self.listeners = []        # callables(command, kind) kind in "do", "undo", "redo", "clean"

    # ---- state ----------------------------------------------------------------
    @property
    def index(self) -> int:
        return len(self._done)

    def can_undo(self) -> bool:
        return bool(self._done) and self._macro is None

    def can_redo(self) -> bool:
        return bool(self._undone) and self._macro is None

    def undo_text(self) -> str:
        return self._done[-1].text if self._done else ""

    def redo_text(self) -> str:
        return self._undone[-1].text if self._undone else ""

    def is_clean(self) -> bool:
        return self._clean == len(self._done)

    def set_clean(self) -> None:
        """Mark the current state as saved."""
        self._clean = len(self._done)
        self._merge_open = False   # a drag step after a save is a new undo step
        self._notify(None, "clean")

    # ---- pushing, undo, redo --------------------------------------------------
    def push(self, cmd: Command) -> Command:
        """Do ``cmd`` and record it (merged into the previous step when it allows)."""
        cmd.do(self.doc)
        if self._macro is not None:
            self._macro.append(cmd)
            return cmd
        self._record(cmd)
        self._notify(cmd, "do")
        return cmd

    def _record(self, cmd: Command) -> None:
        self._undone.clear()
        if self._clean > len(self._done):
            self._clean = -1
        top = self._done[-1] if self._done else None
        if (top is not None and self._merge_open and cmd.merge_id is not None
                and top.merge_id == cmd.merge_id and len(self._done) != self._clean
                and top.merge(cmd)):
            return
        self._done.append(cmd)
        self._merge_open = True
        if len(self._done) > self.cap:
            del self._done[0]
            self._clean = self._clean - 1 if self._clean > 0 else -1

    def end_merge(self) -> None:
        """End the current drag: the next command starts a new undo step."""
        self._merge_open = False

    def undo(self) -> Command | None:
        if not self.can_undo():
            return None
        cmd = self._done.pop()
        cmd.undo(self.doc)
        self._undone.append(cmd)
        self._merge_open = False
        self._notify(cmd, "undo")
        return cmd

    def redo(self) -> Command | None:
        if not self.can_redo():
            return None
        cmd = self._undone.pop()
        cmd.do(self.doc)
        self._done.append(cmd)
        self._merge_open = False
        self._notify(cmd, "redo")
        return cmd

    @contextmanager
    def macro(self, text: str):
        """Group the commands pushed inside the ``with`` block into one undo step.

        If the block raises, the commands already done are undone and nothing
        is recorded.
        """
        if self._macro is not None:
            raise RuntimeError("macros do not nest")
        self._macro = []
        try:
            yield
        except BaseException:
            cmds, self._macro = self._macro, None
            for c in reversed(cmds):
                c.undo(self.doc)
            raise
        cmds, self._macro = self._macro, None
        if cmds:
            m = Macro(text, cmds)
            self._record(m)
            self._notify(m, "do")

    def clear(self) -> None:
        self._done.clear()
        self._undone.clear()
        self._clean = 0

    def _notify(self, cmd, kind) -> None:
        for f in list(self.listeners):
            f(cmd, kind)
