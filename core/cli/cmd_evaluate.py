"""signretarget evaluate: recognition before / after retargeting per target (the paper's Table 2).

Frame rendering (``--render-frames``) needs pyvista, which core must not
import.  The launcher registers a renderer instead by setting
:data:`RENDERER` to a callable ``renderer(panels, size=(w, h)) -> PNG bytes``
where ``panels`` is a list of ``(title, Character, dof (70,) radians)``;
``app.report_render.render_panels`` is that callable.
"""

from __future__ import annotations

import os
import sys

#: set by the launcher (app side) to a panel renderer; None = frames cannot be rendered
RENDERER = None


def register(sub):
    p = sub.add_parser(
        "evaluate", help="recognition rate before and after retargeting, contact errors",
        description="Retarget every word of a library to each target, judge the direct copies "
                    "(before) and the retargeted clips (after) with the automatic recognizer and "
                    "measure the contact errors; prints the paper's Table 2 layout.")
    p.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    p.add_argument("--large", action="store_true",
                   help="evaluate the large library (resources/library_large, 200+ words)")
    p.add_argument("--targets", metavar="A,B,...",
                   help="target characters: bundled names or character files (default: Lisa,Jali,YuXin,Susan,Lili)")
    p.add_argument("--json", metavar="FILE", help="write the full result as JSON")
    p.add_argument("--html", metavar="FILE", help="write an HTML report with plots")
    p.add_argument("--render-frames", metavar="WORDS",
                   help="comma-separated words whose key frame is rendered into the HTML report "
                        "(standard / without retargeting / retargeted; needs the GUI packages)")
    p.add_argument("--render-worst", metavar="N", type=int, default=0,
                   help="also render the key frames of the N words that fared worst after retargeting "
                        "(not recognized on most targets, then the largest contact error)")
    p.add_argument("--scale", metavar="N,N,...",
                   help="also measure how the recognizer scales: synthetic libraries of these sizes "
                        "(variants of the library's words), ms per decision and the estimated "
                        "recognition time of N words on five targets; printed and added to --json")
    p.add_argument("--synthetic", metavar="N", type=int,
                   help="evaluate N synthetic words instead of the library's own: the library's "
                        "words and their variants (time stretch, finger and arm offsets; "
                        "core/evaluation/scale.py), to measure the speed of evaluate at scale")
    p.add_argument("--workers", type=int, metavar="N",
                   help="processes for the sides: before and after of each target, and the standard "
                        "clips (default: all cores; 1 runs everything in this process); the result "
                        "is the same. The line after the table gives the wall time, the CPU time of "
                        "all processes and the CPU time per stage")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=run)


def key_frame(clip) -> int:
    """The frame shown for a word: the middle of its first intended contact, else the middle frame."""
    contacts = (clip.extra or {}).get("contacts") or []
    try:
        a, b = contacts[0]["frames"]
        f = (int(a) + int(b)) // 2
    except (IndexError, KeyError, TypeError, ValueError):
        f = clip.n_frames // 2
    return min(max(f, 0), clip.n_frames - 1)


def _render(library, words, targets):
    from ..model.characters import get_character
    from ..errors import SignRetargetError
    from ..retarget import direct, retarget
    source = get_character(library.character)
    out = []
    for g in words:
        try:
            clip = library.load(g)
        except KeyError as e:
            raise SignRetargetError(str(e).strip("'\"")) from None
        f = key_frame(clip)
        for spec in targets:
            t = get_character(spec)
            panels = [(f"{clip.gloss}: standard ({source.name})", source, clip.dof[f]),
                      (f"{t.name}: without retargeting", t, direct(clip, t).dof[f])]
            try:
                panels.append((f"{t.name}: retargeted", t, retarget(clip, source, t).clip.dof[f]))
            except ImportError:
                pass
            out.append((f"{clip.gloss} on {t.name}", f, RENDERER(panels)))
    return out


def pick_library(folder, large: bool):
    """The library of ``--library`` / ``--large`` (default: the bundled one)."""
    from ..errors import SignRetargetError
    from ..model.library import bundled_library, load_library
    from ..io.resources import resources_dir
    if folder and large:
        raise SignRetargetError("give --library or --large, not both")
    if large:
        return load_library(resources_dir() / "library_large")
    return load_library(folder) if folder else bundled_library()


def _sizes(text) -> list:
    from ..errors import SignRetargetError
    try:
        ns = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SignRetargetError(f"--scale wants sizes like 50,200,1000, got {text!r}") from None
    if not ns or min(ns) < 2:
        raise SignRetargetError("--scale sizes must be at least 2 words")
    return ns


