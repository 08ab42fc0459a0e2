"""Which convention a BVH's joint names follow (the name-only part of :mod:`core.skeletons`).

The mapping itself -- name tables per convention (``core/skeletons/conventions``),
normalisation of namespaces, prefixes and side markers, the structural
fallback, mapping files -- lives in :mod:`core.skeletons`; tables in
``docs/bvh.md``.
"""

from __future__ import annotations

from ...model.skeleton import JOINT_NAMES
from ...skeletons.conventions import by_names
from ...skeletons.names import strip_namespace


def bare(name: str) -> str:
    """Joint name without namespace or known prefix, lower case: ``mixamorig:Hips`` -> ``hips``."""
    return strip_namespace(name).lower()


def skeleton_kind(names) -> str:
    """``project``, a convention name (``mixamo``, ``unreal`` ...) or ``unknown`` (no name
    table applies; the import then tries the tree's structure)."""
    names = list(names)
    if set(names) == set(JOINT_NAMES):
        return "project"
    m, _ = by_names(names)
    return m.kind if m is not None else "unknown"


def find(names, joint: str) -> int | None:
    """Index of a BVH joint by bare name, or None."""
    for i, n in enumerate(names):
        if bare(n) == joint.lower():
            return i
    return None
