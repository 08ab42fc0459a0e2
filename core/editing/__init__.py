"""Editing of clips and characters without a GUI: documents, undoable commands, cleanup.

* :mod:`.document` -- :class:`Document` (a clip, its character, pins, retargeting
  settings, path, modified flag) and :func:`open_document`;
* :mod:`.stack` -- :class:`Command`, :class:`Macro`, :class:`CommandStack` (undo,
  redo, clean index, merging of drag steps, cap);
* :mod:`.commands` -- the edits (keys, interpolation, copy/paste, mirror, timing,
  poses, pins, sensitive points, whole-clip replacements);
* :mod:`.pose` -- pose editing: picking a joint or a spot on the body, keying one DOF,
  dragging a hand point by the arm IK, placing a sensitive point on the body;
* :mod:`.rotations` -- interpolation of joint rotations (slerp) back to DOF;
* :mod:`.filters` -- cleanup filters (low-pass, Savitzky-Golay, despike, gap
  filling, resampling, trimming);
* :mod:`.save` -- saving a document (file, library, retargeted version, BVH).

Typical use::

    doc = open_document(load_clip("eye.sgclip"))
    doc.stack.push(SetKeys(doc, [10], [dof("r_elbow_flexion")], [1.2]))
    doc.stack.undo()
"""

from .commands import (AddExtraPoint, AddPin, ApplyFilter, Block, DeleteKeys, EditError, EditPin,
                       Interpolate, Mirror, Paste, RemoveExtraPoint, RemovePin, ReplaceClip,
                       ScaleTiming, SetExtraPoint, SetKeys, SetPoint, SetPose, Trim, copy_range,
                       mirror_dof)
from ..model.character import ExtraPoint
from .document import Document, open_document
from .stack import Command, CommandStack, Macro

__all__ = ["AddExtraPoint", "AddPin", "ApplyFilter", "Block", "Command", "CommandStack",
           "DeleteKeys", "Document", "EditError", "EditPin", "ExtraPoint", "Interpolate",
           "Macro", "Mirror", "Paste", "RemoveExtraPoint", "RemovePin", "ReplaceClip",
           "ScaleTiming", "SetExtraPoint", "SetKeys", "SetPoint", "SetPose", "Trim", "copy_range",
           "mirror_dof", "open_document"]
