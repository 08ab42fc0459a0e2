"""The first start never waits for numba (issue 24 item 6): with a cold cache the numpy
path retargets at once while the kernels compile in a child process, then the compiled
path takes over; the status bar says what is happening.

The compiling child is replaced here by one that waits for a file the test writes, so
the test decides when "compiling" ends without waiting minutes for numba; the real
child runs in ``tools/bench_first_start.py`` (the numbers are in its report)."""

import os
import subprocess
import sys

import numpy as np
import pytest

from core.retarget import kernel_base, warmup

WAIT_FOR = "import os, sys, time\nwhile not os.path.exists(sys.argv[1]): time.sleep(0.02)"


@pytest.fixture
def numba_after():
    yield
    kernel_base.set_backend("numba")


def _child(tmp_path):
    release = tmp_path / "compiled"
    return [sys.executable, "-c", WAIT_FOR, str(release)], release


def test_cache_is_warm_knows_a_cold_cache(tmp_path):
    assert warmup.cache_is_warm()               # conftest compiled the kernels into the cache
    code = "from core.retarget import warmup; print(warmup.cache_is_warm())"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "empty"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.stdout.strip().splitlines()[-1] == "False", out.stderr[-2000:]


def test_cold_start_retargets_with_numpy_then_switches(tmp_path, numba_after, joe):
    from core.model.characters import get_character
    from core.model.library import bundled_library
    from core.retarget import retarget
    seen = []
    cmd, release = _child(tmp_path)
    w = warmup.prepare(report=lambda s, d: seen.append(s), command=cmd, cold=True)
    try:
        assert kernel_base.backend() == "numpy" and seen == ["compiling"]
        clip = bundled_library().load("HEAD")
        first = retarget(clip, joe, get_character("Lisa"))       # the first word: no waiting
        assert kernel_base.backend() == "numpy" and not w.ready.is_set()
        assert np.all(np.isfinite(first.clip.dof))
    finally:
        release.write_text("done")
    assert w.ready.wait(180)
    assert seen == ["compiling", "ready"] and kernel_base.backend() == "numba" and w.seconds > 0


def test_a_chosen_numpy_backend_is_kept(tmp_path, numba_after):
    kernel_base.set_backend("numpy")
    w = warmup.prepare(cold=True, command=_child(tmp_path)[0])
    assert w.state == "numpy" and w.ready.is_set() and w.thread is None
    assert kernel_base.backend() == "numpy"


def test_a_warm_cache_keeps_the_compiled_path(numba_after):
    w = warmup.prepare(cold=False)
    assert w.state == "cached" and kernel_base.backend() == "numba"
    assert w.ready.wait(120) and not w.error


@pytest.mark.gui
def test_the_window_says_what_happens_and_shows_the_first_word(make_window, qtbot, tmp_path,
                                                                numba_after):
    from PySide6.QtWidgets import QLabel
    from app.retarget_controller import KERNEL_COMPILING, KernelWarmUp
    cmd, release = _child(tmp_path)
    w = make_window(load_bundled=True)
    warm = KernelWarmUp(w, command=cmd, cold=True)
    label = w.findChild(QLabel, "kernelStatus")
    try:
        qtbot.waitUntil(label.isVisible, timeout=20000)
        assert label.text() == KERNEL_COMPILING
        qtbot.waitUntil(lambda: w.session.result is not None, timeout=120000)
        assert kernel_base.backend() == "numpy" and label.isVisible()
        messages = []
        w.statusBar().messageChanged.connect(messages.append)
    finally:
        release.write_text("done")
    qtbot.waitUntil(lambda: warm.warm.ready.is_set() and not label.isVisible(), timeout=180000)
    assert kernel_base.backend() == "numba"
    qtbot.waitUntil(lambda: any(m.startswith("Fast engine ready") for m in messages), timeout=20000)
