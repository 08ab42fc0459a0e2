"""Results of a recognition study: the paper's Table 2 from the reviewers' answers.

A trial counts as *recognised* when the answer is ``recognised`` and the typed
word, if one was typed, is the trial's word (case-insensitive); ``unsure`` and
``not-recognised`` count as not recognised.  Rates carry 95 % Wilson score
intervals (``statsmodels.stats.proportion.proportion_confint``).  Agreement
between reviewers is Fleiss' kappa over the three answers
(``statsmodels.stats.inter_rater``) on the trials every reviewer answered.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict

import numpy as np

from .session import ANSWERS

CONDITION_ROWS = (("direct", "B.R.R (before retargeting)"), ("retargeted", "A.R.R (after retargeting)"))
ALPHA = 0.05


def correct(a) -> bool:
    """Whether answer ``a`` recognised its trial's word (see the module docstring)."""
    return a.answer == "recognised" and (not a.typed or a.typed.strip().lower() == a.trial.word.lower())


def rate(answers) -> dict:
    """``{n, recognised, unsure, rate, ci_low, ci_high}`` of a list of answers (rate None when empty)."""
    from statsmodels.stats.proportion import proportion_confint
    n = len(answers)
    k = sum(correct(a) for a in answers)
    out = {"n": n, "recognised": k, "unsure": sum(a.answer == "unsure" for a in answers),
           "rate": None, "ci_low": None, "ci_high": None}
    if n:
        lo, hi = proportion_confint(k, n, alpha=ALPHA, method="wilson")
        out.update(rate=k / n, ci_low=float(lo), ci_high=float(hi))
    return out


def perceived(a) -> str:
    """What the reviewer perceived: the typed word (upper case), the trial's word for
    ``recognised`` without a typed word, else the answer in brackets."""
    if a.typed:
        return a.typed.strip().upper()
    return a.trial.word if a.answer == "recognised" else f"({a.answer})"


def fleiss(answers) -> dict:
    """Fleiss' kappa over the trials answered by every reviewer (needs 2 reviewers and 2 trials)."""
    from statsmodels.stats.inter_rater import aggregate_raters, fleiss_kappa
    by_trial = defaultdict(dict)
    for a in answers:
        by_trial[a.trial.id][a.reviewer] = ANSWERS.index(a.answer)
    raters = sorted({a.reviewer for a in answers})
    rows = [[d[r] for r in raters] for d in by_trial.values() if len(d) == len(raters)]
    out = {"kappa": None, "subjects": len(rows), "raters": len(raters), "categories": list(ANSWERS),
           "note": ""}
    if len(raters) < 2 or len(rows) < 2:
        out["note"] = "needs at least two reviewers who answered the same two trials"
        return out
    table, _ = aggregate_raters(np.array(rows), n_cat=len(ANSWERS))
    with np.errstate(invalid="ignore", divide="ignore"):   # all in one category: 0/0
        k = float(fleiss_kappa(table, method="fleiss"))
    if math.isfinite(k):
        out["kappa"] = k
    else:
        out["note"] = "undefined: every answer fell in one category"
    return out


def summarise(merged, recognizer=None) -> dict:
    """The study's results as a JSON-ready dict.

    ``recognizer`` is the optional output of :func:`recognizer_rates` (the
    automatic recognizer on the same trials), shown beside the viewers' rates.
    """
    study, answers = merged.study, merged.answers
    by = defaultdict(list)
    for a in answers:
        by[(a.trial.target, a.trial.condition)].append(a)
    targets = [{"name": t, **{c: rate(by[(t, c)]) for c, _ in CONDITION_ROWS}} for t in study.targets]
    standard = rate([a for a in answers if a.trial.condition == "standard"])
    words = []
    for w in study.words:
        mine = [a for a in answers if a.trial.word == w]
        words.append({"gloss": w, **{c: rate([a for a in mine if a.trial.condition == c])
                                     for c in study.conditions}})
    sources = sorted({a.source for a in answers})
    for w in words:
        mine = [a for a in answers if a.trial.word == w["gloss"]]
        w["by_source"] = {s: {c: rate([a for a in mine if a.source == s and a.trial.condition == c])
                              for c in study.conditions} for s in sources}
    confusion = defaultdict(Counter)
    for a in answers:
        confusion[a.trial.word][perceived(a)] += 1
    return {"format": "signretarget-review-results", "version": 1,
            "study": study.to_dict(), "reviewers": merged.reviewers, "answers": len(answers),
            "files": merged.files, "problems": merged.problems(),
            "targets": targets, "standard": standard if "standard" in study.conditions else None,
            "words": words,
            "confusion": {w: dict(confusion[w].most_common()) for w in study.words if w in confusion},
            "sources": [by_source(study, answers, s) for s in sources],
            "per_reviewer": [per_reviewer(study, answers, r) for r in merged.reviewers],
            "agreement": fleiss(answers),
            "response_s_median": float(np.median([a.response_s for a in answers])) if answers else None,
            "replays_mean": float(np.mean([a.replays for a in answers])) if answers else None,
            "recognizer": recognizer}


