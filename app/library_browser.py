"""Library browser: the words of a sign library with search and contact-class filter."""

from __future__ import annotations

from PySide6.QtCore import QEvent, Qt, Signal
from PySide6.QtWidgets import (QComboBox, QLabel, QLineEdit, QTreeWidget, QTreeWidgetItem,
                               QVBoxLayout, QWidget)

from core.model.clip import CONTACT_CLASSES

from .explain import CONTACT_TIPS

COLUMNS = ("Gloss", "Meaning", "Contact", "Frames")


def describe(library) -> str:
    """What the library holds: how many words, on which character, retargeted or recorded."""
    text = f"{len(library)} words on {library.character}"
    prov = library.provenance if isinstance(library.provenance, dict) else {}
    if prov.get("kind") == "retargeted":
        method = {"paper": "contacts kept", "direct": "joint angles copied"}.get(prov.get("method"), "")
        text += f", retargeted from {prov.get('source') or 'the standard character'}"
        text += f" ({method})" if method else ""
    return text


class LibraryBrowser(QWidget):
    """Lists a :class:`core.model.library.Library`; emits ``entryActivated(Entry)`` on open."""

    entryActivated = Signal(object)
    libraryChanged = Signal(object)  # the Library shown (or None), after set_library

    def __init__(self, parent=None):
        super().__init__(parent)
        self.library = None
        self.extra_filters = []   # callables Entry -> bool that must all pass (e.g. app.review's filter)
        self.open_gloss = ""
        self.title = QLabel("No library", self)
        self.title.setWordWrap(True)
        self.search = QLineEdit(self, objectName="librarySearch")
        self.search.setPlaceholderText("Search gloss or meaning")
        self.search.setClearButtonEnabled(True)
        self.search.textChanged.connect(self._filter)
        self.search.returnPressed.connect(self.open_first_match)
        self.search.installEventFilter(self)
        self.contact = QComboBox(self, objectName="contactFilter")
        self.contact.addItem("All contact classes", "")
        for c in CONTACT_CLASSES:
            self.contact.addItem(c, c)
            self.contact.setItemData(self.contact.count() - 1, CONTACT_TIPS.get(c, ""), Qt.ToolTipRole)
        self.contact.setToolTip("Show only the words of one contact class (hover over a class for what it means)")
        self.contact.currentIndexChanged.connect(self._filter)
        self.tree = QTreeWidget(self, objectName="libraryTree")
        self.tree.setHeaderLabels(COLUMNS)
        self.tree.setRootIsDecorated(False)
        self.tree.setAlternatingRowColors(True)
        self.tree.setSortingEnabled(True)
        self.tree.sortByColumn(0, Qt.AscendingOrder)
        self.tree.itemActivated.connect(self._activated)
        self.empty_hint = QLabel(self)
        self.empty_hint.setWordWrap(True)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        for w in (self.title, self.search, self.contact, self.tree, self.empty_hint):
            lay.addWidget(w)

    def set_library(self, library, hint: str = "") -> None:
        """Show ``library`` (``None``: empty, with ``hint`` explaining why)."""
        self.library = library
        self.tree.clear()
        if library is None or not len(library):
            self.title.setText(f"<b>{library.name}</b>" if library is not None else "No library")
            self.empty_hint.setText(hint or "This library has no words. Open a clip or a BVH file "
                                    "with File > Open, or another library with File > Open Library.")
            self.empty_hint.show()
            self.libraryChanged.emit(library)
            return
        self.empty_hint.hide()
        self.title.setText(f"<b>{library.name}</b> &mdash; {describe(library)}")
        self.tree.setSortingEnabled(False)
        for e in library.entries:
            it = QTreeWidgetItem([e.gloss, e.meaning, e.contact_class, str(e.frames)])
            it.setData(0, Qt.UserRole, e)
            it.setToolTip(1, e.meaning)
            it.setToolTip(2, CONTACT_TIPS.get(e.contact_class, ""))
            self.tree.addTopLevelItem(it)
        self.tree.setSortingEnabled(True)
        for c in range(len(COLUMNS)):
            self.tree.resizeColumnToContents(c)
        self.tree.setColumnWidth(1, min(self.tree.columnWidth(1), 105))
        self._filter()
        self.libraryChanged.emit(library)

    def visible_glosses(self) -> list[str]:
        return [self.tree.topLevelItem(i).text(0) for i in range(self.tree.topLevelItemCount())
                if not self.tree.topLevelItem(i).isHidden()]

    def select(self, gloss: str) -> None:
        """Select and open the word ``gloss``."""
        for i in range(self.tree.topLevelItemCount()):
            it = self.tree.topLevelItem(i)
            if it.text(0).lower() == gloss.lower():
                self.tree.setCurrentItem(it)
                self._activated(it)
                return
        raise KeyError(f"no word {gloss!r} in the library")

    def open_first_match(self) -> None:
        """Enter in the search box: open the selected visible word, else the first match."""
        it = self.tree.currentItem()
        if it is None or it.isHidden():
            it = self._first_visible()
        if it is not None:
            self.tree.setCurrentItem(it)
            self._activated(it)

    def _first_visible(self):
        for i in range(self.tree.topLevelItemCount()):
            it = self.tree.topLevelItem(i)
            if not it.isHidden():
                return it
        return None

    def eventFilter(self, obj, event):
        """Down in the search box moves to the first match in the list."""
        if obj is self.search and event.type() == QEvent.KeyPress and event.key() == Qt.Key_Down:
            it = self._first_visible()
            if it is not None:
                self.tree.setFocus()
                self.tree.setCurrentItem(it)
            return True
        return super().eventFilter(obj, event)

    def mark_open(self, gloss: str) -> None:
        """Select the word ``gloss`` (the open clip) without opening it; "" clears the selection."""
        self.open_gloss = gloss
        self.tree.blockSignals(True)
        self.tree.clearSelection()
        for i in range(self.tree.topLevelItemCount()):
            it = self.tree.topLevelItem(i)
            if gloss and it.text(0).lower() == gloss.lower():
                self.tree.setCurrentItem(it)
                self.tree.scrollToItem(it)
                break
        self.tree.blockSignals(False)

    def _filter(self, *_):
        text = self.search.text().strip().lower()
        cls = self.contact.currentData()
        for i in range(self.tree.topLevelItemCount()):
            it = self.tree.topLevelItem(i)
            e = it.data(0, Qt.UserRole)
            ok = (not text or text in e.gloss.lower() or text in e.meaning.lower()) and \
                 (not cls or e.contact_class == cls) and all(f(e) for f in self.extra_filters)
            it.setHidden(not ok)

    def refilter(self) -> None:
        """Apply the filters again (after an extra filter changed)."""
        self._filter()

    def _activated(self, item, _col=0):
        self.entryActivated.emit(item.data(0, Qt.UserRole))
