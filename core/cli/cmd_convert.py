"""signretarget convert: clip (.sgclip) <-> BVH, either direction (see docs/bvh.md)."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import formats
from ..errors import FormatError
from .options import add_root_convention


def register(sub):
    p = sub.add_parser(
        "convert", help="convert between the clip format (.sgclip) and BVH",
        description="Convert a clip to BVH (on the project skeleton, or on a rig's own "
                    "skeleton), or import a BVH file (our layout or any humanoid skeleton: "
                    "Mixamo, MocapBank, Xsens, Rokoko, Perception Neuron, CMU, Unreal, VRM/Unity, "
                    "Rigify, H-Anim, or mapped from its tree) as a clip. "
                    "The output is written atomically; on any error nothing is written.",
        epilog=f"formats: {formats.help_text('save_motion', '; ')}.")
    p.add_argument("input", metavar="IN", help="input file (.sgclip or .bvh)")
    p.add_argument("output", metavar="OUT", help="output file (.sgclip or .bvh)")
    p.add_argument("--units", type=unit, default="auto", metavar="UNIT",
                   help="length unit of the BVH side (m, cm, mm, inch, cmu = 1/0.45 inch, or "
                        "metres per unit): for a BVH input it overrides the unit "
                        "inferred from the skeleton size; for a BVH output it is the unit "
                        "written (default m)")
    p.add_argument("--character", metavar="NAME|FILE",
                   help="clip -> BVH: the character whose skeleton is written (default: the "
                        "clip's character); BVH -> clip: the character recorded in the clip "
                        "(default: the BVH file itself, whose skeleton the motion is solved on)")
    p.add_argument("--save-character", metavar="FILE",
                   help="BVH -> clip: also save the character built from the BVH skeleton "
                        "(*.character.json), e.g. to edit its sensitive points")
    p.add_argument("--mapping", metavar="FILE.json",
                   help="BVH input: a mapping file (see signretarget info --write-mapping) "
                        "overriding any part of the automatic joint mapping")
    p.add_argument("--layout", choices=["rig", "project"],
                   help="BVH output: 'rig' writes on a rig's own skeleton (names, tree, offsets, "
                        "channel orders, unit, rest pose): the character's BVH file for a clip "
                        "input (the default when the character is a .bvh file), the input's own "
                        "skeleton for a BVH input; 'project' on our 40-joint skeleton (the "
                        "default otherwise)")
    add_root_convention(p)
    p.add_argument("--strict", action="store_true",
                   help="BVH: a failed plausibility check of the BVH input or rig (stature, unit, "
                        "upright, arms on the shoulders, jumps, stretching bones) is an error "
                        "(exit 2, nothing written), not a warning")
    p.add_argument("--no-header", action="store_true",
                   help="clip -> BVH: omit the one-line signretarget comment on the "
                        "HIERARCHY line (gloss, meaning, character, fps, unit)")
    p.set_defaults(func=run)


def _kind(path: Path) -> str:
    """The name of the format of ``path`` among those read and written as motion."""
    return formats.format_for(path, "save_motion").name


def _reference(spec: str, ch) -> str:
    """How a clip names a character given on the command line: bundled name or absolute path."""
    return ch.name if ch.source == "bundled" else str(Path(spec).resolve())


def _write(path: Path, fn) -> None:
    try:
        fn()
    except OSError as e:
        raise FormatError(f"cannot write: {e.strerror or e}", path) from None


def _rig(layout, charref, default):
    """The BVH rig a clip is written on, or None for our own layout."""
    is_bvh = isinstance(charref, str) and formats.rig_format(charref) is not None
    if layout == "rig" and not is_bvh and default is None:
        raise FormatError("--layout rig needs a character that is a BVH file (--character RIG.bvh)",
                          charref)
    if layout == "project" or (layout is None and not is_bvh):
        return None
    return charref if is_bvh else default


def unit(text):
    """--units: auto, m, cm, mm, inch, cmu (1/0.45 inch) or metres per unit."""
    from ..formats.bvh.reader import units_value
    return units_value(text)


def _write_rig(dst, clip, ch, rig, units, choice="auto") -> int:
    from .options import is_bvh_rig, rig_root_warning, save_on_rig
    notes = []
    _write(dst, lambda: notes.extend(save_on_rig(dst, clip, ch, rig, units, choice)))
    print(f"wrote {dst}: {clip.n_frames} frames at {clip.fps:g} fps on the skeleton of {rig}")
    if is_bvh_rig(rig):
        w = rig_root_warning(rig, units, choice)
        if w:
            print(f"warning: {rig}: {w}", file=sys.stderr)
    for n in notes:
        print(f"note: {n}")
    return 0


def _no_rig_convention(args, dst) -> None:
    """--root-convention given where nothing is written on a rig: exit 2."""
    if args.root_convention != "auto":
        raise FormatError(f"--root-convention {args.root_convention} needs a BVH output on a "
                          "rig (--layout rig)", dst)


def run(args):
    from .options import bvh_rig_warnings, strict_or_warn
    get_character = formats.load_character
    src, dst = Path(args.input), Path(args.output)
    kin, kout = _kind(src), _kind(dst)
    if kin == kout == "clip":
        raise FormatError("nothing to convert: both files are clips (one side must be .bvh)", dst)
    if not src.exists():
        raise FormatError("no such file", src)
    units = None if args.units == "auto" else args.units
    if kin == "clip" and args.save_character:
        raise FormatError("--save-character needs a BVH input", src)
    if kin == "clip":
        clip = formats.load_motion(src).clip
        # the plausibility warnings of a BVH character (a rig), as retarget gives a target's
        strict_or_warn(bvh_rig_warnings(args.character or clip.character, units), args.strict)
        ch = get_character(args.character or clip.character)
        out_units = units or "m"
        if args.character:
            clip = clip.copy(character=_reference(args.character, ch))
        rig = _rig(args.layout, args.character or clip.character, None)
        if rig is not None:
            return _write_rig(dst, clip, ch, rig, units, args.root_convention)
        _no_rig_convention(args, dst)
        _write(dst, lambda: formats.save_motion(dst, clip, ch, units=out_units,
                                                header=not args.no_header))
        print(f"wrote {dst}: {clip.n_frames} frames at {clip.fps:g} fps on {ch.name}, "
              f"lengths in {out_units} ({'--units' if units else 'default'})")
        return 0
    clip, ch, rep = formats.load_motion(src, units=units, mapping=args.mapping)
    # the input's plausibility warnings, as info, retarget and batch give them (issue 22):
    # with --strict an error before anything is written
    strict_or_warn([(str(src), w["message"]) for w in ((rep or {}).get("warnings") or [])]
                   + (bvh_rig_warnings(args.character, units) if args.character else []),
                   args.strict)
    if ch is None:   # a motion file that names its character (not a BVH take)
        ch = get_character(clip.character)
    if args.character:
        clip.character = _reference(args.character, get_character(args.character))
    if rep is not None:
        print(f"read {src}: {rep['skeleton']} skeleton, {rep['frames']} frames at {rep['fps']:g} fps; "
              f"units {rep['units']} ({rep['units_source']}: {rep['units_reason']})")
        if rep["skeleton"] != "project":
            err = ", ".join(f"{g} max {v['max'] * 100:.1f} cm" for g, v in rep["position_error_m"].items())
            print(f"{rep['convention']}: up {rep['axes']['up']}, facing {rep['axes']['forward']}; "
                  f"mapped {len(rep['mapped'])} joints; dropped up to {rep['max_dropped_deg']:.1f} deg, "
                  f"clamped up to {rep['max_clamped_deg']:.1f} deg; distance to the BVH: {err}")
            for note in rep.get("notes", []):
                print(f"note: {note}")
            if rep.get("root_motion"):
                r = rep["root_motion"]
                print(f"root motion kept: up to {r['max_translation_m']:.3f} m and "
                      f"{r['max_rotation_deg']:.1f} deg")
    if kout == "clip" or args.layout != "rig":
        _no_rig_convention(args, dst)
    cp = Path(args.save_character) if args.save_character else None
    new_cp = cp is not None and not cp.exists()
    if cp is not None:
        _write(cp, lambda: ch.save(cp))
    try:
        if kout == "clip":
            _write(dst, lambda: formats.save_motion(dst, clip, ch))
        elif args.layout == "rig":
            _write_rig(dst, clip, ch, src, units, args.root_convention)
        else:
            _write(dst, lambda: formats.save_motion(dst, clip, ch, units=units or "m",
                                                    header=not args.no_header))
    except FormatError:
        if new_cp:  # leave nothing behind
            cp.unlink(missing_ok=True)
        raise
    if cp is not None:
        print(f"wrote {cp}")
    print(f"wrote {dst}")
    return 0
