"""Target picker: a bundled character, a character file (or a glTF/VRM avatar) or a BVH skeleton."""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QComboBox, QFileDialog

from core.model.characters import STANDARD, bundled_names

FILE_ITEM = "Character file..."
BVH_ITEM = "BVH skeleton..."


class TargetPicker(QComboBox):
    """Combo box of targets; emits ``targetChosen(spec)`` with a name or a file path."""

    targetChosen = Signal(str)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("targetPicker")
        self.setToolTip("Target character")
        self.setMinimumContentsLength(10)
        self._last = 0
        for n in bundled_names():
            if n != STANDARD:
                self.addItem(n, n)
        self.insertSeparator(self.count())
        self.addItem(FILE_ITEM, FILE_ITEM)
        self.addItem(BVH_ITEM, BVH_ITEM)
        self.activated.connect(self._on_activated)

    def current_spec(self) -> str:
        return str(self.itemData(self._last) or "")

    def set_spec(self, spec: str) -> None:
        """Select ``spec`` (a bundled name or a file path, added when new) without emitting."""
        k = self.findData(spec)
        if k < 0:
            k = 0
            self.insertItem(k, spec.rsplit("/", 1)[-1], spec)
            self.setItemData(k, spec, 3)  # tooltip role
        self.setCurrentIndex(k)
        self._last = k

    def choose_avatar(self) -> None:
        """File > Open avatar as target: a .glb / .gltf / .vrm file, emitted as the target."""
        path, _ = QFileDialog.getOpenFileName(self, "Open avatar as target", "",
                                              "Avatars (*.glb *.gltf *.vrm)")
        if path:
            self.targetChosen.emit(path)

    def _on_activated(self, k):
        data = self.itemData(k)
        if data in (FILE_ITEM, BVH_ITEM):
            filt = ("Character files and avatars (*.character.json *.json *.glb *.gltf *.vrm)"
                    if data == FILE_ITEM
                    else "BVH skeletons (*.bvh)")
            path, _ = QFileDialog.getOpenFileName(self, data.rstrip("."), "", filt)
            self.setCurrentIndex(self._last)
            if path:
                self.targetChosen.emit(path)
            return
        self._last = k
        self.targetChosen.emit(str(data))
