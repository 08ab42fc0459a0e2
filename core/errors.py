"""Errors that carry a file name (and a line) for one-line user messages."""

from __future__ import annotations


class SignRetargetError(Exception):
    """Base class of every error meant for the user."""


class FormatError(SignRetargetError, ValueError):
    """A malformed input file.  ``str(err)`` is one line naming the file and line."""

    def __init__(self, message: str, path=None, line: int | None = None):
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.path:
            where = self.path + (f":{self.line}" if self.line else "") + ": "
        elif self.line:
            where = f"line {self.line}: "
        text = (where + self.message).replace("\n", " ").replace("\r", " ")
        # a file name may hold bytes that are not UTF-8 (surrogate escapes) or NUL:
        # show them escaped so that the message can always be printed
        return text.encode("utf-8", "backslashreplace").decode("utf-8").replace("\x00", "\\x00")


class Cancelled(Exception):
    """A long job stopped because its caller asked (its progress callback raised this);
    nothing it would have made was kept.  Not an error for the user: not shown."""
