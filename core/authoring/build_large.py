"""Regenerate the large library: ``python -m core.authoring.build_large [--out DIR] [--words A,B,...]``.

Poses every word of :func:`core.authoring.large.large_signs` on Joe with the
authoring solver of :mod:`core.authoring.fksolve` (numerical, over forward
kinematics; independent of the retargeting engine), interpolates at 30 fps,
rounds the angles to :data:`DECIMALS` decimals of a degree (0.01 degrees move
a fingertip by at most 0.1 mm), checks every intended contact between two
sensitive points by forward kinematics, leaves out generated words whose
hand enters Joe's head or torso deeper than 5 mm, and writes
``resources/library_large/`` (or ``--out``) with a raw-capture variant of
every word in ``raw/`` (:mod:`core.authoring.raw`, angles to 0.1 degree;
``raw/`` is not kept in git for size and is rewritten in seconds from the
clean words by ``--raw-only``).
Deterministic: a rebuild is byte-identical.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..model.character import POINT_INDEX
from ..model.characters import get_character
from ..model.kinematics import forward
from ..model.library import write_library
from .build_library import PROVENANCE as BUNDLED_PROVENANCE
from .fksolve import place
from .keyframes import FPS, AuthoringError, build_clip
from .large import large_signs, penetrates
from .raw import RawNoise, raw_capture
from .signs import SIGNS

DECIMALS = 2
RAW_DECIMALS = 1
GENERATOR = "core.authoring.build_large"
PROVENANCE = {**BUNDLED_PROVENANCE, "generator": GENERATOR, "ik": "core.authoring.fksolve.place (SLSQP over FK)",
              "note": "synthetic signs authored as keyframes on Joe by a solver independent of the "
                      "retargeting engine; the 50 bundled words are a subset (same specifications); "
                      "not a dictionary of a real sign language"}
#: largest distance between the two points of an intended contact, metres
CONTACT_TOLERANCE = 1e-3


def _rounded(clip, decimals):
    clip.dof = np.radians(np.round(np.degrees(clip.dof), decimals))
    return clip


def contact_error(joe, clip) -> float:
    """Largest distance (m) between the sensitive points of the clip's intended contacts over their frames."""
    p = forward(joe, clip.dof).points
    worst = 0.0
    for c in clip.extra["contacts"]:
        a, b = c["points"]
        if a not in POINT_INDEX or b not in POINT_INDEX:
            continue                      # a contact with a surface (head, chest, arm): posed exactly by the solver
        f0, f1 = c["frames"]
        d = np.linalg.norm(p[f0:f1 + 1, POINT_INDEX[a]] - p[f0:f1 + 1, POINT_INDEX[b]], axis=-1)
        worst = max(worst, float(d.max()))
    return worst


def build_clips(words=None, progress=None):
    """(clips, skipped): the large library's clips (all, or only glosses in ``words``) and [(gloss, why)]."""
    joe = get_character("Joe")
    bundled = {s.gloss for s in SIGNS}
    clips, skipped = [], []
    for s in large_signs():
        if words is not None and s.gloss not in words:
            continue
        if progress:
            progress(s.gloss)
        try:
            c = _rounded(build_clip(joe, s, FPS, solver=place, generator=GENERATOR), DECIMALS)
        except AuthoringError as e:
            skipped.append((s.gloss, str(e)))
            continue
        err = contact_error(joe, c)
        if err > CONTACT_TOLERANCE:
            skipped.append((s.gloss, f"intended contact {err * 1000:.1f} mm apart"))
        elif s.gloss not in bundled and penetrates(joe, c):
            skipped.append((s.gloss, "enters the head or torso deeper than 5 mm"))
        else:
            c.extra["set"] = "bundled" if s.gloss in bundled else "generated"
            clips.append(c)
    return clips, skipped


def build_raw(folder, clips=None):
    """Write the raw-capture variant of every word of the library at ``folder`` (or of ``clips``) to ``folder/raw``."""
    from ..model.library import load_library
    folder = Path(folder)
    clips = clips if clips is not None else [c for _, c in load_library(folder).clips()]
    raw = [_rounded(raw_capture(c), RAW_DECIMALS) for c in clips]
    return write_library(folder / "raw", raw, name="large-raw", character="Joe", provenance={
        "kind": "captured", "simulated": True, "generator": "core.authoring.raw",
        "noise": RawNoise().__dict__, "from": "large"})


def build(folder, words=None, progress=None):
    """Write the large library (and ``raw/``) to ``folder``; returns (Library, skipped)."""
    folder = Path(folder)
    clips, skipped = build_clips(words, progress)
    lib = write_library(folder, clips, name="large", character="Joe", provenance=PROVENANCE)
    build_raw(folder, clips)
    return lib, skipped


def main(argv=None) -> int:
    from ..io.resources import resources_dir
    p = argparse.ArgumentParser(prog="python -m core.authoring.build_large",
                                description="Regenerate the large sign library (resources/library_large).")
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default: resources/library_large)")
    p.add_argument("--words", metavar="A,B,...", default=None, help="only these glosses")
    p.add_argument("--raw-only", action="store_true",
                   help="only (re)write raw/ from the clean words already there (seconds; raw/ is not in git)")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    if a.raw_only:
        raw = build_raw(a.out or resources_dir() / "library_large")
        print(f"wrote {len(raw)} raw words to {raw.folder}")
        return 0
    words = set(a.words.split(",")) if a.words else None
    say = None if a.quiet else (lambda g: print(f"build_large: {g}", file=sys.stderr, flush=True))
    lib, skipped = build(a.out or resources_dir() / "library_large", words, say)
    for g, why in skipped:
        print(f"left out {g}: {why}", file=sys.stderr)
    print(f"wrote {len(lib)} words to {lib.folder}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
