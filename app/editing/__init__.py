"""Editing in the window: File > Save / Save As / Export, Edit > Undo / Redo, the modified
marker, "Save changes?", autosave and recovery, the curve editor (over :mod:`core.editing`).

The window calls :func:`install_editing` once; everything else lives here.
"""

from .controller import EditingController


def install_editing(window) -> EditingController:
    """Add the editing menus and docks to ``window``; returns the controller."""
    return EditingController(window)


__all__ = ["EditingController", "install_editing"]
