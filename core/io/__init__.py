"""One validation layer for every file the project reads.

Every loader goes through here, and so can new formats:

* :func:`read_bytes` -- a *regular* file, at most ``max_bytes`` long, read
  without following it into a device or a FIFO; problems become
  :class:`~core.errors.FormatError`.
* :func:`parse_json` / :func:`load_json` -- strict, bounded JSON: nesting depth,
  number length and magnitude are limited, ``NaN``/``Infinity`` literals and
  unpaired surrogates are refused, every decode problem is one ``FormatError``
  with the line.
* :func:`check` -- validate a document against a JSON Schema (a bundled schema
  name such as ``"clip"`` or a schema ``dict``); the first problem becomes a
  one-line ``FormatError`` naming the field path, e.g.
  ``a.sgclip: clip file: fps: must be a positive number``.
* :func:`contained_file` -- check a path named *inside* a data file: resolved
  (symlinks followed) within allowed folders, a regular file if it exists.
* :func:`fail` -- raise the same kind of error for a check done in code
  (cross-field rules a schema cannot state).

Example, for a format of one's own::

    from core import io
    SCHEMA = {"type": "object", "required": ["format"], "properties": {...}}
    doc = io.load_json(path, "review file", schema=SCHEMA)

Bundled schemas live in ``core/io/schemas/<name>.schema.json`` (Draft 2020-12);
a schema may use the keyword ``x-message`` (the text shown when that part
fails) and ``x-number-matrix`` (a fast check of a list of equal-length rows of
finite numbers, see :mod:`core.io.schema`).
"""

from .jsonio import (MAX_DEPTH, MAX_JSON_BYTES, MAX_NUMBER_CHARS, load_json, parse_json,
                     read_bytes, regular_file)
from .paths import contained_file, inside
from .schema import check, fail, schema

__all__ = ["MAX_DEPTH", "MAX_JSON_BYTES", "MAX_NUMBER_CHARS", "check", "contained_file", "fail",
           "inside", "load_json", "parse_json", "read_bytes", "regular_file", "schema"]
