"""The Help menu: the user guide in a help window, keyboard shortcuts, About with versions.

:func:`install_help` adds *User guide* to the window's Help menu; the window's
*Keyboard shortcuts* and *About* entries call :func:`show_shortcuts` and
:func:`show_about`.  The guide is the Markdown of ``docs/guide/`` (in a checkout) or
``resources/guide/`` (in an installed wheel or the frozen application), shown by a
QTextBrowser, which renders Markdown and follows the links between pages.
"""

from __future__ import annotations

import platform
import re
import sys
from pathlib import Path

from PySide6.QtCore import Qt, QUrl, qVersion
from PySide6.QtGui import QAction, QImage, QKeySequence, QTextCursor
from PySide6.QtWidgets import (QApplication, QDialog, QHBoxLayout, QLineEdit, QListWidget, QListWidgetItem,
                               QMenu, QMessageBox, QPushButton, QSplitter, QTextBrowser, QVBoxLayout)

from core.version import __version__

GUIDE_INDEX = "index.md"


def guide_dir() -> Path | None:
    """The folder holding the user guide's Markdown pages, or None when it is not installed.

    Looked up, in order, next to the bundled resources (wheel, frozen app: the
    build copies ``docs/guide`` to ``resources/guide``) and in the checkout
    (``docs/guide``).
    """
    import resources
    here = Path(resources.__file__).resolve().parent
    for d in (here / "guide", here.parent / "docs" / "guide"):
        if (d / GUIDE_INDEX).is_file():
            return d
    return None


def versions() -> list[tuple[str, str]]:
    """(component, version) of SignRetarget and the libraries the window runs on."""
    import numpy
    import PySide6
    out = [("SignRetarget", __version__), ("Python", platform.python_version()),
           ("Qt", qVersion()), ("PySide6", PySide6.__version__), ("numpy", numpy.__version__)]
    for name, module in (("VTK", "vtkmodules"), ("pyvista", "pyvista"), ("scipy", "scipy")):
        try:
            out.append((name, __import__(module).__version__))
        except (ImportError, AttributeError):
            out.append((name, "not installed"))
    return out


def versions_text() -> str:
    """The versions as plain text, one per line (About's *Copy versions*, for bug reports)."""
    return "\n".join(f"{n} {v}" for n, v in versions()) + f"\n{platform.platform()}"


def about_html() -> str:
    """The About box's text: what SignRetarget is and the versions it runs on."""
    rows = "".join(f"<tr><td>{n}</td><td>&nbsp;{v}</td></tr>" for n, v in versions())
    return (f"<b>SignRetarget {__version__}</b><br>Retargets sign-language motion from the standard "
            "character to other characters while preserving hand-head and hand-hand contacts, after "
            "Ge et al., <i>Motion Retargeting for the Hand Gesture</i>, WSCG 2005.<br>MIT licence."
            f"<br><br><table>{rows}</table><br>{platform.system()} {platform.machine()}, "
            f"{'frozen application' if getattr(sys, 'frozen', False) else 'Python package'}")


def show_about(window) -> QMessageBox:
    """Open the About box (non-blocking); kept as ``window._about_box``."""
    box = QMessageBox(QMessageBox.Information, "About SignRetarget", about_html(), QMessageBox.Ok, window)
    box.setObjectName("aboutBox")
    copy = box.addButton("Copy versions", QMessageBox.ActionRole)
    copy.clicked.disconnect()                      # keep the box open after copying
    copy.clicked.connect(lambda: QApplication.clipboard().setText(versions_text()))
    box.open()
    window._about_box = box
    return box


def _menu_actions(menu: QMenu, path: str):
    for a in menu.actions():
        if a.menu() is not None:
            yield from _menu_actions(a.menu(), f"{path} > {a.menu().title().replace('&', '')}")
        elif not a.isSeparator():
            yield path, a


def shortcut_rows(window) -> list[tuple[str, str, str]]:
    """(menu, action, shortcuts) of every action of ``window`` that has a shortcut.

    Collected from the window's menus (in menu order), then from actions added to
    the window or its children outside the menus, so entries other modules add
    are listed too.
    """
    rows, seen = [], set()
    found = [(m.title().replace("&", ""), m) for m in
             (a.menu() for a in window.menuBar().actions()) if m is not None]
    pairs = [p for title, m in found for p in _menu_actions(m, title)]
    pairs += [("Other", a) for a in window.findChildren(QAction)]
    for menu, a in pairs:
        keys = ", ".join(k.toString(QKeySequence.NativeText) for k in a.shortcuts())
        if keys and id(a) not in seen:
            seen.add(id(a))
            rows.append((menu, a.text().replace("&", "").rstrip("."), keys))
    return rows


def show_shortcuts(window) -> QMessageBox:
    """Open the keyboard shortcuts box (non-blocking); kept as ``window._shortcut_box``."""
    rows, last = [], None
    for menu, text, keys in shortcut_rows(window):
        if menu != last:
            rows.append(f"<tr><td colspan=2><br><i>{menu}</i></td></tr>")
            last = menu
        rows.append(f"<tr><td><b>{keys}</b>&nbsp;&nbsp;</td><td>{text}</td></tr>")
    box = QMessageBox(QMessageBox.Information, "Keyboard shortcuts", f"<table>{''.join(rows)}</table>",
                      QMessageBox.Ok, window)
    box.setObjectName("shortcutsBox")
    box.open()
    window._shortcut_box = box
    return box


