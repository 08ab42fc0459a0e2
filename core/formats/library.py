"""The library format: a folder with a ``library.json`` (``signretarget-library``) and one
clip per word (see :mod:`core.model.library`)."""

from __future__ import annotations

from ..model.library import INDEX, load_library
from .registry import Format
from .sniff import json_format

TAG = "signretarget-library"

FORMAT = Format(name="library", label="SignRetarget libraries", filenames=(INDEX,), folder=True,
                sniff=lambda head: json_format(head, TAG),
                load_library=lambda path, progress=None: load_library(path, progress=progress))
