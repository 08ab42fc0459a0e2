"""Argument types for numeric options: ranges checked by argparse, so a bad value is
``signretarget CMD: error: argument --lowpass: ...`` naming the option, exit 2
(issue 27.6: a low-pass of 0 is an error, not the default recipe)."""

from __future__ import annotations

import argparse
import math
import os
import re


def number(lo=None, hi=None, lo_open=False, hi_open=False, integer=False, unit=""):
    """An argparse ``type``: a finite number (a whole number with ``integer``) within
    ``lo``..``hi`` (``lo_open``/``hi_open``: the bound itself excluded)."""
    def parse(text):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be {'a whole number' if integer else 'a number'}, got {text!r}") from None
        if not math.isfinite(v) or (lo is not None and (v < lo or (lo_open and v == lo))) \
                or (hi is not None and (v > hi or (hi_open and v == hi))):
            raise argparse.ArgumentTypeError(f"must be {_range()}, got {text!r}")
        return v

    def _range():
        u = f" {unit}" if unit else ""
        if lo is not None and hi is not None:
            return (f"{'more than' if lo_open else 'at least'} {lo:g}{u} and "
                    f"{'less than' if hi_open else 'at most'} {hi:g}{u}")
        if lo is not None:
            return f"{'more than' if lo_open else 'at least'} {lo:g}{u}"
        if hi is not None:
            return f"{'less than' if hi_open else 'at most'} {hi:g}{u}"
        return "a finite number"

    parse.__name__ = "whole number" if integer else "number"
    return parse


def allow_negative_values(parser: argparse.ArgumentParser, pattern: str) -> None:
    """Let option values that start with '-' and match ``pattern`` (as ``-1:-1``) be
    given as ``--opt -1:-1``, not only ``--opt=-1:-1`` (argparse reads them as options
    otherwise).  Uses argparse's negative-number matcher; harmless where it is absent."""
    if hasattr(parser, "_negative_number_matcher"):
        old = parser._negative_number_matcher.pattern
        parser._negative_number_matcher = re.compile(f"(?:{old})|(?:{pattern})")


def strict_or_warn(warnings, strict: bool) -> None:
    """The plausibility warnings ``[(path, message)]`` of a command's inputs: with
    ``--strict`` the first is an error naming its file (and how many more there are),
    else each is one ``warning: PATH: message`` line on stderr."""
    import sys
    from ..errors import FormatError
    if warnings and strict:
        path, first = warnings[0]
        raise FormatError(f"implausible: {first}" + (f" (and {len(warnings) - 1} more)"
                                                     if len(warnings) > 1 else "")
                          + " [--strict]", path)
    for path, w in warnings:
        print(f"warning: {path}: {w}", file=sys.stderr)


def add_root_convention(p: argparse.ArgumentParser) -> None:
    """``--root-convention``: how the root is written on a BVH rig (retarget, convert)."""
    from ..skeletons.rig import ROOT_CONVENTIONS
    p.add_argument("--root-convention", choices=ROOT_CONVENTIONS, default="auto",
                   help="BVH output on a rig: how the hips' position is written. 'auto' "
                        "(default): as the rig keeps it (see signretarget info RIG.bvh); "
                        "'absolute': the absolute position in the channels, replacing the "
                        "OFFSET (stands in Blender, bvhio, MotionBuilder); 'displacement': a "
                        "displacement from the OFFSET (tools that add the two); 'ground': on "
                        "the rig's ground bone")


def is_bvh_rig(ref) -> bool:
    """Whether the character reference ``ref`` (a name, a path, a Character) is a BVH file
    that results can be written on as a rig."""
    from .. import formats
    if not isinstance(ref, (str, os.PathLike)):
        return False
    f = formats.rig_format(ref)
    return f is not None and f.name == "bvh"


def bvh_rig_warnings(ref, units=None) -> list:
    """[(path, message)] of the plausibility checks of a character that is a BVH file
    (a target or a rig; :mod:`core.formats.bvh.plausibility`), [] for any other."""
    if not is_bvh_rig(ref):
        return []
    from ..formats.bvh.plausibility import check_file
    return [(ref, f.message) for f in check_file(ref, units)]


def rig_root_warning(path, units=None, choice="auto") -> str | None:
    """The one-line warning of a BVH rig that keeps its height in OFFSET (a displacement
    rig, which Blender and bvhio show too low), unless ``choice`` names a convention."""
    if choice not in (None, "auto"):
        return None
    from ..skeletons.rig import rig_displacement_warning
    return rig_displacement_warning(path, None if units == "auto" else units)


def save_on_rig(path, clip, character, rig, units=None, choice="auto") -> list:
    """Write ``clip`` on the rig ``rig`` (its own skeleton) to ``path``, the root in the
    ``--root-convention`` ``choice`` (a BVH rig; any other rig takes only ``auto``);
    returns the writer's notes."""
    from .. import formats
    from ..errors import FormatError
    if is_bvh_rig(rig):
        from ..skeletons.rig import write_on_rig
        return write_on_rig(path, clip, character, rig, None if units == "auto" else units,
                            root_convention=choice or "auto")
    if choice not in (None, "auto"):
        raise FormatError(f"--root-convention {choice} applies to a BVH rig only", rig)
    return formats.save_motion(path, clip, character, rig=rig, units=units)