def guide_pages(folder: Path) -> list[tuple[str, str]]:
    """(file name, title) of the guide's pages in the order the contents page links them."""
    index = (folder / GUIDE_INDEX).read_text(encoding="utf-8")
    out = [(GUIDE_INDEX, "Contents")]
    for title, name in re.findall(r"\[([^\]]+)\]\(([\w.-]+\.md)\)", index):
        if (folder / name).is_file() and name not in dict(out):
            out.append((name, title))
    return out


class GuideWindow(QDialog):
    """The user guide: a list of pages, the page (Markdown, with links), back, forward, find."""

    def __init__(self, folder: Path, parent=None):
        super().__init__(parent)
        self.setObjectName("guideWindow")
        self.setWindowTitle("SignRetarget user guide")
        self.folder = folder
        self.browser = QTextBrowser(self, objectName="guideBrowser")
        self.browser.setOpenExternalLinks(True)
        self.browser.setSearchPaths([str(folder)])
        self.browser.sourceChanged.connect(self._on_page)
        self.pages = QListWidget(self, objectName="guidePages")
        for name, title in guide_pages(folder):
            item = QListWidgetItem(title, self.pages)
            item.setData(Qt.UserRole, name)
        self.pages.itemClicked.connect(lambda item: self.open_page(item.data(Qt.UserRole)))
        self.pages.setMaximumWidth(240)
        split = QSplitter(self)
        split.addWidget(self.pages)
        split.addWidget(self.browser)
        split.setStretchFactor(1, 1)
        lay = QVBoxLayout(self)
        lay.addLayout(self._bar())
        lay.addWidget(split, 1)
        self.resize(1100, 760)
        self.home()

    def _bar(self) -> QHBoxLayout:
        bar = QHBoxLayout()
        for text, slot, signal in (("Back", self.browser.backward, self.browser.backwardAvailable),
                                   ("Forward", self.browser.forward, self.browser.forwardAvailable)):
            b = QPushButton(text, self)
            b.setEnabled(False)
            b.clicked.connect(slot)
            signal.connect(b.setEnabled)
            bar.addWidget(b)
        contents = QPushButton("Contents", self)
        contents.clicked.connect(self.home)
        bar.addWidget(contents)
        bar.addStretch(1)
        self.find_edit = QLineEdit(self, objectName="guideFind", placeholderText="Find in page (Enter: next)")
        self.find_edit.setMaximumWidth(260)
        self.find_edit.returnPressed.connect(lambda: self.find(self.find_edit.text()))
        bar.addWidget(self.find_edit)
        return bar

    def find(self, text: str) -> bool:
        """Select the next occurrence of ``text`` in the page (from the top after the last); found?"""
        if not text or self.browser.find(text):
            return bool(text)
        self.browser.moveCursor(QTextCursor.Start)
        return self.browser.find(text)

    def home(self) -> None:
        self.open_page(GUIDE_INDEX)

    def open_page(self, name: str) -> None:
        """Show the page ``name`` (a file of the guide folder, e.g. ``retargeting.md``)."""
        self.browser.setSource(QUrl.fromLocalFile(str(self.folder / name)))

    def page(self) -> str:
        """The file name of the page shown."""
        return Path(self.browser.source().toLocalFile()).name

    def _on_page(self, _url) -> None:
        title = self.browser.documentTitle() or self.page()
        self.setWindowTitle(f"{title} - SignRetarget user guide")
        for i in range(self.pages.count()):
            if self.pages.item(i).data(Qt.UserRole) == self.page():
                self.pages.setCurrentRow(i)
        self.fit_images()

    def fit_images(self) -> None:
        """Scale the page's screenshots down to the browser's width (never up)."""
        doc = self.browser.document()
        room = max(200, self.browser.viewport().width() - 40)
        block = doc.begin()
        while block.isValid():
            it = block.begin()
            while not it.atEnd():
                frag = it.fragment()
                fmt = frag.charFormat()
                if fmt.isImageFormat():
                    self._fit(doc, frag, fmt.toImageFormat(), room)
                it += 1
            block = block.next()

    def _fit(self, doc, frag, fmt, room: int) -> None:
        image = QImage(str(self.folder / fmt.name()))
        if image.isNull():
            return
        width = min(image.width(), room)
        fmt.setWidth(width)
        fmt.setHeight(image.height() * width / image.width())
        cursor = QTextCursor(doc)
        cursor.setPosition(frag.position())
        cursor.setPosition(frag.position() + frag.length(), QTextCursor.KeepAnchor)
        cursor.setCharFormat(fmt)

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self.fit_images()


def show_guide(window, page: str = GUIDE_INDEX):
    """Open (or raise) the user guide on ``page``; None, with a message, when it is missing."""
    folder = guide_dir()
    if folder is None:
        window.statusBar().showMessage("The user guide is not installed (docs/guide is missing).", 8000)
        return None
    g = getattr(window, "_guide", None)
    if g is None:
        g = window._guide = GuideWindow(folder, window)
    g.open_page(page)
    g.show()
    g.raise_()
    return g


def install_help(window) -> QAction:
    """Add *User guide* at the top of ``window``'s Help menu (created if missing); returns it."""
    menu = next((a.menu() for a in window.menuBar().actions()
                 if a.menu() is not None and a.menu().title().replace("&", "") == "Help"), None)
    if menu is None:
        menu = window.menuBar().addMenu("&Help")
    act = QAction("&User guide", window)
    act.setObjectName("action_guide")
    act.triggered.connect(lambda _=False: show_guide(window))
    first = menu.actions()[0] if menu.actions() else None
    menu.insertAction(first, act)
    if first is not None:
        menu.insertSeparator(first)
    window.actions_by_name["guide"] = act
    return act
