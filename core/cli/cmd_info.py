"""signretarget info: say what a clip, library, character or BVH file holds."""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import FormatError


def register(sub):
    p = sub.add_parser("info", help="describe a clip, library, character or BVH file",
                       description="Say what a clip (.sgclip), library folder or library.json, "
                                   "character file (.character.json) or BVH file holds. For a "
                                   "BVH file: the skeleton convention found, every joint mapped "
                                   "onto ours, what was left unmapped and why, the up and "
                                   "forward axes, the unit, the rest pose (T, A, arms down; "
                                   "palms) and where the sensitive points come from.")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--units", type=unit, default="auto", metavar="UNIT",
                   help="length unit of a BVH file: m, cm, mm, inch, cmu (the CMU database's "
                        "1/0.45 inch) or metres per unit (default: inferred from the skeleton "
                        "size; CMU-layout files in cmu)")
    p.add_argument("--mapping", metavar="FILE.json",
                   help="BVH: a mapping file (our joint -> the file's joint, or null) that "
                        "overrides any part of the automatic mapping")
    p.add_argument("--write-mapping", metavar="OUT.json",
                   help="BVH: write the mapping found (with --mapping applied) as a mapping "
                        "file to edit and pass back with --mapping; always written, also when "
                        "the file is refused (null for every joint not found)")
    p.add_argument("--strict", action="store_true",
                   help="BVH: a failed plausibility check (stature, unit, upright, arms on the "
                        "shoulders, jumps, stretching bones) is an error (exit 2), not a warning")
    p.set_defaults(func=run)


def unit(text):
    """--units: auto, m, cm, mm, inch, cmu (1/0.45 inch) or metres per unit."""
    from ..formats.bvh.reader import units_value
    return units_value(text)


def describe(path, units="auto", mapping=None, write_mapping=None) -> dict:
    from ..model.clip import read_json, Clip
    from ..model.character import Character
    from .. import formats
    p = Path(path)
    if not p.exists():
        raise FormatError("no such file or folder", p)
    fmt = formats.find_format(p)
    if fmt is not None and fmt.load_library is not None:
        lib = fmt.load_library(p)
        return {"kind": "library", "path": str(lib.folder), "name": lib.name,
                "character": lib.character, "words": len(lib.entries),
                "contact_classes": sorted({e.contact_class for e in lib.entries}),
                "provenance": lib.provenance,
                **({"repaired": list(lib.notes)} if lib.notes else {})}
    if fmt is not None and fmt.name == "bvh":
        return _describe_bvh(p, None if units == "auto" else units, mapping, write_mapping)
    if mapping or write_mapping:
        raise FormatError("--mapping and --write-mapping apply to BVH files only", p)
    d = read_json(p, "file")
    tag = d.get("format") if isinstance(d, dict) else None
    if tag == "signretarget-clip":
        c = Clip.from_dict(d, p)
        return {"kind": "clip", "path": str(p), "gloss": c.gloss, "meaning": c.meaning,
                "contact_class": c.contact_class, "character": c.character,
                "frames": c.n_frames, "fps": c.fps, "duration_s": round(c.duration, 3),
                "provenance": c.provenance}
    if tag == "signretarget-character":
        c = Character.from_dict(d, p)
        return {"kind": "character", "path": str(p), "name": c.name,
                "description": c.description, "measures": c.key_measures(),
                "sensitive_points": len(c.point_offset)}
    raise FormatError(f"unknown file format {tag!r}", p)


def _describe_bvh(p, units, mapping, write_mapping) -> dict:
    from ..formats.bvh.reader import read_bvh
    from ..skeletons.describe import describe_skeleton
    from ..skeletons.model import MappingError, identity_mapping, mapping_template
    b = read_bvh(p)
    out = b.describe(units=units)
    try:
        skel, sk = describe_skeleton(b, units, mapping)
    except MappingError as e:
        if not write_mapping:
            raise
        # refused: the template still lists everything found, null for the rest; written
        # although the command fails (it is what the user fills in), so not staged
        from ..io.atomic import unstaged
        with unstaged():
            _write(write_mapping, mapping_template(b, units, mapping))
        raise FormatError(e.message + f"; template written to {write_mapping}",
                          e.path, e.line) from None
    out.update(skel)
    if b.notes:                 # what the reader read otherwise than written
        out["notes"] = list(b.notes) + list(out.get("notes", []))
    from ..formats.bvh.plausibility import check_bvh
    out["warnings"] = [f.message for f in check_bvh(b, sk, units)]
    if sk is not None:    # how a result written on this file as a rig keeps its root
        from ..skeletons.rig import root_convention
        c = root_convention(b, sk)
        out["root_convention"] = {
            "convention": c["convention"],
            "joint": None if c["mover"] is None else b.names[c["mover"]],
            "hips_height_m": round(c["hips_height_m"], 4), "from": c["from"]}
        from ..skeletons.rig import displacement_warning
        w = displacement_warning(b, sk, c)
        if w:
            out["root_convention"]["warning"] = w
    if write_mapping:
        _write(write_mapping, mapping_template(b, units, mapping) if sk is not None
               else identity_mapping())
        out["mapping_written"] = str(write_mapping)
    return out


def _write(path, doc) -> None:
    from ..io.atomic import write_json_atomic
    try:
        write_json_atomic(path, doc)
    except OSError as e:
        raise FormatError(f"cannot write: {e.strerror or e}", path) from None


def run(args):
    info = describe(args.file, args.units, args.mapping, args.write_mapping)
    from .options import strict_or_warn
    warnings = [(args.file, w) for w in info.get("warnings") or []]
    if args.strict:
        strict_or_warn(warnings, True)
    print(json.dumps(info, indent=1, ensure_ascii=False))
    strict_or_warn(warnings, False)
    rc = info.get("root_convention") or {}
    if rc.get("warning"):       # not a plausibility failure: never an error with --strict
        import sys
        print(f"warning: {args.file}: {rc['warning']}", file=sys.stderr)
    return 0
