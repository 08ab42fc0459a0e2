"""The paper's Table 2, measured: recognition before and after retargeting, per target.

For every target character and every word of a library (standard clips on
the library's character, Joe): the direct copy of the joint angles
(:func:`core.retarget.direct`, "before") and the retargeted clip
(:func:`core.retarget.retarget_batch`, "after") are judged by the
:class:`~core.evaluation.recognizer.Recognizer` and measured with
:func:`~core.evaluation.metrics.clip_metrics`.
"""

from __future__ import annotations

import time

from ..model.characters import get_character
from .contacts import KINDS
from .metrics import DEFAULT_INFLUENCE, constants, source_side
from .recognizer import REJECT, STEP, Recognizer
from .summary import ERROR_BINS, PENETRATION_MM, confusions, contact_stats  # noqa: F401 (this module's names too)

FORMAT = "signretarget-evaluation"
VERSION = 2
DEFAULT_TARGETS = ("Lisa", "Jali", "YuXin", "Susan", "Lili")


def worst_words(result: dict, n: int) -> list:
    """The ``n`` words that fared worst after retargeting: most targets not recognized, then the
    largest contact distance error on any target."""
    def badness(w):
        res = w["results"].values()
        wrong = sum(1 for r in res if r["after"] and r["after"]["word"] != w["gloss"])
        err = max((r["after_contact_error_max_mm"] or 0.0 for r in res), default=0.0)
        return (-wrong, -err)
    return [w["gloss"] for w in sorted(result["words"], key=badness)[:n]]


def evaluate_library(library, targets=DEFAULT_TARGETS, influence: float = DEFAULT_INFLUENCE,
                     progress=None, workers: int = 1) -> dict:
    """Evaluate ``library`` on ``targets`` (names, files or Characters); returns a JSON-ready dict.

    ``progress(message)`` is called before each stage when given.  When the
    engine's :func:`retarget` cannot be imported, "after" is ``None`` for every
    target and ``engine.error`` says why.  ``workers`` > 1 runs the sides (before
    and after of each target and the standard clips on the source, :mod:`.sides`) over
    that many processes; the result is the same.  ``timing`` in the result: wall
    seconds, CPU seconds of all processes (this one and its workers) and per stage.
    """
    from .sides import Clock, Shared, run_sides
    t0, cpu0, kids0 = time.perf_counter(), time.process_time(), _children_cpu()
    clock = Clock()
    say = progress or (lambda m: None)
    source = get_character(library.character)
    with clock("library"):
        clips = [c for _, c in library.clips()]
    if not clips:
        from ..errors import SignRetargetError
        raise SignRetargetError(f"library {library.folder} has no words")
    say(f"recognizer: {len(clips)} words on {source.name}")
    with clock("recognizer"):
        rec = Recognizer(clips, source)
    say(f"source side: {len(clips)} words on {source.name}")
    with clock("source side"):
        k = constants(source)
        shared = Shared(clips=clips, source=source, rec=rec,
                        srcs=[source_side(c, source, influence, k) for c in clips])   # once, for every target
    targets = [get_character(t) for t in targets]
    jobs = ([(t, "after") for t in targets] + [(t, "before") for t in targets]   # the longer first
            + [(source, "standard")])
    sides = {(r["name"], r["when"]): r for r in run_sides(jobs, shared, workers, say)}
    standard = sides[source.name, "standard"]["recognized"]
    timing = _timing(clock.cpu, sides.values(), t0, cpu0, kids0, workers)
    errors = [r["engine_error"] for r in sides.values() if r.get("engine_error")]
    engine_error = errors[0] if errors else None
    out_targets, per_word = [], {c.gloss: {} for c in clips}
    for target in targets:
        b, a = sides[target.name, "before"], sides[target.name, "after"]
        a = None if engine_error else a
        entry = {"name": target.name, "before": b["stats"], "after": a and a["stats"],
                 "seconds": a and a["seconds"]}
        if a:
            entry["after"]["contacts"]["peak_acceleration_m_s2"]["ratio_to_direct_max"] = max(
                (x / max(y, 1e-9) for x, y in zip(a["peaks"], b["peaks"])), default=None)
        for k, c in enumerate(clips):
            per_word[c.gloss][target.name] = {
                "before": b["words"][k][0], "before_key_error_max_mm": b["words"][k][1],
                "before_contact_error_max_mm": b["words"][k][2],
                "after": a["words"][k][0] if a else None,
                "after_key_error_max_mm": a["words"][k][1] if a else None,
                "after_contact_error_max_mm": a["words"][k][2] if a else None}
        out_targets.append(entry)
    return {
        "format": FORMAT, "version": VERSION,
        "library": str(library.folder), "source": source.name, "n_words": len(clips),
        "settings": {"influence_hand_lengths": influence, "recognizer_reject": REJECT,
                     "recognizer_step": STEP},
        "engine": {"available": engine_error is None, "error": engine_error},
        "standard_recognition_rate": sum(standard) / len(clips),
        "targets": out_targets,
        "words": [{"gloss": c.gloss, "meaning": c.meaning, "contact_class": c.contact_class,
                   "file": c.path, "results": per_word[c.gloss]} for c in clips],
        "seconds": time.perf_counter() - t0,
        "timing": timing,
    }


