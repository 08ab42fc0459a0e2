"""A tiny observer mechanism (no Qt): an :class:`Event` holds callbacks and calls them in
the order they were connected.

The session model (:mod:`core.session.model`) emits its change events on the thread that
changed it; in the app that is always the GUI thread (workers hand their results over
through Qt signals first), so no re-emitting bridge is needed.
"""

from __future__ import annotations


class Event:
    """Callbacks called with the event's arguments by :meth:`emit`.

    ``connect(fn)`` returns ``fn`` (usable as a decorator); ``disconnect(fn)`` removes it
    (a callback not connected is ignored).  A callback connected or disconnected while the
    event is being emitted takes effect from the next emit.
    """

    __slots__ = ("name", "_callbacks")

    def __init__(self, name: str = ""):
        self.name = name
        self._callbacks: list = []

    def connect(self, fn):
        if fn not in self._callbacks:
            self._callbacks.append(fn)
        return fn

    def disconnect(self, fn) -> None:
        if fn in self._callbacks:
            self._callbacks.remove(fn)

    def emit(self, *args) -> None:
        for fn in list(self._callbacks):
            fn(*args)

    def __len__(self) -> int:
        return len(self._callbacks)

    def __repr__(self) -> str:
        return f"Event({self.name!r}, {len(self._callbacks)} callbacks)"
