"""Joint-name normalisation, done once for every convention.

A BVH joint name such as ``mixamorig1:LeftHandIndex1``, ``Armature|upperarm_l``,
``DEF-upper_arm.L.001`` or ``RightInHandIndex`` is reduced to a list of
candidate *keys* ``(side, stem)``: ``side`` is ``"l"``, ``"r"`` or None and
``stem`` is the rest of the name in lower case without separators
(``_ - . space``).  Namespaces (up to the last ``:`` or ``|``) and the
prefixes listed in ``conventions/_prefixes.json`` are dropped first.

Side markers recognised (case-insensitive unless noted): ``Left``/``Right`` at
the start or the end; ``L_``, ``l_``, ``L.``, ``L `` at the start; ``_l``,
``.L``, ``_R``, `` R`` at the end or before a numeric suffix (``.L.001``);
an upper-case ``L``/``R`` before an upper-case letter (``LHipJoint``,
``RThumb``) and a lower-case ``l``/``r`` before an upper-case letter
(``lCollar``).  A lower-case ``l``/``r`` glued to a lower-case word
(``lhumerus``) is only a weaker candidate, tried after the others.  The last
candidate is always the whole name without a side, so a table can also list a
name that merely looks sided (``LowerBack``).
"""

from __future__ import annotations

import json
import re
from functools import lru_cache
from pathlib import Path

HERE = Path(__file__).resolve().parent / "conventions"
_SEP = re.compile(r"[_\-. ]+")

_SIDE_RULES = (
    re.compile(r"^(?P<s>left|right)(?P<rest>.*)$", re.I),
    re.compile(r"^(?P<rest>.*?)(?P<s>left|right)$", re.I),
    re.compile(r"^(?P<s>[lr])[_. \-](?P<rest>.+)$", re.I),
    re.compile(r"^(?P<rest>.+?)[_. \-](?P<s>[lr])(?P<num>[_. \-]\d+)?$", re.I),
    re.compile(r"^(?P<s>[LR])(?P<rest>[A-Z].*)$"),
    re.compile(r"^(?P<s>[lr])(?P<rest>[A-Z].*)$"),
    re.compile(r"^(?P<s>[lr])(?P<rest>[a-z]{3,}.*)$"),
)


@lru_cache(maxsize=1)
def _prefixes():
    data = json.loads((HERE / "_prefixes.json").read_text(encoding="utf-8"))
    return tuple(re.compile(p, re.I) for p in data["prefixes"])


def strip_namespace(name: str) -> str:
    """``mixamorig:Hips`` -> ``Hips``, ``Armature|Hips`` -> ``Hips``, then known prefixes."""
    n = re.split(r"[:|]", name.strip())[-1].strip()
    for rx in _prefixes():
        m = rx.match(n)
        if m and m.end() < len(n):
            n = n[m.end():]
            break
    return n


def stem(text: str) -> str:
    """Lower case, separators removed: ``upper_arm.001`` -> ``upperarm001``."""
    return _SEP.sub("", text).lower()


@lru_cache(maxsize=4096)
def keys(name: str) -> tuple:
    """Candidate ``(side, stem)`` keys of a joint name, the most likely first."""
    n = strip_namespace(name)
    out = []
    for rx in _SIDE_RULES:
        m = rx.match(n)
        if not m:
            continue
        rest = m.group("rest") + (m.groupdict().get("num") or "")
        st = stem(rest)
        if st:
            k = (m.group("s")[0].lower(), st)
            if k not in out:
                out.append(k)
    whole = (None, stem(n))
    if whole not in out:
        out.append(whole)
    return tuple(out)


def side_of(name: str):
    """The side (``"l"``/``"r"``) of the most likely key, or None."""
    return keys(name)[0][0]
