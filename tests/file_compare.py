"""Comparing generated clip files and libraries with committed ones, on any CPU.

A rebuilt file holds floats that went through scipy's SLSQP, numpy's BLAS and
numba's compiled code: another CPU, another OpenBLAS kernel
(``OPENBLAS_CORETYPE``) or another numba may round them differently, and a
value written to the file's rounding (0.01 degrees for the large library) can
then land one step away.  So a rebuilt file is compared with the committed one
by its meaning: everything but the angle and root tables exactly (format,
gloss, fps, frame count, DOF names, keyframes, contacts, provenance, the
index's entries), the tables value by value within the file's own rounding
plus one step.  Byte for byte only between two files written by the same
process on the same machine (:func:`assert_same_bytes`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

#: the numeric tables of a clip file (``frames``: degrees; ``root``: metres, then degrees)
TABLES = ("frames", "root")


def _tables(path, doc):
    out = {}
    for k in TABLES:
        if k in doc:
            a = np.asarray(doc[k], dtype=np.float64)
            assert a.ndim == 2 and np.isfinite(a).all(), f"{path.name}: {k} is not a finite table"
            out[k] = a
    return out


def clip_differences(got, want):
    """The absolute differences (flat array: degrees, and metres for root positions) between
    the numeric tables of two clip files, after asserting that everything else in them
    (every other field, the tables' shapes) is equal."""
    got, want = Path(got), Path(want)
    a, b = json.loads(got.read_text()), json.loads(want.read_text())
    ta, tb = _tables(got, a), _tables(want, b)
    rest_a = {k: v for k, v in a.items() if k not in TABLES}
    rest_b = {k: v for k, v in b.items() if k not in TABLES}
    assert rest_a == rest_b, f"{got.name}: fields other than the angles differ"
    assert ta.keys() == tb.keys(), f"{got.name}: tables {sorted(ta)} != {sorted(tb)}"
    out = [np.zeros(0)]
    for k in ta:
        assert ta[k].shape == tb[k].shape, f"{got.name}: {k} shape {ta[k].shape} != {tb[k].shape}"
        out.append(np.abs(ta[k] - tb[k]).ravel())
    return np.concatenate(out)


def clip_difference(got, want):
    """The largest of :func:`clip_differences` (0 for equal tables)."""
    d = clip_differences(got, want)
    return float(d.max()) if d.size else 0.0


def assert_clip_close(got, want, tolerance):
    """Everything but the tables equal, every table value within ``tolerance``; returns
    :func:`clip_differences`."""
    d = clip_differences(got, want)
    worst = float(d.max()) if d.size else 0.0
    assert worst <= tolerance, f"{Path(got).name}: a value is {worst:.3g} away (tolerance {tolerance:.3g})"
    return d


def rounding_tolerance(decimals):
    """The file's rounding plus one step: values written to ``decimals`` decimals may land one
    step away (0.01 for 2 decimals); a millionth of a step more for the binary value of the
    decimals (12.35 - 12.34 is 0.0100000000000007)."""
    return 10.0 ** -decimals * (1 + 1e-6)


def assert_library_close(got, want, tolerance, files=None):
    """The library folder ``got`` against ``want``: the same files, the index equal, every clip
    within ``tolerance`` (:func:`assert_clip_close`).  ``files``: only those names (a sample);
    the index is then compared entry by entry for them.  Returns {name: differences}."""
    got, want = Path(got), Path(want)
    names = sorted(p.name for p in want.iterdir() if p.is_file())
    mine = sorted(p.name for p in got.iterdir() if p.is_file())
    if files is None:
        assert mine == names
    else:
        assert set(mine) == set(files) | {"library.json"}, mine
    ia, ib = json.loads((got / "library.json").read_text()), json.loads((want / "library.json").read_text())
    if files is None:
        assert ia == ib, "library.json differs"
    else:
        assert {k: v for k, v in ia.items() if k != "entries"} == {k: v for k, v in ib.items() if k != "entries"}
        theirs = {e["file"]: e for e in ib["entries"]}
        for e in ia["entries"]:
            assert e == theirs[e["file"]], e["file"]
    return {n: assert_clip_close(got / n, want / n, tolerance) for n in mine if n != "library.json"}


def assert_same_bytes(a, b, pattern="*.sgclip"):
    """Two folders written in the same process (or run) hold the same files, byte for byte."""
    a, b = Path(a), Path(b)
    files = sorted(a.glob(pattern))
    assert files
    assert [p.name for p in files] == sorted(p.name for p in b.glob(pattern))
    for p in files:
        assert p.read_bytes() == (b / p.name).read_bytes(), p.name
