"""The character format (``*.character.json``, JSON ``signretarget-character``; see
:mod:`core.model.character`)."""

from __future__ import annotations

from ..model.characters import load_file
from .registry import Format
from .sniff import json_format

TAG = "signretarget-character"


def _load(path, units=None):
    return load_file(path)


FORMAT = Format(name="character", label="SignRetarget characters", suffixes=(".character.json",),
                sniff=lambda head: json_format(head, TAG), load_character=_load)
