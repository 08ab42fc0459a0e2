"""The clip format (``*.sgclip``, JSON ``signretarget-clip``; see :mod:`core.model.clip`)."""

from __future__ import annotations

from ..io.progress import report
from ..model.clip import EXTENSION, load_clip
from .registry import Format, Loaded
from .sniff import json_format

TAG = "signretarget-clip"


def _load(path, units=None, mapping=None, progress=None) -> Loaded:
    clip = load_clip(path)
    report(progress, 1.0)
    return Loaded(clip)


def _save(path, clip, character=None, rig=None, units=None, header=True) -> list:
    clip.save(path)
    return []


FORMAT = Format(name="clip", label="SignRetarget clips", suffixes=(EXTENSION,), also=(".json",),
                sniff=lambda head: json_format(head, TAG), load_motion=_load, save_motion=_save)
