"""The compiled kernels at start-up: never make the first word wait for numba.

Compiling every kernel into an empty cache takes one to several minutes on a small
machine; loading them from numba's disk cache takes a second or two.  The numpy
reference gives the same results (``tests/test_kernel.py``), only slower, so on a start
with a cold cache :func:`prepare` selects the numpy path at once, compiles the kernels
in a separate low-priority process (it fills the disk cache without taking the GIL of
the app's process), then loads them from the cache in a thread of this process and
selects the compiled path.  Each call reads the backend when it runs
(:func:`core.retarget.kernel_base.backend`), so a retargeting under way goes on with
the compiled path from its next kernel call (the two agree to ~1e-12 rad).

With a warm cache (every kernel's cache index is fresh) nothing changes: the kernels
load in a thread as before.  :func:`prepare` never changes a backend the user chose
(``SIGNRETARGET_KERNEL=numpy``).

``report(state, detail)`` is called with ``"compiling"`` (from the caller's thread),
then ``"ready"`` (seconds since :func:`prepare`) or ``"failed"`` (a one-line reason,
the numpy path stays) from the worker thread.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from . import kernel_base

#: compiles (or loads) every kernel and exits: run by :func:`prepare` in a child process
COMPILE_CODE = ("import os\ntry:\n    os.nice({nice})\nexcept (AttributeError, OSError):\n    pass\n"
                "from core.retarget import kernel\nkernel.warm_up()\n")
#: the child's niceness (it competes with the app for the CPU only when the app is idle)
NICE = 10


def _kernel_modules():
    from . import kernel, kernel_body, kernel_finger, kernel_fk
    return (kernel, kernel_body, kernel_fk, kernel_finger)


def cache_is_warm() -> bool:
    """Whether every compiled kernel has a fresh index in numba's disk cache (loading them
    takes a second or two); False when it cannot be told."""
    try:
        from numba.core.registry import CPUDispatcher
        found = 0
        for mod in _kernel_modules():
            for obj in vars(mod).values():
                if isinstance(obj, CPUDispatcher):
                    found += 1
                    cache = getattr(obj, "_cache", None)
                    if cache is None or not cache._cache_file._load_index():
                        return False
        return found > 0
    except Exception:        # noqa: BLE001 -- numba's cache internals: unknown means cold
        return False


def compile_command() -> list[str] | None:
    """The child process that fills the cache, or None where there is no interpreter to
    run it (a frozen app: the kernels are compiled in a thread instead)."""
    if getattr(sys, "frozen", False):
        return None
    return [sys.executable, "-c", COMPILE_CODE.format(nice=NICE)]


def _child_env() -> dict:
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])       # the folder holding core/
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["SIGNRETARGET_KERNEL"] = "numba"
    return env


class WarmUp:
    """The state of one :func:`prepare`: ``state`` ("cached", "compiling", "ready",
    "failed", "numpy"), ``thread``, ``seconds`` (to ready), ``error``."""

    def __init__(self, report=None, command=None):
        self.report = report or (lambda state, detail: None)
        self.command = command
        self.state, self.thread, self.seconds, self.error = "", None, None, ""
        self.ready = threading.Event()
        self._t0 = time.perf_counter()
        self._proc = None
        self._switch = False

    def _tell(self, state, detail=None) -> None:
        self.state = state
        try:
            self.report(state, detail)
        except Exception:     # noqa: BLE001 -- a report (a closed window) must not stop this
            pass

    def _compile(self) -> None:
        """In the worker thread: fill the cache in a child, load it here, switch."""
        try:
            cmd = self.command if self.command is not None else compile_command()
            if cmd:
                self._proc = subprocess.Popen(cmd, env=_child_env(), stdin=subprocess.DEVNULL,
                                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                _out, err = self._proc.communicate()
                if self._proc.returncode != 0:   # load (compile) here instead: still in the background
                    tail = (err or b"").decode("utf-8", "replace").strip().splitlines()[-1:]
                    self.error = f"the compiling process failed ({tail[0] if tail else self._proc.returncode})"
            from . import kernel
            kernel.warm_up()
        except Exception as e:     # noqa: BLE001 -- the numpy path goes on; said once
            self.error = f"{type(e).__name__}: {e}"
            self._tell("failed", self.error)
            self.ready.set()
            return
        if kernel_base.backend() == "numpy" and self._switch:
            kernel_base.set_backend("numba")
        self.seconds = time.perf_counter() - self._t0
        self._tell("ready", self.seconds)
        self.ready.set()

    def _load(self) -> None:
        try:
            from . import kernel
            kernel.warm_up()
        except Exception as e:     # noqa: BLE001 -- the first call compiles instead
            self.error = f"{type(e).__name__}: {e}"
        self.seconds = time.perf_counter() - self._t0
        self.ready.set()

    def stop(self) -> None:
        """End the compiling child (the app closes); the thread then ends by itself."""
        p = self._proc
        if p is not None and p.poll() is None:
            p.terminate()


def prepare(report=None, command=None, cold: bool | None = None) -> WarmUp:
    """Make the compiled kernels ready without making anyone wait for them (see the
    module docstring).  ``command``: the child to run instead of :func:`compile_command`;
    ``cold``: whether the cache is cold (default: :func:`cache_is_warm` tells).  Returns
    the :class:`WarmUp`; its ``ready`` event is set at the end."""
    w = WarmUp(report, command)
    if kernel_base.backend() != "numba":
        w.state = "numpy"
        w.ready.set()
        return w
    if not (cold if cold is not None else not cache_is_warm()):
        w.state = "cached"
        w.thread = threading.Thread(target=w._load, daemon=True, name="load-kernels")
    else:
        kernel_base.set_backend("numpy")
        w._switch = True
        w._tell("compiling")
        w.thread = threading.Thread(target=w._compile, daemon=True, name="compile-kernels")
    w.thread.start()
    return w
