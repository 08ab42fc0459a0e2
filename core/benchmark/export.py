"""Write a benchmark folder: words as BVH on the source character, characters, per-frame contact labels, metrics.

Layout of ``DIR``::

    README.md                 the protocol (what to produce, how it is scored)
    manifest.json             format, source character, targets, words (gloss, files, class, frames)
    metrics.json              the metric definitions and thresholds
    characters/NAME.json      every character (source and targets), signretarget-character format
    characters/NAME.bvh       its skeleton in the rest pose (one frame), for tools that retarget BVH
    library/WORD.bvh          the source clip of every word on the source character
    labels/WORD.json          contacts of the source per frame: pair, kind, frame ranges; intended contacts
    baselines/identity/SOURCE/WORD.bvh   the source itself (scores perfectly)
    baselines/direct/TARGET/WORD.bvh     the joint angles copied to each target (the B.R.R side)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.atomic import write_json_atomic, write_text_atomic
from ..formats.bvh.convert import write_clip_bvh
from ..model.character import POINT_NAMES
from ..model.characters import get_character
from ..model.clip import Clip
from ..model.kinematics import forward
from ..model.library import slug
from ..retarget import direct
from ..evaluation.contacts import CONTACT, KINDS, contact_pairs
from ..evaluation.evaluate import DEFAULT_TARGETS
from ..evaluation.summary import PENETRATION_MM
from ..evaluation.metrics import DEFAULT_INFLUENCE
from ..evaluation.recognizer import REJECT, STEP

FORMAT = "signretarget-benchmark"
VERSION = 1


def _ranges(mask) -> list:
    """[[first, last], ...] inclusive frame ranges where ``mask`` is True."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [[int(a), int(b) - 1] for a, b in zip(d[::2], d[1::2])]


def contact_labels(clip, character) -> dict:
    """Per-frame contacts of ``clip`` on ``character``: every pair closer than the threshold, with its frame ranges."""
    a, b, kind = contact_pairs(character)
    p = forward(character, clip.dof).points
    d = np.linalg.norm(p[:, a] - p[:, b], axis=-1)
    inside = d < CONTACT * character.hand_length()
    pairs = [{"a": POINT_NAMES[a[k]], "b": POINT_NAMES[b[k]], "kind": KINDS[kind[k]],
              "frames": _ranges(inside[:, k]), "min_distance_mm": round(float(d[:, k].min()) * 1000.0, 3)}
             for k in np.flatnonzero(inside.any(axis=0))]
    return {"gloss": clip.gloss, "n_frames": clip.n_frames, "fps": clip.fps,
            "contact_class": clip.contact_class, "threshold_m": CONTACT * character.hand_length(),
            "contacts": pairs, "intended": (clip.extra or {}).get("contacts", [])}


def metric_definitions() -> dict:
    return {
        "contact": {"threshold_hand_lengths": CONTACT, "threshold_mm_on_joe": 15.0,
                    "pairs": "every sensitive-point pair with a hand point except head-head whose rest "
                             "distance exceeds twice the threshold; kinds " + ", ".join(KINDS),
                    "scores": "precision, recall and F1 over (frame, pair) of in-contact-on-target "
                              "against in-contact-on-source"},
        "contact_distance_error": "|d_target - d_source| on every source contact, mm and target hand lengths",
        "key_error": f"|(t_a - t_b) - (s_a - s_b)| of the source key pair of each relation active within "
                     f"{DEFAULT_INFLUENCE} source hand lengths, mm",
        "penetration": f"hand points and finger-segment samples inside the head ellipsoid or torso box; "
                       f"frames deeper than {PENETRATION_MM} mm, absolute and beyond the source's",
        "orientation": "angle between source and target palm normal / finger direction in the head frame, deg",
        "hand_shape": "|finger DOF difference| on frames where that hand has no source contact, deg",
        "jitter": "peak acceleration of wrists and fingertips, m/s^2; peak arm joint acceleration, rad/s^2",
        "recognition": {"method": "nearest word by DTW over contact, shape and orientation features, "
                                  "rejected above the reject cost", "reject": REJECT, "step": STEP},
        "code": "core/evaluation (contacts.py, metrics.py, recognizer.py), core/model/volumes.py, core/benchmark/score.py",
    }


README = """# SignRetarget benchmark

{n} words signed by the standard character {source}, to be retargeted to {targets}.

## What to produce

For every target T (a character in `characters/T.json`, skeleton `characters/T.bvh`) and every
word W (`library/W.bvh`, on `characters/{source}.bvh`): a clip of W on T with the same number of
frames and frame rate, in `RESULTS/T/W.bvh` (the project skeleton, or Mixamo- or MocapBank-named
joints, which are mapped onto T) or `RESULTS/T/W.sgclip`. Missing files count as failures.

## How it is scored

    signretarget benchmark score RESULTS --against THIS_FOLDER [--json FILE]

Per target: recognition rate by the automatic recognizer (a stand-in for a viewer: every
word's source clip is a template), key-pair error, every-contact precision / recall / F1 and
distance error against the per-frame labels in `labels/`, penetration into the head and torso,
palm and finger direction error, hand shape error away from contacts, jitter, joint-limit
violations (`metrics.json` has the definitions and thresholds). `baselines/identity/{source}`
scores perfectly; `baselines/direct/T` is the direct copy of the joint angles (the paper's
"before retargeting").

Generated by signretarget{version}; the words are synthetic, not a dictionary of a real sign language.
"""


def export(folder, library, targets=DEFAULT_TARGETS, baselines: bool = True, progress=None) -> dict:
    """Write the benchmark of ``library`` for ``targets`` into ``folder``; returns the manifest."""
    from ..version import software
    folder = Path(folder)
    say = progress or (lambda m: None)
    source = get_character(library.character)
    chars = [source] + [get_character(t) for t in targets if get_character(t).name != source.name]
    for sub in ("characters", "library", "labels"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    for ch in chars:
        ch.save(folder / "characters" / f"{ch.name}.json")
        rest = Clip(dof=np.zeros((1, 70)), fps=30.0, gloss="rest", character=ch.name)
        write_clip_bvh(folder / "characters" / f"{ch.name}.bvh", rest, ch)
    words = []
    for _, clip in library.clips():
        name = slug(clip.gloss)
        say(clip.gloss)
        write_clip_bvh(folder / "library" / f"{name}.bvh", clip, source)
        write_json_atomic(folder / "labels" / f"{name}.json", contact_labels(clip, source))
        words.append({"gloss": clip.gloss, "file": f"{name}.bvh", "labels": f"labels/{name}.json",
                      "contact_class": clip.contact_class, "n_frames": clip.n_frames, "fps": clip.fps})
        if baselines:
            _baselines(folder, name, clip, source, chars[1:])
    manifest = {"format": FORMAT, "version": VERSION, "source": source.name,
                "targets": [c.name for c in chars[1:]], "words": words, "software": software()}
    write_json_atomic(folder / "manifest.json", manifest)
    write_json_atomic(folder / "metrics.json", metric_definitions())
    write_text_atomic(folder / "README.md", README.format(
        n=len(words), source=source.name, targets=", ".join(manifest["targets"]), version=f" ({software()})"))
    return manifest


def _baselines(folder, name, clip, source, targets):
    d = folder / "baselines" / "identity" / source.name
    d.mkdir(parents=True, exist_ok=True)
    write_clip_bvh(d / f"{name}.bvh", clip, source)
    for t in targets:
        d = folder / "baselines" / "direct" / t.name
        d.mkdir(parents=True, exist_ok=True)
        write_clip_bvh(d / f"{name}.bvh", direct(clip, t.name), t)
