"""Argument types for numeric options: ranges checked by argparse, so a bad value is
``signretarget CMD: error: argument --lowpass: ...`` naming the option, exit 2
(issue 27.6: a low-pass of 0 is an error, not the default recipe)."""

from __future__ import annotations

import argparse
import math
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