def _scale(library, ns, target, progress) -> list:
    """Rows of :func:`core.evaluation.scale.recognizer_scale`, printed as a small table."""
    from ..model.characters import get_character
    from ..evaluation.scale import recognizer_scale
    progress(f"recognizer scale on {', '.join(map(str, ns))} words")
    rows = recognizer_scale([c for _, c in library.clips()], get_character(library.character),
                            get_character(target), ns)
    print(f"recognizer scale (queries: direct copies on {target}):")
    print(f"{'words':>8s}{'ms/decision':>13s}{'CPU ms':>9s}{'DTWs/decision':>15s}{'est. s, 5 targets':>19s}")
    for r in rows:
        print(f"{r['words']:8d}{r['ms_per_decision']:13.2f}{r['cpu_ms_per_decision']:9.2f}"
              f"{r['dtw_per_decision']:15.1f}{r['estimated_recognition_s_five_targets']:19.1f}")
    return rows


def _mesh_penetration(lib, targets, result, progress) -> None:
    """Avatar targets (.glb/.gltf/.vrm): hand points inside the avatar's own head and torso
    mesh, direct copy and retargeted (core/evaluation/mesh_penetration.py); printed and
    added to the result as ``mesh_penetration``."""
    from .. import formats
    avatars = [t for t in targets if (formats.find_format(t, "load_character") or
                                      formats.Format("", "")).name == "gltf"]
    if not avatars:
        return
    from ..evaluation.mesh_penetration import mesh_penetration
    rows = []
    for t in avatars:
        r = mesh_penetration(lib, t, progress=progress)
        rows.append(r)
        for part in ("head", "torso"):
            b, a = r["total"]["before"][part], r["total"]["after"][part]
            print(f"{r['name']}: {part} mesh penetration > {r['threshold_mm']:g} mm: frames "
                  f"before {b['frames_over']}, after {a['frames_over']}; deepest before "
                  f"{b['max_depth_mm']:.1f} mm, after {a['max_depth_mm']:.1f} mm")
        if r["failed_words"]:
            print(f"{r['name']}: mesh penetration not measured for "
                  f"{', '.join(r['failed_words'])} (the retargeting failed)")
    result["mesh_penetration"] = rows


def timing_line(timing) -> str:
    """One line: wall and CPU time of the evaluation and the CPU seconds of its stages."""
    stages = sorted(timing["stages_cpu_s"].items(), key=lambda kv: -kv[1])
    return (f"time: {timing['wall_s']:.1f} s wall, {timing['cpu_s']:.1f} CPU s in all processes "
            f"({timing['workers']} workers); CPU s by stage: "
            + ", ".join(f"{k} {v:.1f}" for k, v in stages))


def run(args):
    from ..io.atomic import write_json_atomic, write_text_atomic
    from ..evaluation.evaluate import DEFAULT_TARGETS, evaluate_library, table
    from ..evaluation.report import html_report

    lib = pick_library(args.library, args.large)
    if args.synthetic is not None:
        if args.synthetic < 2:
            from ..errors import SignRetargetError
            raise SignRetargetError("--synthetic must be at least 2 words")
        from ..evaluation.scale import SyntheticLibrary
        lib = SyntheticLibrary(lib, args.synthetic)
    targets = [t.strip() for t in args.targets.split(",") if t.strip()] if args.targets else list(DEFAULT_TARGETS)
    if not targets:
        from ..errors import SignRetargetError
        raise SignRetargetError("--targets names no character")

    def progress(msg):
        if not args.quiet:
            print(f"evaluate: {msg}", file=sys.stderr, flush=True)

    sizes = _sizes(args.scale) if args.scale else None
    if args.workers is not None and args.workers < 1:
        from ..errors import SignRetargetError
        raise SignRetargetError("--workers must be at least 1")
    workers = args.workers or os.cpu_count() or 1
    result = evaluate_library(lib, targets, progress=progress, workers=workers)
    print(table(result))
    print(timing_line(result["timing"]))
    _mesh_penetration(lib, targets, result, progress)
    if sizes:
        result["recognizer_scale"] = _scale(lib, sizes, targets[0], progress)
    frames = None
    words = [w.strip() for w in (args.render_frames or "").split(",") if w.strip()]
    if args.render_worst > 0:
        from ..evaluation.evaluate import worst_words
        words += [w for w in worst_words(result, args.render_worst) if w not in words]
    if words:
        if RENDERER is None:
            print("evaluate: key frames not rendered: the renderer needs the GUI packages "
                  "(pyvista); run through the signretarget launcher", file=sys.stderr)
        else:
            progress(f"rendering key frames of {', '.join(words)}")
            try:
                frames = _render(lib, words, targets)
            except ImportError as e:
                print(f"evaluate: key frames not rendered: {e}", file=sys.stderr)
    if args.json:
        write_json_atomic(args.json, result)
    if args.html:
        write_text_atomic(args.html, html_report(result, frames))
    return 0
