"""Where numba caches compiled functions: settled once, before numba is imported.

Every module with compiled kernels (``@njit(cache=True, nogil=True)``:
:mod:`core.retarget.kernel`, :mod:`core.retarget.kernel_fk`, :mod:`core.retarget.kernel_body`,
:mod:`core.retarget.kernel_finger`, :mod:`core.evaluation.dtw_kernel`,
:mod:`core.evaluation.kernels`) imports this module before ``numba``.  Every kernel
releases the GIL while it runs (``nogil``), so a retarget or an evaluation in a worker
thread never stops the window's thread for the length of a kernel call.  numba caches next to each module (its ``__pycache__``) when that
folder is writable, else in its per-user folder (``$XDG_CACHE_HOME`` or ``~/.cache``);
where neither is writable for one of those packages (a read-only install without a
home), caching would fail at import, so ``NUMBA_CACHE_DIR`` is pointed at a temporary
folder (``signretarget-numba`` in the system's temporary directory) instead.  An
explicit ``NUMBA_CACHE_DIR`` is always kept.
"""

from __future__ import annotations

import os
import tempfile

_HERE = os.path.dirname(os.path.abspath(__file__))
#: the packages (folders under core/) whose modules hold compiled kernels
PACKAGES = ("retarget", "evaluation")


def _in_tree_writable(package: str) -> bool:
    here = os.path.join(_HERE, package, "__pycache__")
    return os.access(here if os.path.isdir(here) else os.path.dirname(here), os.W_OK)


def _user_cache_writable() -> bool:
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    while home and not os.path.isdir(home):
        home = os.path.dirname(home) if os.path.dirname(home) != home else ""
    return bool(home) and os.access(home, os.W_OK)


def writable_cache() -> bool:
    """Whether numba can cache every compiled package's kernels without help."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return True
    return all(_in_tree_writable(p) for p in PACKAGES) or _user_cache_writable()


def fallback_folder() -> str:
    """The temporary cache folder used when :func:`writable_cache` is false."""
    return os.path.join(tempfile.gettempdir(), "signretarget-numba")


if not writable_cache():
    os.environ["NUMBA_CACHE_DIR"] = fallback_folder()

from numba import config as _nb_config  # noqa: E402  (after NUMBA_CACHE_DIR is settled)

if os.environ.get("NUMBA_CACHE_DIR") and not _nb_config.CACHE_DIR:
    _nb_config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]   # numba was imported before us
