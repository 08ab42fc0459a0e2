"""Settings kept between runs (QSettings, INI format in the user's config folder).

Tests redirect the location with ``QSettings.setPath(IniFormat, UserScope, tmp)``
so they never touch the user's settings.
"""

from __future__ import annotations

from PySide6.QtCore import QSettings

ORGANISATION = "SignRetarget"
APPLICATION = "SignRetarget"
MAX_RECENT = 8


def settings() -> QSettings:
    """The application's settings store."""
    return QSettings(QSettings.IniFormat, QSettings.UserScope, ORGANISATION, APPLICATION)


def recent_files(s: QSettings | None = None) -> list[str]:
    """Recently opened files, newest first."""
    s = s or settings()
    v = s.value("recent_files", [])
    if isinstance(v, str):
        v = [v]
    return [str(x) for x in (v or []) if x]


def add_recent(path: str, s: QSettings | None = None) -> list[str]:
    """Put ``path`` first in the recent files (at most ``MAX_RECENT``); returns the list."""
    s = s or settings()
    lst = [str(path)] + [p for p in recent_files(s) if p != str(path)]
    lst = lst[:MAX_RECENT]
    s.setValue("recent_files", lst)
    return lst


def value(key: str, default, type_=None, s: QSettings | None = None):
    """A setting converted to ``type_`` (default: the type of ``default``)."""
    s = s or settings()
    t = type_ or type(default)
    v = s.value(key, default)
    try:
        if t is bool and isinstance(v, str):
            return v.lower() in ("1", "true", "yes")
        return t(v)
    except (TypeError, ValueError):
        return default