def _children_cpu():
    """CPU seconds of this process's finished child processes (None where unknown)."""
    try:
        import resource
    except ImportError:          # Windows has no resource module
        return None
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timing(main_cpu, sides, t0, cpu0, kids0, workers) -> dict:
    """``timing`` of the result: wall seconds, CPU seconds per stage (this process's stages
    and the sides'), and the CPU seconds of all processes (this one and its workers)."""
    stages, workers_cpu = dict(main_cpu), 0.0
    for r in sides:
        workers_cpu += r.get("worker_cpu_s", 0.0)
        for k, v in (r.get("cpu") or {}).items():
            stages[k] = stages.get(k, 0.0) + v
    kids = _children_cpu()
    kids = kids - kids0 if kids is not None and kids0 is not None else 0.0
    total = time.process_time() - cpu0 + max(kids, workers_cpu)     # forked workers are children
    return {"wall_s": time.perf_counter() - t0, "cpu_s": total, "workers": workers,
            "stages_cpu_s": {k: round(v, 3) for k, v in stages.items()}}


#: confusions listed per contact class in the table (all of them are in the JSON and HTML)
TABLE_CONFUSIONS = 12


def _listed(items) -> str:
    more = len(items) - TABLE_CONFUSIONS
    return ", ".join(items[:TABLE_CONFUSIONS]) + (f" and {more} more" if more > 0 else "")


def table(result: dict) -> str:
    """The paper's Table 2 layout plus contact-error rows, as text."""
    names = [t["name"] for t in result["targets"]]
    w = max([8] + [len(n) for n in names]) + 2

    def row(label, f):
        return f"{label:28s}" + "".join(f"{f(t):>{w}s}" for t in result["targets"])

    def pct(v):
        return "-" if v is None else f"{100 * v:.1f}%"

    def mm(v):
        return "-" if v is None else f"{v:.2f}"

    def c(when, *path, fmt=mm):
        def f(t):
            d = t[when]
            if d is None:
                return "n/a"
            d = d["contacts"]
            for k in path:
                d = d.get(k) if isinstance(d, dict) else None
            return fmt(d) if d is not None else "-"
        return f

    def num(v):
        return f"{v:.0f}"

    def f3(v):
        return f"{v:.3f}"

    def deg(v):
        return f"{v:.1f}"

    lines = [row("model", lambda t: t["name"]),
             row("B.R.R (before retargeting)", lambda t: pct(t["before"]["recognition_rate"])),
             row("A.R.R (after retargeting)", lambda t: pct(t["after"]["recognition_rate"]) if t["after"] else "n/a"),
             row("median key error before, mm", lambda t: mm(t["before"]["key_error_median_mm"])),
             row("median key error after, mm", lambda t: mm(t["after"]["key_error_median_mm"]) if t["after"] else "n/a"),
             row("p95 key error before, mm", lambda t: mm(t["before"]["key_error_p95_mm"])),
             row("p95 key error after, mm", lambda t: mm(t["after"]["key_error_p95_mm"]) if t["after"] else "n/a"),
             row("limit violations after", lambda t: str(t["after"]["limit_violations"]) if t["after"] else "n/a"),
             row("contact F1 before, all", c("before", "contact", "all", "f1", fmt=f3)),
             row("contact F1 after, all", c("after", "contact", "all", "f1", fmt=f3))]
    lines += [row(f"  after, {k}", c("after", "contact", k, "f1", fmt=f3)) for k in KINDS]
    lines += [row("contact dist. error p95, mm", c("after", "contact_distance_error", "p95_mm")),
              row("contact dist. error max, mm", c("after", "contact_distance_error", "max_mm")),
              row("  p95, hand lengths", c("after", "contact_distance_error", "p95_hl", fmt=f3)),
              row("head penetr. >5 mm, frames", c("after", "penetration", "head", "frames_over", fmt=num)),
              row("  beyond the source's", c("after", "penetration", "head", "frames_over_source", fmt=num)),
              row("torso penetr. >5 mm, frames", c("after", "penetration", "torso", "frames_over", fmt=num)),
              row("  beyond the source's", c("after", "penetration", "torso", "frames_over_source", fmt=num)),
              row("palm normal error p95, deg", c("after", "palm_normal_error_deg", "p95", fmt=deg)),
              row("finger dir. error p95, deg", c("after", "finger_direction_error_deg", "p95", fmt=deg)),
              row("hand shape err. no contact, deg", c("after", "hand_shape_error_free_deg", "max", fmt=deg)),
              row("peak accel. / direct copy", c("after", "peak_acceleration_m_s2", "ratio_to_direct_max", fmt=deg)),
              row("body drift max, mm", c("after", "body_drift_max_mm"))]
    lines.append(f"{result['n_words']} words, standard clips on {result['source']} recognized: "
                 f"{pct(result['standard_recognition_rate'])}; contact frames: key pair within "
                 f"{result['settings']['influence_hand_lengths']} hand lengths; {result['seconds']:.1f} s")
    if not result["engine"]["available"]:
        lines.append(f"after retargeting: not measured -- {result['engine']['error']}")
    for t in result["targets"]:
        for when in ("before", "after"):
            conf = (t[when] or {}).get("confusions") or {}
            if conf:
                lines.append(f"{t['name']} {when}: " + "; ".join(
                    f"{cc}: " + _listed([f"{g}->{w or 'rejected'}" for g, w in sorted(d.items())])
                    for cc, d in sorted(conf.items())))
    return "\n".join(lines)
