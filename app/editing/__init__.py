"""Editing in the window: File > Save / Save As / Export, Edit > Undo / Redo, the modified
marker, "Save changes?", autosave and recovery, the curve editor, pose mode in the viewport
(over :mod:`core.editing`).

The window calls :func:`install_editing` once; everything else lives here.
"""

from .controller import EditingController


def install_editing(window) -> EditingController:
    """Add the editing menus and docks to ``window``; returns the controller (its pose
    mode is ``controller.pose``)."""
    from .pose_mode import install_pose_mode
    controller = EditingController(window)
    controller.pose = install_pose_mode(controller)
    return controller


__all__ = ["EditingController", "install_editing"]
