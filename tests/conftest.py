"""Shared fixtures: Qt binding choice, isolated settings, a plotter-leak check, test clips."""

import gc
import os
import weakref
from pathlib import Path

os.environ.setdefault("QT_API", "pyside6")

import numpy as np
import pytest
from hypothesis import settings as hypothesis_settings

#: property tests draw the same examples on every run and keep no example database, so a
#: run never depends on the seed or on what an earlier run found
hypothesis_settings.register_profile("repeatable", derandomize=True, database=None)
hypothesis_settings.load_profile("repeatable")

from core.model.clip import Clip
from core.model.skeleton import N_DOF, dof


#: the project's shared third-party BVH files: ``../shared`` beside the checkout (CI's clone
#: and the worktrees), else the project's own shared folder
THIRD_PARTY_BVH = Path(__file__).resolve().parents[2] / "shared" / "data" / "third_party_bvh"
if not THIRD_PARTY_BVH.is_dir():
    THIRD_PARTY_BVH = Path("/work/shared/data/third_party_bvh")


def real_data_dir():
    """The real third-party data folder (holding real_bvh/ and real_avatars/):
    ``$SIGNRETARGET_REAL_DATA``, else ``../shared/data/`` beside the checkout; None when
    absent (the tests that need it skip)."""
    env = os.environ.get("SIGNRETARGET_REAL_DATA")
    for cand in ([Path(env)] if env else []) + [Path(__file__).resolve().parents[2] / "shared" / "data"]:
        if (cand / "real_bvh").is_dir() or (cand / "real_avatars").is_dir():
            return cand
    return None


@pytest.fixture(scope="session", autouse=True)
def _engine_compiled():
    """Compile the engine's numba kernels once, before the first test (a second or two when
    they are in their disk cache).  A fresh checkout compiles them for up to a minute on a
    loaded 2-core machine: no test's wait for a retargeting (a worker, a live pose, a
    subprocess) may have to absorb that, whatever order the tests run in."""
    from core.retarget import kernel
    if kernel.backend() == "numba":
        kernel.warm_up()


@pytest.fixture(scope="session")
def joe():
    """The standard character (bundled characters are cached and never modified)."""
    from core.model.characters import get_character
    return get_character("Joe")


@pytest.fixture(scope="session")
def lib():
    """The bundled standard sign library."""
    from core.model.library import bundled_library
    return bundled_library()


def _live_interactors():
    try:
        from pyvistaqt import QtInteractor
        from app.native_view import NativeInteractor
    except ImportError:
        return []
    return [o for o in gc.get_objects()
            if isinstance(o, (QtInteractor, NativeInteractor)) and not isinstance(o, weakref.ProxyType)]


@pytest.fixture(autouse=True)
def _isolated_data_dir(tmp_path_factory, monkeypatch):
    """Point the user's data folder (reviews of read-only libraries) at a temporary one,
    for this process and its subprocesses."""
    folder = tmp_path_factory.mktemp("userdata")
    monkeypatch.setenv("SIGNRETARGET_DATA_DIR", str(folder))
    yield folder


@pytest.fixture(autouse=True)
def _isolated_settings(tmp_path_factory):
    """Point QSettings at a temporary folder so tests never touch the user's settings."""
    try:
        from PySide6.QtCore import QSettings
    except ImportError:
        yield
        return
    folder = tmp_path_factory.mktemp("settings")
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, str(folder))
    yield folder


@pytest.fixture
def make_window(qtbot):
    """A factory of shown main windows (``make(load_bundled=False)``), all closed after
    the test with any error box left open."""
    from app.error_dialog import open_error_boxes
    from app.main_window import MainWindow
    made = []

    def make(load_bundled=False):
        w = MainWindow(load_bundled=load_bundled)
        qtbot.addWidget(w)
        w.show()
        qtbot.waitExposed(w, timeout=20000)
        made.append(w)
        return w
    yield make
    for w in made:
        w.close()
    for b in open_error_boxes():
        b.done(0)


@pytest.fixture
def editing_window(qtbot, tmp_path, monkeypatch):
    """A shown main window with autosave going to a temporary recovery folder; closed
    here, not by qtbot, after its edits are marked saved (no "Save changes?" box)."""
    from app.error_dialog import open_error_boxes
    from app.main_window import MainWindow
    monkeypatch.setenv("SIGNRETARGET_RECOVERY_DIR", str(tmp_path / "recovery"))
    w = MainWindow(load_bundled=False)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    yield w
    if w.editing.doc is not None:
        w.editing.doc.stack.set_clean()
    w.close()
    w.deleteLater()
    for b in open_error_boxes():
        b.done(0)


