"""Plausibility checks after a BVH import, never silent (issue 22, item 8).

:func:`check_bvh` runs the checks of :mod:`core.model.plausibility` on a file as it is
read (the import model's axes and unit, position channels replacing the offsets):
stature, an implausible inferred unit, upright, arms on the shoulders, jumps of the
hips, stretching bones.  ``info``, ``retarget``, ``batch`` and the window show what it
finds as warnings; ``--strict`` makes them errors
(:func:`core.model.plausibility.strict_error`).
"""

from __future__ import annotations

import numpy as np

from . import reader as B
from ...model import plausibility as P


def check_bvh(bvh: B.Bvh, sk=None, units=None, world=None) -> list:
    """[:class:`~core.model.plausibility.Finding`] of a read BVH file.

    ``sk``: its :class:`core.skeletons.model.ImportSkeleton` (None: our own layout, or
    built here; a skeleton that cannot be mapped is checked for its size only);
    ``world``: its world pose in our axes and metres when already computed.
    """
    from ...skeletons.axes import stature
    from ...skeletons.model import claims_project, import_skeleton
    from ...errors import FormatError
    if not bvh.joints:
        return []
    if sk is None and not claims_project(bvh):
        try:
            sk = import_skeleton(bvh, units)
        except FormatError:
            sk = None
            unit, scale, src, why = B.resolve_units(bvh, units)
            h = bvh.stature()[0] * scale
            return P.check_stature(h, B.UNIT_WORDS.get(unit, f"{scale:g} m units"))
    if sk is not None:
        unit, scale, src, why = sk.unit, sk.scale, sk.units_source, sk.units_reason
        idx, rest = sk.idx, sk.rest
        _, ends = bvh.rest_end_sites()
        ends = sk.to_ours(ends).reshape(-1, 3)
        W = world if world is not None else (sk.world() if bvh.n_frames else None)
    else:
        unit, scale, src, why = B.resolve_units(bvh, units)
        idx = {n: i for i, n in enumerate(bvh.names)}
        rest = bvh.rest_positions() * scale
        ends = bvh.rest_end_sites()[1] * scale
        W = world if world is not None else (bvh.world(scale) if bvh.n_frames else None)
    words = B.UNIT_WORDS.get(unit, f"units of {scale:g} m")
    hips = idx["HumanoidRoot"]
    h, _ = stature(rest, ends, hips)
    out = P.check_stature(h, words)
    if not out and src == "inferred" and "implausible" in why:
        out.append(P.Finding("units", f"read as {words} the figure is {h:.2f} m tall, "
                                      f"implausible for an adult: check the unit (--units: "
                                      f"{', '.join(B.UNITS)} or metres per unit)"))
    if "skullbase" in idx and {"l_shoulder", "r_shoulder"} <= set(idx):
        top = max(float(rest[:, 1].max()), float(ends[:, 1].max()) if ends.size else -np.inf)
        out += P.check_shoulders(rest[hips], top, rest[idx["skullbase"]],
                                 {s: rest[idx[f"{s}_shoulder"]] for s in "lr"}, h)
    if W is not None and bvh.n_frames:
        if "skullbase" in idx:
            out += P.check_upright(W.positions[:, hips], W.positions[:, idx["skullbase"]])
        out += P.check_jumps(W.positions[:, hips], bvh.fps,
                             f"the hips ({bvh.names[hips]!r})")
    carriers, i = set(), hips          # the hips and the joints above carry root motion
    while i >= 0:
        carriers.add(bvh.names[i])
        i = bvh.joints[i].parent
    stretch = [s for s in bvh.stretching_bones() if s[0] not in carriers]
    if stretch:
        names = ", ".join(f"{n} ({lo * scale:.3g}-{hi * scale:.3g} m)" for n, lo, hi in stretch[:4])
        out.append(P.Finding("stretching", f"{len(stretch)} bone(s) change length by more than "
                                           f"5 % over the clip (position channels): {names}"
                                           + (" ..." if len(stretch) > 4 else "")
                                           + "; the retarget keeps the rest lengths"))
    return out


def check_file(path, units=None, mapping=None) -> list:
    """:func:`check_bvh` of a BVH file (read errors raise as usual)."""
    from ...skeletons.model import claims_project, import_skeleton
    bvh = B.read_bvh(path)
    sk = None
    if mapping is not None or not claims_project(bvh):
        from ...errors import FormatError
        try:
            sk = import_skeleton(bvh, units, mapping)
        except FormatError:
            sk = None
    return check_bvh(bvh, sk, units)
