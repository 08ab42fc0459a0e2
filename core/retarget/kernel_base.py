"""The one root of the compiled kernels: which backend runs, and numba's ``njit``.

Every kernel module (:mod:`.kernel`, :mod:`.kernel_body`, :mod:`.kernel_fk`,
:mod:`.kernel_finger`) imports its ``njit`` and the backend switch from here, and
imports nothing of the engine above it, so the kernels import in any order
(``tests/test_kernel_imports.py`` imports each one first in a fresh interpreter).

:func:`backend` -- ``"numba"`` (default) or ``"numpy"`` (the reference), from the
environment variable ``SIGNRETARGET_KERNEL`` at import, changed with
:func:`set_backend` (also reachable as ``kernel.backend`` / ``kernel.set_backend``).
"""

from __future__ import annotations

import os

_CHOICES = ("numba", "numpy")
_backend = os.environ.get("SIGNRETARGET_KERNEL", "numba").strip().lower() or "numba"
if _backend not in _CHOICES:
    raise ValueError(f"SIGNRETARGET_KERNEL must be one of {_CHOICES}, got {_backend!r}")


def backend() -> str:
    """The arm IK's candidate evaluation in use: ``"numba"`` or ``"numpy"``."""
    return _backend


def set_backend(name: str) -> str:
    """Select the candidate evaluation (``"numba"`` or ``"numpy"``); returns the previous one."""
    global _backend
    if name not in _CHOICES:
        raise ValueError(f"backend must be one of {_CHOICES}, got {name!r}")
    old, _backend = _backend, name
    return old


from .. import numba_setup  # noqa: E402, F401  (settles numba's cache folder before numba loads)
from numba import njit  # noqa: E402, I001

__all__ = ["backend", "set_backend", "njit"]