def wait_open(qtbot, window, gloss: str, timeout: int = 20000) -> None:
    """Select the word ``gloss`` in ``window``'s library and wait until it is on show
    (a word not read ahead is read in a worker: ``browser.select`` only asks for it)."""
    window.browser.select(gloss)
    qtbot.waitUntil(lambda: not window.opening() and window.browser.open_gloss.lower() == gloss.lower(),
                    timeout=timeout)


def wait_file(qtbot, window, path, timeout: int = 30000) -> None:
    """File > Open ``path`` in ``window`` and wait until it is read: shown, or its error
    in the error dialog (a file is read in a worker: ``open_path`` only asks for it)."""
    assert window.open_path(path)
    qtbot.waitUntil(lambda: not window.opening(), timeout=timeout)


@pytest.fixture
def open_file(qtbot):
    """``open_file(window, path)``: File > Open a clip, BVH or library folder and wait."""
    return lambda window, path, timeout=30000: wait_file(qtbot, window, path, timeout)


def settle(qtbot, window) -> None:
    """Wait until every worker reading a word or a file for ``window`` has ended, then run
    the events they posted: a late (dropped) result has then reached the window, however
    slow the machine, and what the window did with it can be checked."""
    assert window.opener.pool.waitForDone(60000)
    qtbot.wait(50)


@pytest.fixture
def open_word(qtbot):
    """``open_word(window, gloss)``: select a library word and wait until it is open."""
    return lambda window, gloss, timeout=20000: wait_open(qtbot, window, gloss, timeout)


@pytest.fixture(autouse=True)
def _plotter_leak_check(request):
    """Fail a test that leaves an interactor open or registered (pyvistaqt's model)."""
    if "qtbot" not in request.fixturenames:
        yield
        return
    import pyvista
    gc.collect()
    before = {id(o) for o in _live_interactors()}
    registered = set(pyvista.plotting.plotter._ALL_PLOTTERS)
    yield
    gc.collect()
    open_ = [o for o in _live_interactors() if id(o) not in before and not getattr(o, "_closed", True)]
    new = set(pyvista.plotting.plotter._ALL_PLOTTERS) - registered
    assert not open_, f"{len(open_)} QtInteractor(s) left open by the test"
    assert not new, f"plotters left registered: {sorted(new)}"


def sweep_clip(n_frames=40, fps=30.0, gloss="SWEEP", contact_class="none") -> Clip:
    """Right arm raised forward and bent, sweeping over the frames; fingers curl."""
    t = np.linspace(0.0, 1.0, n_frames)
    q = np.zeros((n_frames, N_DOF))
    q[:, dof("r_shoulder_flexion")] = np.radians(100.0) * t
    q[:, dof("r_shoulder_abduction")] = np.radians(25.0) * t
    q[:, dof("r_elbow_flexion")] = np.radians(90.0) * t
    q[:, dof("r_index1_flexion")] = np.radians(60.0) * t
    return Clip(dof=q, fps=fps, gloss=gloss, meaning=f"test motion {gloss.lower()}",
                contact_class=contact_class, provenance={"kind": "authored", "note": "test fixture"})


@pytest.fixture
def sweep():
    return sweep_clip()


@pytest.fixture
def small_library(tmp_path):
    """A library folder with four short clips of different contact classes."""
    from core.model.library import write_library
    clips = [sweep_clip(12, gloss=g, contact_class=c) for g, c in
             (("EYE", "hand-head"), ("FIGHT", "hand-hand"), ("HESITATE", "near-miss"), ("HUMAN", "none"))]
    return write_library(tmp_path / "lib", clips, name="Test signs", character="Joe",
                         provenance={"kind": "authored"})


_PRESSING = []     # the press_later polls of the running test (stopped when it ends)


@pytest.fixture(autouse=True)
def _stop_pressing():
    """A box a test waited for in vain must not be pressed in a later test."""
    yield
    for poll in _PRESSING:
        poll["on"] = False
    _PRESSING.clear()


def press_later(name, button, seen):
    """Press ``button`` of the message box ``name`` once it is open (it runs modally);
    its text is appended to ``seen``.  The poll ends with the test."""
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication, QMessageBox
    poll = {"on": True}
    _PRESSING.append(poll)

    def press():
        if not poll["on"]:
            return
        for b in QApplication.topLevelWidgets():
            if isinstance(b, QMessageBox) and b.objectName() == name and b.isVisible():
                seen.append(b.text())
                b.button(button).click()
                return
        QTimer.singleShot(20, press)
    QTimer.singleShot(20, press)
