"""Bounded, strict reading of files and JSON text.

Limits (module constants, overridable per call):

* :data:`MAX_JSON_BYTES` -- a JSON file larger than this is refused before it is read;
* :data:`MAX_DEPTH` -- arrays/objects nested deeper than this are refused;
* :data:`MAX_NUMBER_CHARS` -- a number literal longer than this is refused (no
  5,000-digit integers), and so is any number whose value is not finite as a
  float (``1e400``);
* ``NaN``, ``Infinity`` and ``-Infinity`` literals are refused, and so are
  strings holding an unpaired UTF-16 surrogate (``"\\ud800"``), which could not
  be written back as UTF-8.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat

from ..errors import FormatError

MAX_JSON_BYTES = 256 * 1024 * 1024
MAX_DEPTH = 64
MAX_NUMBER_CHARS = 64

_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]|NaN|-?Infinity|-?[0-9][0-9.eE+-]*')


class _Refused(ValueError):
    """Raised inside the JSON hooks; carries the offending literal."""

    def __init__(self, token: str, why: str):
        super().__init__(why)
        self.token, self.why = token, why


def regular_file(path, what: str, max_bytes: int):
    """Open ``path`` for reading if it is a regular file of at most ``max_bytes``.

    Returns an open binary file object.  Devices, FIFOs, sockets and folders are
    refused without blocking (the file is opened non-blocking, then checked with
    ``fstat``); so are names the OS cannot take (NUL, unpaired surrogates, too
    long).  Every refusal is a :class:`FormatError` naming the file.
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise FormatError(f"cannot read {what}: {e.strerror or e}", path) from None
    except (ValueError, UnicodeError) as e:   # NUL byte, unencodable name
        raise FormatError(f"cannot read {what}: unusable file name ({e})", path) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise FormatError(f"cannot read {what}: {kind}", path)
        if st.st_size > max_bytes:
            raise FormatError(f"{what} is too large ({st.st_size} bytes, the limit is "
                              f"{max_bytes})", path)
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


#: after the size ``fstat`` gave, a file that still grows is read in steps of this
GROW_STEP = 1024 * 1024


def _read_bounded(f, max_bytes: int) -> bytes:
    """At most ``max_bytes + 1`` bytes of ``f``; allocates in proportion to the file
    (its size from ``fstat``, then :data:`GROW_STEP` at a time if it grew), never to
    the limit."""
    size = os.fstat(f.fileno()).st_size
    chunks, total = [], 0
    want = min(size, max_bytes) + 1
    while total <= max_bytes:
        b = f.read(min(want, max_bytes + 1 - total))
        if not b:
            break
        chunks.append(b)
        total += len(b)
        want = GROW_STEP
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)


