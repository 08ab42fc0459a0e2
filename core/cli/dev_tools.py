"""The developer tools of a source checkout (``tools/`` beside ``core/``), for the commands
that run them (``signretarget bench``, ``bench-capture``).

The benchmarks are not part of the product: an installed wheel has no ``tools`` folder,
and :func:`dev_tool` then raises a one-line :class:`SignRetargetError` (exit status 2).
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from ..errors import SignRetargetError

#: the folder holding ``core`` (a checkout's root, or site-packages when installed)
ROOT = Path(__file__).resolve().parents[2]


def dev_tool(module: str, command: str):
    """The module ``tools.<module>`` of this checkout, imported."""
    folder = ROOT / "tools"
    if not (folder / f"{module}.py").is_file():
        raise SignRetargetError(f"{command}: the benchmarks are developer tools of a source checkout "
                                f"(tools/ beside core/); this installation has none ({folder} is missing)")
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    mod = importlib.import_module(f"tools.{module}")
    if Path(mod.__file__).resolve().parent != folder.resolve():
        raise SignRetargetError(f"{command}: another 'tools' package ({mod.__file__}) hides {folder}")
    return mod
