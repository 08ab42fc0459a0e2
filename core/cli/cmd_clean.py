"""signretarget clean: cleanup filters on a clip or a whole library (core.editing.filters)."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError
from .options import allow_negative_values, number

STEPS = ("lowpass", "savgol", "despike", "fill_gaps", "resample", "trim")


def register(sub):
    p = sub.add_parser(
        "clean", help="clean captured motion: low-pass, smoothing, despike, gap filling, resample, trim",
        description="Clean a clip (.sgclip) or every word of a library folder. Steps run in this "
                    "order: trim, fill gaps, despike, low-pass, Savitzky-Golay, resample; the result "
                    "is clamped to the character's joint limits and written atomically (a library "
                    "as a new library folder). For a clip, prints what changed: gap frames filled, "
                    "samples despiked and clamped, the joints with the largest RMS change. With no "
                    "step named, runs --fill-gaps --despike --lowpass 6.")
    p.add_argument("input", metavar="IN", help="clip file (.sgclip) or library folder")
    p.add_argument("-o", "--output", metavar="OUT", required=True,
                   help="output clip file (.sgclip added when missing) or library folder")
    p.add_argument("--lowpass", metavar="HZ", type=number(0, MAX_HZ, lo_open=True, unit="Hz"),
                   help="zero-phase Butterworth low-pass (order 4, run forward and back) at HZ")
    p.add_argument("--savgol", metavar="W,ORDER",
                   help="Savitzky-Golay smoothing over W frames (odd) with a polynomial of ORDER")
    p.add_argument("--despike", action="store_true",
                   help="remove spikes (Hampel filter: 7 frames, 3 robust sigmas)")
    p.add_argument("--fill-gaps", action="store_true",
                   help="re-interpolate dropped samples (non-finite values, frames listed as dropped, "
                        "runs of up to 4 repeated frames) on joint rotations")
    p.add_argument("--resample", metavar="FPS", type=number(MIN_FPS, MAX_FPS, unit="fps"),
                   help="resample to FPS frames per second (joint rotations slerped)")
    p.add_argument("--trim", metavar="A:B",
                   help="keep frames A to B (frame numbers from 1 as in the app, inclusive; "
                        "negative counts from the end, -1 the last frame)")
    allow_negative_values(p, r"^-[0-9]+:-?[0-9]+$")
    p.add_argument("--no-keep-contacts", dest="keep_contacts", action="store_false",
                   help="let the smoothing move the source's contacts (by default, on the frames "
                        "where a hand touches the other hand or the head, the joints between the "
                        "two points keep their values from before the low-pass/Savitzky-Golay, "
                        "ramping over 0.1 s; the summary gives the contact distances before and after)")
    p.add_argument("--character", metavar="NAME|FILE",
                   help="character whose joint limits clamp the result (default: the clip's)")
    p.set_defaults(func=run)


#: ranges of the numeric options: a low-pass above 0 Hz (and at most this), a frame rate
#: the clip format can hold with at least one frame a second
MAX_HZ = 10000.0
MIN_FPS, MAX_FPS = 1.0, 100000.0


def _savgol(text):
    w, order = _pair(text, "--savgol", int, ",")
    if w < 3 or w % 2 == 0 or not 0 <= order < w:
        raise FormatError(f"--savgol needs an odd window W of at least 3 frames and "
                          f"0 <= ORDER < W, got {text!r}")
    return w, order


def _pair(text, what, kind, sep):
    try:
        a, b = text.split(sep)
        return kind(a), kind(b)
    except ValueError:
        raise FormatError(f"{what} must be two numbers separated by {sep!r}, got {text!r}") from None


def _trim(text):
    """``--trim A:B`` (frame numbers from 1) as the recipe's frame indices (from 0)."""
    from ..model.frames import parse_range
    try:
        return parse_range(text)
    except ValueError as e:
        raise FormatError(f"--trim: {e}") from None


def recipe_from_args(args):
    from ..editing.filters import DEFAULT_RECIPE, Recipe
    named = (args.trim is not None or args.fill_gaps or args.despike or args.lowpass is not None
             or args.savgol is not None or args.resample is not None)
    keep = getattr(args, "keep_contacts", True)
    r = Recipe(trim=_trim(args.trim) if args.trim is not None else None,
               fill_gaps=args.fill_gaps, despike=args.despike, lowpass_hz=args.lowpass,
               savgol=_savgol(args.savgol) if args.savgol is not None else None,
               resample_fps=args.resample, keep_contacts=keep)
    if not named:
        from dataclasses import replace
        r = replace(DEFAULT_RECIPE, keep_contacts=keep)
    return r


def _character(spec, clip):
    from ..model.characters import STANDARD, get_character
    return get_character(spec or clip.character or STANDARD)


def _clean(clip, character, recipe, path):
    """The recipe tried on ``clip``: a :class:`core.editing.cleanup.CleanupPreview`."""
    from ..editing.cleanup import preview
    from ..editing.filters import FilterError
    ch = _character(character, clip)
    try:
        return preview(clip, ch.limits, recipe, ch)
    except FilterError as e:
        raise FormatError(str(e), path) from None


def run(args):
    from ..model.clip import EXTENSION, load_clip
    from ..model.library import load_library, write_library
    recipe = recipe_from_args(args)
    src, dst = Path(args.input), Path(args.output)
    if not src.exists():
        raise FormatError("no such file or folder", src)
    print("steps: " + ", ".join(recipe.steps()))
    if src.is_dir():
        lib = load_library(src)
        out = [_clean(c, args.character, recipe, lib.clip_path(e)).after for e, c in lib.clips()]
        prov = {"kind": "edited", "from": lib.name, "cleanup": recipe.steps()}
        write_library(dst, out, name=lib.name + "-clean", character=lib.character, provenance=prov)
        print(f"wrote {dst}: {len(out)} words")
        return 0
    clip = load_clip(src)
    done = _clean(clip, args.character, recipe, src)
    out = done.after
    if dst.suffix.lower() != EXTENSION:
        dst = dst.with_name(dst.name + EXTENSION)
    try:
        out.save(dst)
    except OSError as e:
        raise FormatError(f"cannot write: {e.strerror or e}", dst) from None
    print(f"wrote {dst}: {out.n_frames} frames at {out.fps:g} fps")
    for line in done.lines()[2:]:          # what changed (the steps and frames are said above)
        print(line)
    return 0
