"""CSV and self-contained HTML report (inline SVG plots) of a study's results.

Both take the dict of :func:`core.review.stats.summarise`.
"""

from __future__ import annotations

import csv
import html
import io

from .stats import CONDITION_ROWS, table

COLOURS = {"direct": "#ef6c00", "retargeted": "#2e7d32", "standard": "#5c6bc0"}
CSV_FIELDS = ("scope", "target", "condition", "word", "n", "recognised", "unsure", "rate",
              "ci_low", "ci_high", "recognizer_rate", "source", "reviewer")


def _e(s) -> str:
    return html.escape(str(s), quote=True)


def _pct(v) -> str:
    return "&ndash;" if v is None else f"{100 * v:.1f}%"


def csv_text(result: dict) -> str:
    """One row per target x condition (``scope=model``), the standard clips and each word x condition."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    w.writeheader()
    rz = result.get("recognizer") or {}
    for t in result["targets"]:
        for c, _ in CONDITION_ROWS:
            w.writerow({"scope": "model", "target": t["name"], "condition": c, **_nums(t[c]),
                        "recognizer_rate": _f((rz.get("targets") or {}).get(t["name"], {}).get(c))})
    if result.get("standard"):
        w.writerow({"scope": "standard", "target": result["study"]["source"], "condition": "standard",
                    **_nums(result["standard"]), "recognizer_rate": _f(rz.get("standard"))})
    for word in result["words"]:
        for c in result["study"]["conditions"]:
            w.writerow({"scope": "word", "word": word["gloss"], "condition": c, **_nums(word[c])})
    # remote (web) and desktop answers apart, and each reviewer: scopes of their own, so that
    # readers of the rows above are not affected
    for s in result.get("sources") or []:
        for t in s["targets"]:
            for c, _ in CONDITION_ROWS:
                w.writerow({"scope": "source", "target": t["name"], "condition": c, "source": s["source"],
                            **_nums(t[c])})
        if s.get("standard"):
            w.writerow({"scope": "source", "target": result["study"]["source"], "condition": "standard",
                        "source": s["source"], **_nums(s["standard"])})
    for word in result["words"]:
        for src, by in (word.get("by_source") or {}).items():
            for c in result["study"]["conditions"]:
                w.writerow({"scope": "word-source", "word": word["gloss"], "condition": c, "source": src,
                            **_nums(by[c])})
    for r in result.get("per_reviewer") or []:
        for c in result["study"]["conditions"]:
            w.writerow({"scope": "reviewer", "condition": c, "reviewer": r["reviewer"],
                        "source": "+".join(r["sources"]), **_nums(r[c])})
    return buf.getvalue()


def _f(v) -> str:
    return "" if v is None else f"{v:.6f}"


def _nums(r: dict) -> dict:
    return {"n": r["n"], "recognised": r["recognised"], "unsure": r["unsure"], "rate": _f(r["rate"]),
            "ci_low": _f(r["ci_low"]), "ci_high": _f(r["ci_high"])}


def bars_svg(result: dict) -> str:
    """Recognition rate per target, before and after, with Wilson interval whiskers."""
    targets = result["targets"]
    bw, gap, H, top, left = 26, 24, 200, 20, 40
    W = max(left + len(targets) * (2 * bw + gap) + 20, 330)   # at least the legend's width
    y = lambda v: top + H * (1 - v)  # noqa: E731
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{top + H + 40}" '
           'font-family="sans-serif" font-size="11">']
    for v in (0, 0.25, 0.5, 0.75, 1.0):
        out.append(f'<line x1="{left}" x2="{W - 10}" y1="{y(v)}" y2="{y(v)}" stroke="#ddd"/>'
                   f'<text x="{left - 4}" y="{y(v) + 4}" text-anchor="end">{int(100 * v)}%</text>')
    for k, t in enumerate(targets):
        x0 = left + 10 + k * (2 * bw + gap)
        for m, (c, label) in enumerate(CONDITION_ROWS):
            r, x = t[c], x0 + m * bw
            if r["rate"] is None:
                continue
            out.append(f'<rect x="{x}" y="{y(r["rate"])}" width="{bw - 4}" height="{H * r["rate"]}" '
                       f'fill="{COLOURS[c]}"><title>{_e(t["name"])}, {_e(label)}: {_pct(r["rate"])} '
                       f'of {r["n"]}</title></rect>')
            cx = x + (bw - 4) / 2
            out.append(f'<line x1="{cx}" x2="{cx}" y1="{y(r["ci_low"])}" y2="{y(r["ci_high"])}" '
                       'stroke="#222" stroke-width="1.5"/>')
        out.append(f'<text x="{x0 + bw}" y="{top + H + 16}" text-anchor="middle">{_e(t["name"])}</text>')
    out.append(f'<text x="{left}" y="{top + H + 34}" fill="{COLOURS["direct"]}">&#9632; before (direct copy)</text>'
               f'<text x="{left + 150}" y="{top + H + 34}" fill="{COLOURS["retargeted"]}">&#9632; after '
               '(retargeted)</text>')
    out.append("</svg>")
    return "".join(out)


def _table2_html(result: dict) -> str:
    rz = result.get("recognizer") or {}
    head = "".join(f"<th>{_e(t['name'])}</th>" for t in result["targets"])
    rows = []
    for c, label in CONDITION_ROWS:
        cells = "".join(f"<td>{_pct(t[c]['rate'])}<br><small>[{_pct(t[c]['ci_low'])}, {_pct(t[c]['ci_high'])}]"
                        f" n={t[c]['n']}</small></td>" for t in result["targets"])
        rows.append(f"<tr><th>{_e(label)}</th>{cells}</tr>")
    if rz:
        for c, label in CONDITION_ROWS:
            cells = "".join(f"<td>{_pct((rz.get('targets') or {}).get(t['name'], {}).get(c))}</td>"
                            for t in result["targets"])
            rows.append(f"<tr class='auto'><th>automatic recognizer, {_e(label.split(' ')[0])}</th>{cells}</tr>")
    return f"<table><tr><th>model</th>{head}</tr>{''.join(rows)}</table>"


def _sources_html(result: dict) -> str:
    """Remote (web page) and desktop answers side by side, and one row per reviewer."""
    srcs = result.get("sources") or []
    if not srcs:
        return ""
    head = "".join(f"<th>{_e(t['name'])}</th>" for t in result["targets"])
    rows = []
    for s in srcs:
        for c, label in CONDITION_ROWS:
            cells = "".join(f"<td>{_pct(t[c]['rate'])}<br><small>[{_pct(t[c]['ci_low'])}, "
                            f"{_pct(t[c]['ci_high'])}] n={t[c]['n']}</small></td>" for t in s["targets"])
            rows.append(f"<tr><th>{_e(s['source'])}: {_e(label.split(' ')[0])} "
                        f"<small>({len(s['reviewers'])} reviewers)</small></th>{cells}</tr>")
    conds = result["study"]["conditions"]
    rhead = "".join(f"<th>{_e(c)}</th>" for c in conds)
    rrows = "".join(f"<tr><th>{_e(r['reviewer'])}</th><td>{_e('+'.join(r['sources']))}</td>"
                    f"<td>{_pct(r['all']['rate'])} <small>({r['all']['recognised']}/{r['all']['n']})</small></td>"
                    + "".join(f"<td>{_pct(r[c]['rate'])} <small>({r[c]['recognised']}/{r[c]['n']})</small></td>"
                              for c in conds) + "</tr>" for r in result.get("per_reviewer") or [])
    return (f"<h2>Remote and desktop</h2><p>Answers given on the exported web page (<em>web</em>) and in "
            f"the desktop trial window (<em>desktop</em>), counted alike.</p>"
            f"<table><tr><th>source</th>{head}</tr>{''.join(rows)}</table>"
            f"<h2>Per reviewer</h2><table><tr><th>reviewer</th><th>source</th><th>all</th>{rhead}</tr>"
            f"{rrows}</table>")


def _words_html(result: dict) -> str:
    conds = result["study"]["conditions"]
    head = "".join(f"<th>{_e(c)}</th>" for c in conds)
    rows = []
    for w in result["words"]:
        conf = result["confusion"].get(w["gloss"], {})
        seen = ", ".join(f"{_e(k)} &times;{v}" for k, v in conf.items())
        cells = "".join(f"<td>{_pct(w[c]['rate'])} <small>({w[c]['recognised']}/{w[c]['n']})</small></td>"
                        for c in conds)
        rows.append(f"<tr><th>{_e(w['gloss'])}</th>{cells}<td class='conf'>{seen}</td></tr>")
    return f"<table><tr><th>word</th>{head}<th>perceived</th></tr>{''.join(rows)}</table>"


STYLE = ("body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
         "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f4f4f4}"
         "td.conf{text-align:left}tr.auto td{color:#555}pre{background:#f8f8f8;padding:1em}"
         ".problems{color:#b71c1c}")


def html_report(result: dict) -> str:
    """The whole report as one HTML page."""
    s = result["study"]
    ag = result["agreement"]
    kappa = f"{ag['kappa']:.3f}" if ag["kappa"] is not None else f"not available ({_e(ag['note'])})"
    probs = "".join(f"<li>{_e(p)}</li>" for p in result["problems"]) or "<li>none</li>"
    std = result.get("standard")
    std_line = (f"<p>Standard clips on {_e(s['source'])}: {_pct(std['rate'])} "
                f"[{_pct(std['ci_low'])}, {_pct(std['ci_high'])}] of {std['n']} answers.</p>" if std else "")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{_e(s['name'])}</title>"
            f"<style>{STYLE}</style></head><body><h1>{_e(s['name'])}</h1>"
            f"<p>Study {_e(s['id'])}: {len(s['words'])} words, targets {_e(', '.join(s['targets']))}, "
            f"conditions {_e(', '.join(s['conditions']))}, seed {s['seed']}. "
            f"{result['answers']} answers from {len(result['reviewers'])} reviewers "
            f"({_e(', '.join(result['reviewers']))}).</p>"
            f"<h2>Recognition before and after retargeting (the paper's Table 2)</h2>{_table2_html(result)}"
            f"<p>95% Wilson score intervals. A trial counts as recognised when the answer is "
            f"&ldquo;recognised&rdquo; and the typed word, if any, is the word shown.</p>{std_line}"
            f"{bars_svg(result)}<h2>Agreement</h2><p>Fleiss' kappa over the three answers: {kappa} "
            f"({ag['subjects']} trials answered by all {ag['raters']} reviewers).</p>"
            f"{_sources_html(result)}<h2>Per word</h2>{_words_html(result)}"
            f"<h2>Problems while reading the sessions</h2><ul class='problems'>{probs}</ul>"
            f"<h2>As text</h2><pre>{_e(table(result))}</pre></body></html>")
