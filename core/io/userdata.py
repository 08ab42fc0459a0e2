"""The user's data folder, for what the program writes outside the user's own files.

``$SIGNRETARGET_DATA_DIR`` when set (tests, portable installs); otherwise the
platform's per-user data location: ``$XDG_DATA_HOME/signretarget`` (default
``~/.local/share/signretarget``) on Linux and other Unix, ``~/Library/Application
Support/SignRetarget`` on macOS, ``%APPDATA%\\SignRetarget`` on Windows -- the
folders Qt's ``QStandardPaths.AppDataLocation`` names, found here without Qt.
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

from .paths import inside
from .resources import resources_dir

ENV = "SIGNRETARGET_DATA_DIR"


def user_data_dir() -> Path:
    """The per-user data folder (not created here)."""
    env = os.environ.get(ENV)
    if env:
        return Path(env)
    home = Path.home()
    if sys.platform == "win32":
        return Path(os.environ.get("APPDATA") or home / "AppData" / "Roaming") / "SignRetarget"
    if sys.platform == "darwin":
        return home / "Library" / "Application Support" / "SignRetarget"
    return Path(os.environ.get("XDG_DATA_HOME") or home / ".local" / "share") / "signretarget"


def is_installed(folder) -> bool:
    """Whether ``folder`` lies in the installed resources (the bundled characters and
    library), which the program never writes into."""
    return inside(Path(folder).resolve(), resources_dir())


def is_writable(folder) -> bool:
    """Whether new files can be made in ``folder``: not installed, and the user may write
    there (a read-only mount or folder is not)."""
    folder = Path(folder)
    return not is_installed(folder) and folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)


def edits_dir() -> Path:
    """Where the user's own copies of bundled or read-only words are saved (not created
    here): ``<user data folder>/edits``."""
    return user_data_dir() / "edits"


def protected_reason(path) -> str:
    """Why a file may not be written at ``path`` ("" when it may): it lies in the installed
    resources, it exists and is read-only, or its folder exists and is read-only."""
    p = Path(path)
    try:
        folder = p.parent.resolve()
        if is_installed(folder) or (p.exists() and is_installed(p.resolve())):
            return f"{folder} holds the installed resources, which are never written"
    except (OSError, RuntimeError):      # an unresolvable path: the write itself will say why
        return ""
    if p.exists() and _read_only(p, os.W_OK):
        return f"{p} is read-only"
    if folder.is_dir() and _read_only(folder, os.W_OK | os.X_OK):
        return f"the folder {folder} is read-only"
    return ""


def _read_only(p: Path, mode: int) -> bool:
    """No write access, or no write permission bit at all (marked read-only: also for root,
    whom ``os.access`` lets write anything but a read-only mount)."""
    try:
        return not os.access(p, mode) or not (stat.S_IMODE(p.stat().st_mode) & 0o222)
    except OSError:
        return False
