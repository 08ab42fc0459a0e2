"""The BVH format's registry entry: motion (onto the file's own skeleton), characters (a
BVH skeleton as a rig) and writing (on our skeleton, or on a rig's own).

The conversion (:mod:`.convert`, built on :mod:`core.skeletons`) is imported when a file
is read or written, so listing the formats (``--help``, dialogs) stays cheap."""

from __future__ import annotations

from ..registry import Format, Loaded


def _sniff(head: bytes) -> bool:
    return head.lstrip(b"\xef\xbb\xbf \t\r\n").upper().startswith(b"HIERARCHY")


def _load_motion(path, units=None, mapping=None, progress=None) -> Loaded:
    from .convert import clip_from_bvh
    return Loaded(*clip_from_bvh(path, units=units, mapping=mapping, progress=progress))


def _load_character(path, units=None):
    from .convert import character_from_bvh
    return character_from_bvh(path, units=units)


def _save(path, clip, character, rig=None, units=None, header=True) -> list:
    if rig is not None:
        from ...skeletons.rig import write_on_rig
        return write_on_rig(path, clip, character, rig, units)
    from .convert import write_clip_bvh
    write_clip_bvh(path, clip, character, units=units or "m", header=header)
    return []


FORMAT = Format(name="bvh", label="BVH motion capture", suffixes=(".bvh",), sniff=_sniff,
                load_motion=_load_motion, load_character=_load_character, save_motion=_save)
