"""The Help menu (user guide, shortcuts, About with versions), --version and --self-test."""

import subprocess
import sys
from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QApplication

from app import help
from app.main_window import MainWindow
from core.version import __version__

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot):
    w = MainWindow(load_bundled=False)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    yield w
    for box in ("_about_box", "_shortcut_box", "_guide"):
        if getattr(w, box, None) is not None:
            getattr(w, box).done(0)
    w.close()


def _help_menu(w):
    (menu,) = [a.menu() for a in w.menuBar().actions() if a.menu() and a.menu().title() == "&Help"]
    return menu


def test_help_menu_starts_with_the_user_guide(window):
    texts = [a.text() for a in _help_menu(window).actions() if not a.isSeparator()]
    assert texts[0] == "&User guide"
    assert "&Keyboard shortcuts" in texts and "&About SignRetarget" in texts


def test_about_lists_the_versions(window):
    import numpy
    import vtkmodules
    from PySide6.QtCore import qVersion
    window.actions_by_name["about"].trigger()
    text = window._about_box.text()
    for name, version in (("SignRetarget", __version__), ("Qt", qVersion()), ("numpy", numpy.__version__),
                          ("VTK", vtkmodules.__version__), ("Python", sys.version.split()[0])):
        assert f"<td>{name}</td><td>&nbsp;{version}</td>" in text
    assert "Ge et al." in text
    (copy,) = [b for b in window._about_box.buttons() if b.text() == "Copy versions"]
    copy.click()
    assert window._about_box.isVisible()                    # copying does not close the box
    assert QApplication.clipboard().text().startswith(f"SignRetarget {__version__}\nPython ")


def test_shortcuts_come_from_the_window_actions_including_new_ones(window):
    extra = QAction("Frobnicate", window)
    extra.setShortcut("Ctrl+Shift+F")
    window.addAction(extra)
    rows = help.shortcut_rows(window)
    assert ("Playback", "Play / pause", "Space") in rows
    assert ("File", "Quit", "Ctrl+Q") in rows
    assert ("Other", "Frobnicate", "Ctrl+Shift+F") in rows
    assert len({(m, t) for m, t, _k in rows}) == len(rows)          # each action once
    window.actions_by_name["shortcuts"].trigger()
    assert "Frobnicate" in window._shortcut_box.text() and "Home" in window._shortcut_box.text()


def test_guide_opens_and_follows_links_between_pages(window, qtbot):
    folder = help.guide_dir()
    assert folder == ROOT / "docs" / "guide"
    window.actions_by_name["guide"].trigger()
    g = window._guide
    assert g.isVisible() and g.page() == "index.md"
    assert "SignRetarget user guide" in g.browser.toPlainText()
    links = sorted({p.name for p in folder.glob("*.md")} - {"index.md"})
    assert len(links) >= 8
    for page in links:                      # every page is linked from the contents and renders
        assert f"({page})" in (folder / "index.md").read_text()
        g.open_page(page)
        assert g.page() == page and len(g.browser.toPlainText()) > 200
    g.home()
    g.browser.backward()
    assert g.page() == links[-1]
    assert g.pages.currentItem().data(Qt.UserRole) == links[-1]      # the list follows the page
    assert g.pages.count() == len(links) + 1
    g.pages.itemClicked.emit(g.pages.item(2))
    assert g.page() == g.pages.item(2).data(Qt.UserRole)
    g.home()
    assert g.find("retarget") and g.browser.textCursor().selectedText().lower() == "retarget"
    assert not g.find("no such words in the guide")


def test_every_image_of_the_guide_exists():
    import re
    folder = help.guide_dir()
    for page in folder.glob("*.md"):
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text()):
            assert (folder / target).is_file(), f"{page.name}: missing image {target}"


def _launcher(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "app.launcher", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_version_flag_prints_the_one_version():
    r = _launcher("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"signretarget {__version__}"
    import core
    assert core.__version__ == __version__


def test_self_test_retargets_and_renders(tmp_path):
    png = tmp_path / "frame.png"
    r = _launcher("--self-test", str(png))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "self-test passed"
    assert "key pair 0.00 mm apart" in r.stdout and png.stat().st_size > 10_000


def test_self_test_failure_is_one_line(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    r = _launcher("--self-test", str(blocker / "frame.png"))
    assert r.returncode == 1
    (line,) = r.stderr.strip().splitlines()
    assert line.startswith("self-test failed: rendering:")
