"""What ``signretarget info`` says about a BVH skeleton: convention, mapping, axes, units,
rest pose and where the imported character's sensitive points come from."""

from __future__ import annotations

from ..formats.bvh import reader as B
from ..model.skeleton import DIGITS
from .align import hand_tips
from .nohand import is_added_wrist
from .axes import stature
from .model import claims_project, import_skeleton, mapping_report
from .rest import rest_pose


def point_sources(sk) -> dict:
    """Point group -> what places it on a character built from this skeleton."""
    idx, names = sk.idx, sk.bvh.names
    out = {}
    for s, side in (("l", "left"), ("r", "right")):
        if sk.mapping.has_fingers(s):
            tips = [names[idx[f"{s}_{d}3"]] for d in DIGITS]
            out[f"{side} fingertips"] = f"End Sites (or tip joints) after {', '.join(tips)}"
            out[f"{side} knuckles and pads"] = "the finger bones' rest offsets and the fingertips"
        else:
            tips = hand_tips(sk, s)
            if tips:
                which = ", ".join(f"{nm} ({'thumb' if k == 'thumb' else ('index' if 'index' in nm.lower() else 'middle')} tip)"
                                  for k, (_, nm) in sorted(tips.items()))
                out[f"{side} fingertips"] = f"the file's fingertip points: end of {which}"
                out[f"{side} hand"] = "template scaled to the hand length (wrist to the fingertip point)"
            elif is_added_wrist(sk.bvh, idx[f"{s}_wrist"]):
                out[f"{side} hand"] = ("template scaled by the stature (no hand joint: the "
                                       "hand follows the forearm, fingers at rest)")
            else:
                out[f"{side} hand"] = "template scaled to the hand length (no finger joints)"
    if "head_top" in idx:
        out["head top"] = f"joint {names[idx['head_top']]}"
    else:
        head = sk.bvh.joints[idx["skullbase"]]
        out["head top"] = (f"End Site of {head.name}" if head.end_site is not None
                           else "0.15 m above the head joint (no head top in the file)")
    if "l_eye" in idx and "r_eye" in idx:
        out["eyes"] = (f"joints {names[idx['l_eye']]}, {names[idx['r_eye']]} (+12 mm forward); "
                       "brow, nose, mouth, chin and cheeks move with them")
    if "jaw" in idx and sk.tip(idx["jaw"]) is not None:
        out["chin"] = f"the end of the jaw bone {names[idx['jaw']]} (if at least 3 cm long)"
    out["face"] = "template scaled to the head height (head joint to head top)"
    return out


def describe_skeleton(bvh: B.Bvh, units=None, mapping=None) -> dict:
    """(the skeleton part of ``info`` for a BVH file, the :class:`ImportSkeleton` or None
    for our own layout)."""
    if claims_project(bvh) and mapping is None:
        return {"skeleton": "project", "convention": "SignRetarget project skeleton (ours)"}, None
    sk = import_skeleton(bvh, units, mapping)
    rep = mapping_report(sk)
    _, ends = sk.bvh.rest_end_sites()
    h, how = stature(sk.rest, sk.to_ours(ends), sk.idx["HumanoidRoot"])
    from ..errors import FormatError
    from .character import file_character      # the character's limits cover the file's motion
    try:
        _, limits = file_character(sk, "bvh")
    except FormatError:                         # the import says why, with its own message
        limits = None
    return {
        "skeleton": sk.kind,
        "convention": rep["title"],
        "units": sk.unit, "units_source": sk.units_source, "units_reason": sk.units_reason,
        "height_m": round(h, 4), "height_rule": how,
        "axes": {"up": sk.axes.up, "forward": sk.axes.forward,
                 "exact": bool(sk.axes.snapped)},
        "rest_pose": rest_pose(sk),
        "rest_from": sk.rest_source,
        "mapped": rep["mapped"],
        "ours_unmapped": rep["ours_unmapped"],
        "theirs_unused": rep["theirs_unused"],
        "notes": rep["notes"] + ([limits] if limits else []),
        "sensitive_points": point_sources(sk),
    }, sk
