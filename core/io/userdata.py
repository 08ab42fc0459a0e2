"""The user's data folder, for what the program writes outside the user's own files.

``$SIGNRETARGET_DATA_DIR`` when set (tests, portable installs); otherwise the
platform's per-user data location: ``$XDG_DATA_HOME/signretarget`` (default
``~/.local/share/signretarget``) on Linux and other Unix, ``~/Library/Application
Support/SignRetarget`` on macOS, ``%APPDATA%\\SignRetarget`` on Windows -- the
folders Qt's ``QStandardPaths.AppDataLocation`` names, found here without Qt.
"""

from __future__ import annotations

import os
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