def read_bytes(path, what: str, max_bytes: int = MAX_JSON_BYTES) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``; see :func:`regular_file`."""
    with regular_file(path, what, max_bytes) as f:
        try:
            data = _read_bounded(f, max_bytes)
        except OSError as e:
            raise FormatError(f"cannot read {what}: {e.strerror or e}", path) from None
        except MemoryError:
            raise FormatError(f"cannot read {what}: not enough memory", path) from None
    if len(data) > max_bytes:   # it grew while we read
        raise FormatError(f"{what} is too large (over {max_bytes} bytes)", path)
    return data


def _float(s: str) -> float:
    if len(s) > MAX_NUMBER_CHARS:
        raise _Refused(s, f"number too long ({len(s)} characters)")
    return float(s)   # 1e400 -> inf, reported with its field by _walk


def _int(s: str) -> int:
    if len(s) > MAX_NUMBER_CHARS:
        raise _Refused(s, f"number too long ({len(s)} characters)")
    return int(s)


def _nonfinite_token(t: str, depth: int) -> bool:
    try:
        return not math.isfinite(float(t))
    except ValueError:
        return False


def _line_of(text: str, want) -> int | None:
    """Line of the first token for which ``want(token, depth)`` is true (strings skipped)."""
    depth = 0
    for m in _TOKEN.finditer(text):
        t = m.group()
        if t in "[{":
            depth += 1
        elif t in "]}":
            depth -= 1
        if want(t, depth):
            return text.count("\n", 0, m.start()) + 1
    return None


def _bad_scalar(v) -> str | None:
    if isinstance(v, float) and not math.isfinite(v):
        return "non-finite number " + ("NaN" if math.isnan(v) else "Infinity (or out of range)") + \
            " is not allowed"
    if isinstance(v, str) and not _encodable(v):
        return "text holds an unpaired surrogate (not valid Unicode)"
    return None


def _walk(doc, max_depth: int):
    """(problem kind, field path, message) of the first defect of a decoded document, or None.

    Checks nesting depth, non-finite numbers and unencodable strings (keys too),
    without recursion.
    """
    stack = [(doc, 1, ())]
    while stack:
        v, d, where = stack.pop()
        if isinstance(v, (dict, list)) and d > max_depth:
            return "depth", where, f"nested deeper than {max_depth} levels"
        items = v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else ()
        for k, x in items:
            if isinstance(k, str) and not _encodable(k):
                return "surrogate", where, "a field name holds an unpaired surrogate"
            if isinstance(x, (dict, list)):
                stack.append((x, d + 1, where + (k,)))
            else:
                bad = _bad_scalar(x)
                if bad:
                    return ("number" if isinstance(x, float) else "surrogate"), where + (k,), bad
        if not items:
            bad = _bad_scalar(v)
            if bad:
                return ("number" if isinstance(v, float) else "surrogate"), where, bad
    return None


def _encodable(s: str) -> bool:
    try:
        s.encode("utf-8")
        return True
    except UnicodeEncodeError:
        return False


_LOCATE = {
    "number": _nonfinite_token,
    "surrogate": lambda t, d: t.startswith('"') and re.search(r"\\u[dD][89a-fA-F]", t) is not None,
}


def parse_json(text: str, path=None, what: str = "file", max_depth: int = MAX_DEPTH):
    """Decode JSON text strictly; every problem is a one-line FormatError with the line
    (and, for values, the field path)."""
    try:
        doc = json.loads(text, parse_float=_float, parse_int=_int, parse_constant=float)
    except json.JSONDecodeError as e:
        raise FormatError(f"invalid JSON in {what}: {e.msg}", path, e.lineno) from None
    except _Refused as e:
        line = _line_of(text, lambda t, d: t == e.token)
        raise FormatError(f"invalid JSON in {what}: {e.why}", path, line) from None
    except RecursionError:
        found = ("depth", (), f"nested deeper than {max_depth} levels")
    else:
        found = _walk(doc, max_depth)
    if found is None:
        return doc
    kind, where, why = found
    from .schema import field_path
    if kind == "depth":
        line = _line_of(text, lambda t, d: d > max_depth)
    else:
        line = _line_of(text, _LOCATE[kind])
    field = field_path(where)
    raise FormatError(f"invalid JSON in {what}: {field + ': ' if field else ''}{why}", path, line)


def load_json(path, what: str, schema=None, max_bytes: int = MAX_JSON_BYTES,
              max_depth: int = MAX_DEPTH):
    """Read, decode and (with ``schema``) validate a JSON file.

    Parameters
    ----------
    path : file to read (must be a regular file of at most ``max_bytes``)
    what : what the file is, for messages ("clip file", "review session")
    schema : a bundled schema name (``"clip"``, ``"character"``, ``"library"``),
        a JSON Schema dict, or None for no validation
    """
    data = read_bytes(path, what, max_bytes)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise FormatError(f"{what} is not UTF-8 text", path, line) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    doc = parse_json(text, path, what, max_depth)
    if schema is not None:
        from .schema import check
        check(doc, schema, path, what)
    return doc

