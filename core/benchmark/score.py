"""Score another method's results against an exported benchmark folder, with the code of ``evaluate``.

``RESULTS/TARGET/WORD.bvh`` (project skeleton, or Mixamo- / MocapBank-named
joints mapped onto the target character) or ``RESULTS/TARGET/WORD.sgclip``,
for every target folder whose name is a character of the benchmark.  Each
result is judged by the recognizer built from the benchmark's own source
clips and measured against them (:func:`core.evaluation.metrics.clip_metrics`,
:func:`core.evaluation.summary.contact_stats`).  A missing file, one that
cannot be read, or one of another length counts as a failure (not recognized)
and is listed with its reason.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..formats.bvh.convert import clip_from_bvh
from ..model.character import load_character
from ..model.clip import load_clip
from ..errors import FormatError, SignRetargetError
from ..evaluation.summary import contact_stats, side_stats
from ..evaluation.metrics import clip_metrics
from ..evaluation.recognizer import Recognizer
from .export import FORMAT

FORMAT_SCORE = "signretarget-benchmark-score"


def _manifest(folder: Path) -> dict:
    try:
        m = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise SignRetargetError(f"{folder} is not a benchmark folder (manifest.json: {e})") from None
    if m.get("format") != FORMAT:
        raise SignRetargetError(f"{folder / 'manifest.json'} is not a {FORMAT} manifest")
    return m


def _read(path: Path, character, gloss):
    if path.suffix == ".sgclip":
        clip = load_clip(path)
    else:
        clip = clip_from_bvh(path, character=character, gloss=gloss)[0]
    clip.gloss = gloss
    return clip


def _result(folder: Path, word, character):
    """(clip, None) or (None, why) for one word of one target."""
    stem = Path(word["file"]).stem
    for ext in (".bvh", ".sgclip"):
        p = folder / f"{stem}{ext}"
        if p.exists():
            try:
                clip = _read(p, character, word["gloss"])
            except (FormatError, SignRetargetError, ValueError) as e:
                return None, f"{p.name}: {e}"
            if clip.n_frames != word["n_frames"]:
                return None, f"{p.name}: {clip.n_frames} frames, the source has {word['n_frames']}"
            return clip, None
    return None, "missing"


def score(results, against, progress=None) -> dict:
    """Scores of the results folder ``results`` against the benchmark folder ``against``; a JSON-ready dict."""
    results, bench = Path(results), Path(against)
    say = progress or (lambda m: None)
    m = _manifest(bench)
    chars = {p.stem: p for p in (bench / "characters").glob("*.json")}
    source = load_character(chars[m["source"]])
    say(f"source clips of {len(m['words'])} words")
    src = [_read(bench / "library" / w["file"], source, w["gloss"]) for w in m["words"]]
    for c, w in zip(src, m["words"]):
        c.contact_class = w["contact_class"]
    rec = Recognizer(src, source)
    names = sorted(p.name for p in results.iterdir() if p.is_dir() and p.name in chars) if results.is_dir() else []
    if not names:
        raise SignRetargetError(f"{results} has no folder named after a character of the benchmark "
                                f"({', '.join(sorted(chars))})")
    out = []
    for name in names:
        say(name)
        target = load_character(chars[name])
        got = [_result(results / name, w, target) for w in m["words"]]
        ok = [k for k, (c, _) in enumerate(got) if c is not None]
        clips = [got[k][0] for k in ok]
        recs = rec.recognize_many(clips, target) if clips else []
        mets = [clip_metrics(src[k], source, c, target) for k, c in zip(ok, clips)]
        st = side_stats(mets, recs, [src[k] for k in ok])
        n = len(m["words"])
        st["recognition_rate"] = st["recognized"] / n          # a missing word is not recognized
        st["words"] = n
        st["contacts"] = contact_stats(mets)
        out.append({"name": name, "before": st, "after": None, "seconds": None,
                    "failed": {m["words"][k]["gloss"]: why for k, (c, why) in enumerate(got) if c is None}})
    return {"format": FORMAT_SCORE, "version": 1, "results": str(results), "benchmark": str(bench),
            "source": m["source"], "n_words": len(m["words"]), "targets": out}


def table(result: dict) -> str:
    """A short text table of the scores per target."""
    T = result["targets"]
    w = max([8] + [len(t["name"]) for t in T]) + 2

    def row(label, f):
        return f"{label:30s}" + "".join(f"{f(t):>{w}s}" for t in T)

    def g(t, *path, fmt="{:.3f}"):
        d = t["before"]
        for k in path:
            d = d.get(k) if isinstance(d, dict) else None
        return "-" if d is None else fmt.format(d)

    lines = [row("target", lambda t: t["name"]),
             row("recognition rate", lambda t: g(t, "recognition_rate", fmt="{:.1%}")),
             row("words failed (missing, bad)", lambda t: str(len(t["failed"]))),
             row("key error p95, mm", lambda t: g(t, "key_error_p95_mm", fmt="{:.2f}")),
             row("contact F1, all", lambda t: g(t, "contacts", "contact", "all", "f1")),
             row("contact dist. error p95, mm", lambda t: g(t, "contacts", "contact_distance_error", "p95_mm",
                                                            fmt="{:.2f}")),
             row("head penetr. >5 mm, frames", lambda t: g(t, "contacts", "penetration", "head", "frames_over",
                                                           fmt="{}")),
             row("palm normal error p95, deg", lambda t: g(t, "contacts", "palm_normal_error_deg", "p95",
                                                           fmt="{:.1f}")),
             row("limit violations", lambda t: g(t, "limit_violations", fmt="{}"))]
    lines.append(f"{result['n_words']} words from {result['benchmark']}; results {result['results']}")
    return "\n".join(lines)