def by_source(study, answers, source: str) -> dict:
    """The rates of the answers given in one place (``desktop``: the trial window, ``web``: the
    exported page), per target and condition as in :func:`summarise`."""
    mine = [a for a in answers if a.source == source]
    return {"source": source, "answers": len(mine), "reviewers": sorted({a.reviewer for a in mine}),
            "all": rate(mine),
            "targets": [{"name": t, **{c: rate([a for a in mine if a.trial.target == t and a.trial.condition == c])
                                       for c, _ in CONDITION_ROWS}} for t in study.targets],
            "standard": rate([a for a in mine if a.trial.condition == "standard"])
            if "standard" in study.conditions else None}


def per_reviewer(study, answers, reviewer: str) -> dict:
    """One reviewer's rates: over all the trials and per condition, and where they answered."""
    mine = [a for a in answers if a.reviewer == reviewer]
    return {"reviewer": reviewer, "sources": sorted({a.source for a in mine}), "all": rate(mine),
            **{c: rate([a for a in mine if a.trial.condition == c]) for c in study.conditions}}


def recognizer_rates(library, study, clips) -> dict:
    """The automatic recognizer (:mod:`core.evaluation.recognizer`) on the study's trials.

    ``clips`` is :func:`core.review.stimuli.prepare`'s ``{trial id: Clip}``;
    the recognizer's vocabulary is the whole library.  Returns
    ``{"targets": {name: {condition: rate}}, "standard": rate, "trials": {id: word or None}}``.
    """
    from ..model.characters import get_character
    from ..evaluation.recognizer import Recognizer
    rec = Recognizer.from_library(library, get_character(library.character))
    trials = study.trials()
    got = rec.recognize_many([clips[t.id] for t in trials], [get_character(clips[t.id].character) for t in trials])
    hit = {t.id: r.word for t, r in zip(trials, got)}
    out = {"targets": {}, "standard": None, "trials": hit}
    for name in study.targets:
        out["targets"][name] = {}
        for c, _ in CONDITION_ROWS:
            sel = [t for t in trials if t.target == name and t.condition == c]
            if sel:
                out["targets"][name][c] = sum(hit[t.id] == t.word for t in sel) / len(sel)
    std = [t for t in trials if t.condition == "standard"]
    if std:
        out["standard"] = sum(hit[t.id] == t.word for t in std) / len(std)
    return out


def table(result: dict) -> str:
    """The paper's Table 2 layout as text, with Wilson intervals and the recognizer beside."""
    names = [t["name"] for t in result["targets"]]
    w = max([20] + [len(n) + 2 for n in names])

    def pct(r):
        if r["rate"] is None:
            return "-"
        return f"{100 * r['rate']:.1f}% [{100 * r['ci_low']:.0f}-{100 * r['ci_high']:.0f}]"

    lines = [f"{'model':30s}" + "".join(f"{n:>{w}s}" for n in names)]
    for c, label in CONDITION_ROWS:
        lines.append(f"{label:30s}" + "".join(f"{pct(t[c]):>{w}s}" for t in result["targets"]))
    for c, label in CONDITION_ROWS:
        lines.append(f"{'  answers (' + c + ')':30s}" + "".join(f"{t[c]['n']:>{w}d}" for t in result["targets"]))
    rz = result.get("recognizer")
    if rz:
        for c, label in CONDITION_ROWS:
            short = label.split(" ")[0]
            cells = [_p(rz["targets"].get(n, {}).get(c)) for n in names]
            lines.append(f"{'recognizer ' + short:30s}" + "".join(f"{x:>{w}s}" for x in cells))
    if result.get("standard"):
        lines.append(f"standard clips ({result['study']['source']}): {pct(result['standard'])}, "
                     f"{result['standard']['n']} answers")
    srcs = result.get("sources") or []
    if [s["source"] for s in srcs] not in ([], ["desktop"]):
        for s in srcs:
            for c, label in CONDITION_ROWS:
                row = f"  {label.split(' ')[0]} {s['source']} ({len(s['reviewers'])} reviewers)"
                lines.append(f"{row:30s}" + "".join(f"{pct(t[c]):>{w}s}" for t in s["targets"]))
        for r in result.get("per_reviewer") or []:
            lines.append(f"  reviewer {r['reviewer']} ({'+'.join(r['sources'])}): {pct(r['all'])}, "
                         f"{r['all']['n']} answers")
    ag = result["agreement"]
    kappa = f"{ag['kappa']:.3f}" if ag["kappa"] is not None else f"n/a ({ag['note']})"
    lines.append(f"{result['answers']} answers from {len(result['reviewers'])} reviewers "
                 f"({', '.join(result['reviewers'])}); Fleiss' kappa {kappa} over {ag['subjects']} trials; "
                 f"rates with 95% Wilson intervals")
    return "\n".join(lines)


def _p(v) -> str:
    return "-" if v is None else f"{100 * v:.1f}%"
