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
        return (where + self.message).replace("\n", " ")
