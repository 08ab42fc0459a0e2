"""Exporting a document's word onto the user's own rig (a BVH skeleton), as
``signretarget retarget IN --target RIG.bvh -o OUT.bvh --layout rig`` does.

The rig's BVH gives the character the word is retargeted onto
(:func:`core.formats.bvh.convert.character_from_bvh`); the result is written on the
rig's own skeleton -- its joint names, tree, offsets, channel orders, unit and
axes -- by :func:`core.skeletons.rig.write_on_rig` (atomic).
"""

from __future__ import annotations

from pathlib import Path

from ..io.progress import run_to_end
from .save import BVH, with_extension


def rig_character(rig, units=None):
    """The character built from the rig's BVH (path), the one the word is retargeted onto."""
    from .. import formats
    return formats.load_character(rig, units)


def export_on_rig_steps(clip, source, rig, path, motion=None, settings=None, units=None,
                        root_convention="auto"):
    """Generator: yields (done, total) while retargeting; returns (path written, notes).

    Parameters
    ----------
    clip : the word on ``source`` (radians)
    source : its character
    rig : path of the rig's BVH file
    path : the output (``.bvh`` added when missing)
    motion : a clip already on the rig's character (the window's retargeted result
        when the rig is its target); None retargets ``clip`` here
    settings : :class:`core.retarget.RetargetSettings` (``method="direct"`` copies the
        joint angles instead of retargeting)
    units : the rig's unit (``m``, ``cm``, ``mm``, ``inch``, ``cmu`` or metres per unit;
        None: inferred)
    root_convention : how the hips' position is written (``auto``: the rig's own;
        ``absolute``, ``displacement``, ``ground``: see
        :func:`core.skeletons.rig.choose_convention`), as ``--root-convention``
    """
    from ..skeletons.rig import write_on_rig
    out = with_extension(path, BVH)
    target = rig_character(rig, units)
    if motion is None:
        from ..retarget import RetargetSettings, retarget_steps
        result = yield from retarget_steps(clip, source, target, settings or RetargetSettings())
        motion = result.clip
    notes = write_on_rig(out, motion, target, rig, units, root_convention=root_convention)
    return out, notes


def export_on_rig(clip, source, rig, path, **kw) -> tuple:
    """:func:`export_on_rig_steps` run to the end: (path written, notes)."""
    return run_to_end(export_on_rig_steps(clip, source, rig, path, **kw))


def same_file(a, b) -> bool:
    """Whether two paths name the same existing file."""
    try:
        return bool(a) and bool(b) and Path(a).resolve().samefile(Path(b).resolve())
    except OSError:
        return False
