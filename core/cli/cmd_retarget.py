"""signretarget retarget: retarget a clip (or BVH) onto another character."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from .. import formats
from ..errors import FormatError
from .options import add_root_convention


def register(sub):
    p = sub.add_parser(
        "retarget", help="retarget a clip or BVH file onto a target character",
        description="Retarget IN (a .sgclip clip or a .bvh file) from the source character to "
                    "the target, preserving the key sensitive-point relations (Ge et al. 2005), "
                    "and write OUT (.sgclip or .bvh).",
        epilog=f"IN: {formats.help_text('load_motion', '; ')}. OUT: "
               f"{formats.help_text('save_motion', '; ')}. --source, --target: a bundled name or "
               f"{formats.help_text('load_character', '; ')}.")
    p.add_argument("input", metavar="IN")
    p.add_argument("--target", required=True, metavar="NAME|FILE",
                   help="bundled character name, character file or BVH skeleton")
    p.add_argument("--source", metavar="NAME|FILE",
                   help="source character (default: the clip's own character, else Joe)")
    p.add_argument("--method", choices=["paper", "direct"], default="paper",
                   help="paper: sensitive-point mapping + IK (default); direct: copy joint angles")
    p.add_argument("-o", "--output", required=True, metavar="OUT")
    p.add_argument("--report", metavar="FILE.json", help="write per-frame diagnostics as JSON")
    p.add_argument("--independent", action="store_true",
                   help="solve every frame independently, as the paper (no temporal coherence)")
    p.add_argument("--units", type=unit, default="auto", metavar="UNIT",
                   help="length unit of BVH input and target: m, cm, mm, inch, cmu (1/0.45 "
                        "inch) or metres per unit (default: inferred)")
    p.add_argument("--mapping", metavar="FILE.json",
                   help="mapping file for a third-party BVH input (see signretarget info "
                        "--write-mapping)")
    p.add_argument("--layout", choices=["rig", "project"],
                   help="BVH output: 'rig' writes on the target BVH's own skeleton (its names, "
                        "tree, offsets, channel orders, unit, rest pose; the default when "
                        "--target is a .bvh file), 'project' on our 40-joint skeleton")
    add_root_convention(p)
    p.add_argument("--strict", action="store_true",
                   help="BVH: a failed plausibility check (stature, unit, upright, arms on the "
                        "shoulders, jumps, stretching bones) is an error (exit 2), not a warning")
    p.set_defaults(func=run)


def unit(text):
    """--units: auto, m, cm, mm, inch, cmu (1/0.45 inch) or metres per unit."""
    from ..formats.bvh.reader import units_value
    return units_value(text)


def _json_safe(x):
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, np.ndarray):
        return _json_safe(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else round(float(x), 9)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def report_dict(result) -> dict:
    out = {"source": result.clip.provenance.get("source"), "target": result.clip.character,
           "frames": result.clip.n_frames, "settings": result.clip.provenance.get("settings"),
           "summary": summary(result), "frames_detail": []}
    for i in range(result.clip.n_frames):
        out["frames_detail"].append(_json_safe(result.frame_info(i)))
    return out


def summary(result) -> dict:
    d = result.diagnostics
    s = {}
    for side in ("l", "r"):
        a = d.get(side)
        if not a:
            continue
        ke = a["key_error"][np.isfinite(a["key_error"])]
        G = a["G"][np.isfinite(a["G"])]
        s[side] = {"solved_frames": int(a["solved"].sum()),
                   "max_key_error_mm": float(ke.max() * 1000) if ke.size else 0.0,
                   "min_G": float(G.min()) if G.size else None,
                   "mean_G": float(G.mean()) if G.size else None,
                   "unreachable_frames": int(a["unreachable"].sum()),
                   "clamped_frames": int(a["clamped"].sum())}
    s["invalid_input_frames"] = int(np.sum(d.get("invalid_input", [])))
    return _json_safe(s)


def run(args):
    from ..retarget import RetargetSettings, retarget
    from ..io.atomic import write_json_atomic
    clip, own, rep = formats.load_motion(args.input, args.units, args.mapping)
    units = None if args.units == "auto" else args.units
    warnings = [(args.input, w["message"]) for w in ((rep or {}).get("warnings") or [])]
    from .options import bvh_rig_warnings, is_bvh_rig, save_on_rig, strict_or_warn
    warnings += bvh_rig_warnings(args.target, units)
    strict_or_warn(warnings, args.strict)
    source = (formats.load_character(args.source, units) if args.source
              else (own or formats.load_character(clip.character or "Joe")))
    target = formats.load_character(args.target, units)
    out = Path(args.output)
    if out.suffix.lower() not in formats.suffixes("save_motion"):
        raise FormatError(f"output must end in {' or '.join(formats.suffixes('save_motion'))}", out)
    if args.root_convention != "auto":          # before the solve: nothing to write it on
        if not is_bvh_rig(args.target) or _rig(args, out) is None:
            raise FormatError(f"--root-convention {args.root_convention} needs a BVH rig to "
                              "write on (--target RIG.bvh and a .bvh output)", out)
    settings = RetargetSettings(method=args.method, smooth=not args.independent)
    res = retarget(clip, source, target, settings)   # keeps clip.root, scaled (core.model.root)
    if getattr(target, "source", "") != "bundled" and Path(args.target).is_file():
        res.clip.character = str(Path(args.target).resolve())   # a file: get_character rebuilds it
    rig = _rig(args, out)
    if rig is None and _on_avatar_skeleton(args, out):      # a BVH on an avatar's own skeleton
        from ..formats.gltf.export import write_bvh_on_avatar
        rig, notes = args.target, write_bvh_on_avatar(out, res.clip, target, args.target)
    elif rig is not None:
        notes = save_on_rig(out, res.clip, target, rig, units, args.root_convention)
    else:
        notes = formats.save_motion(out, res.clip, target)
    if args.report:
        write_json_atomic(args.report, report_dict(res), indent=None)
    s = summary(res)
    parts = [f"retargeted {clip.gloss or Path(args.input).name!r} ({clip.n_frames} frames) "
             f"{source.name} -> {target.name} [{args.method}] -> {out}"]
    for side, name in (("r", "right"), ("l", "left")):
        if side in s and s[side]["solved_frames"]:
            v = s[side]
            parts.append(f"  {name} arm: {v['solved_frames']} frames solved, max key error "
                         f"{v['max_key_error_mm']:.4f} mm, min G {v['min_G']:.3f}, "
                         f"{v['unreachable_frames']} unreachable, {v['clamped_frames']} clamped")
    if s.get("invalid_input_frames"):
        parts.append(f"  {s['invalid_input_frames']} input frames held NaN/inf and were replaced")
    if clip.root is not None:
        parts.append(f"  root motion kept, scaled by the hip heights ({target.name} / {source.name})")
    warning = None
    if rig is not None:
        parts.append(f"  written on the skeleton of {args.target}")
        if is_bvh_rig(rig):
            conv, warning = _rig_root(rig, units, args.root_convention)
            if conv:
                parts.append(f"  root: {conv}")
    parts += [f"  note: {n}" for n in notes]
    print("\n".join(parts), file=sys.stdout)
    if warning:
        print(f"warning: {rig}: {warning}", file=sys.stderr)
    return 0


def _rig_root(rig, units, choice="auto") -> tuple:
    """(How the root was written on the rig (core.skeletons.rig.root_convention, or the
    --root-convention chosen), or ""; the displacement rig's warning or None), from one
    reading of the rig."""
    from ..formats.bvh.reader import read_bvh
    from ..skeletons.model import import_skeleton
    from ..skeletons.rig import choose_convention, displacement_warning, root_convention
    b = read_bvh(rig)
    sk = import_skeleton(b, units)
    c = choose_convention(b, root_convention(b, sk), choice, rig)
    warning = displacement_warning(b, sk, c)
    if c["mover"] is None:
        return "", warning
    return (f"{c['convention']} in the position channels of {b.names[c['mover']]!r}, hips "
            f"starting {c['hips_height_m']:.3f} m above the ground ({c['from']})"), warning


def _rig(args, out):
    """The target BVH whose own skeleton the output is written on, or None."""
    rig = formats.rig_format(args.target)
    layout = args.layout or ("rig" if rig else "project")
    if layout == "rig" and not rig:
        raise FormatError("--layout rig needs a .bvh --target (the rig to write on)", args.target)
    return args.target if layout == "rig" and formats.find_format(out, "save_motion") is rig else None


def _on_avatar_skeleton(args, out) -> bool:
    """A .bvh output onto an avatar target (.glb/.gltf/.vrm) is written on the avatar's own
    skeleton (its node names and rest pose) unless --layout project."""
    rig = formats.rig_format(args.target)
    return (rig is not None and rig.name == "gltf" and (args.layout or "rig") == "rig"
            and formats.find_format(out, "save_motion") is not None
            and formats.find_format(out, "save_motion").name == "bvh")
