"""The frozen build's module exclusions never drop a Qt or VTK module the application loads.

Building the frozen application takes minutes (packaging/build-frozen.sh, a release
check), so this test checks its inputs instead: it opens the window, retargets and
renders a word, renders an evaluation key frame, opens the help, and then requires that
no module of PySide6 or VTK now imported (by this test or any earlier one in the run)
is in the exclude lists of ``packaging/signretarget.spec``.
"""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "packaging" / "signretarget.spec"
pytestmark = pytest.mark.gui


def spec_excludes() -> set[str]:
    """The modules the spec excludes (its code before the PyInstaller Analysis call)."""
    head = SPEC.read_text().split("a = Analysis(")[0]
    scope = {"SPECPATH": str(SPEC.parent)}
    exec(compile(head, str(SPEC), "exec"), scope)
    return set(scope["TOOLS"] + scope["qt_excludes"] + scope["vtk_excludes"] + scope["optional_excludes"])


def test_the_spec_keeps_every_qt_and_vtk_module_in_use(qtbot, tmp_path):
    from app import help
    from app.main_window import MainWindow
    from app.report_render import render_panels
    from core.model.characters import get_character
    from core.model.library import bundled_library
    w = MainWindow(load_bundled=False)
    qtbot.addWidget(w)
    w.show()
    w.set_library(bundled_library())
    w.browser.select("EYE")
    qtbot.waitUntil(lambda: w.clip is not None and not w.runner.running, timeout=60000)
    w.actions_by_name["markers"].setChecked(True)
    w.viewport.grab_image()
    help.show_guide(w).done(0)
    clip = w.clip
    assert render_panels([("Lisa", get_character("Lisa"), clip.dof[10])], size=(200, 200))[:4] == b"\x89PNG"
    w.close()
    excluded = spec_excludes() - {"PySide6.QtTest"}          # pytest-qt's, not the application's
    loaded = {m.split(".")[0] + "." + m.split(".")[1] for m in sys.modules
              if m.startswith(("PySide6.Qt", "vtkmodules.vtk")) and m.count(".") >= 1}
    assert loaded and not loaded & excluded, sorted(loaded & excluded)
    for name in excluded:
        assert name.split(".")[0] not in ("core", "app", "numpy", "scipy", "pyvista", "pyvistaqt")


def test_the_spec_collects_the_data_and_the_guide():
    text = SPEC.read_text()
    assert '(str(ROOT / "resources"), "resources")' in text
    assert '(str(ROOT / "docs" / "guide"), "resources/guide")' in text
    assert 'collect_data_files("core")' in text and 'collect_data_files("app")' in text
    assert (ROOT / "resources" / "icons" / "signretarget.png").is_file()


def test_the_desktop_file_is_valid():
    import shutil
    import subprocess
    desktop = ROOT / "packaging" / "signretarget.desktop"
    entries = dict(line.split("=", 1) for line in desktop.read_text().splitlines() if "=" in line)
    assert entries["Exec"].startswith("signretarget") and entries["Icon"] == "signretarget"
    if shutil.which("desktop-file-validate") is None:
        pytest.skip("desktop-file-validate (desktop-file-utils) is not installed")
    r = subprocess.run(["desktop-file-validate", str(desktop)], capture_output=True, text=True)
    assert r.returncode == 0 and not r.stdout.strip(), r.stdout
