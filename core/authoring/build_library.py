"""Regenerate the bundled standard library: ``python -m core.authoring.build_library [--out DIR]``.

Poses every word of :mod:`core.authoring.signs` on Joe with the engine's arm
IK, interpolates the keyframes at 30 fps and writes ``library.json`` plus one
``*.sgclip`` per word to ``resources/library/`` (or ``--out``), and the
simulated raw-capture versions of :data:`RAW_WORDS` to ``raw/`` inside it.
The output is deterministic: running it twice gives byte-identical files
(no timestamps; seeded noise).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..model.characters import get_character
from ..model.library import write_library
from .keyframes import FPS, build_clip
from .raw import RawNoise, raw_capture
from .signs import SIGNS

#: words that also get a simulated raw capture (the paper's examples)
RAW_WORDS = ("HUMAN", "EYE", "RECTANGLE", "HEART", "NOSE", "HEAD", "TONGUE", "FIGHT", "HESITATE", "BLESS")

PROVENANCE = {"kind": "authored", "generator": "core.authoring.build_library",
              "ik": "core.retarget.armik.reach", "interpolation": "pchip", "fps": FPS,
              "note": "synthetic signs authored as keyframes on Joe; not a dictionary of a real sign language"}


def build(folder, signs=SIGNS, raw_words=RAW_WORDS):
    """Write the library (and its ``raw/`` sub-library) to ``folder``; returns the Library."""
    folder = Path(folder)
    joe = get_character("Joe")
    clips = [build_clip(joe, s) for s in signs]
    lib = write_library(folder, clips, name="standard", character="Joe", provenance=PROVENANCE)
    raw = [raw_capture(c) for c in clips if c.gloss in raw_words]
    if raw:
        write_library(folder / "raw", raw, name="standard-raw", character="Joe", provenance={
            "kind": "captured", "simulated": True, "generator": "core.authoring.raw",
            "noise": RawNoise().__dict__, "from": "standard"})
    return lib


def main(argv=None) -> int:
    from ..io.resources import library_dir
    p = argparse.ArgumentParser(prog="python -m core.authoring.build_library",
                                description="Regenerate the bundled standard sign library.")
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default: resources/library)")
    a = p.parse_args(argv)
    lib = build(a.out or library_dir())
    print(f"wrote {len(lib)} words to {lib.folder}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
