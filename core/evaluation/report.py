"""Self-contained HTML report of an evaluation, with inline SVG plots.

:func:`html_report` takes the dict of
:func:`core.evaluation.evaluate.evaluate_library` and, optionally, rendered
key frames (``[(gloss, frame, png_bytes)]``, embedded as base64 images) and
returns one HTML page: the Table 2 layout, recognition by contact class,
a per-word result grid and the key-vector error distributions.
"""

from __future__ import annotations

import base64
import html

OK, WRONG, REJECTED, NONE = "#2e7d32", "#ef6c00", "#9e9e9e", "#eeeeee"


def _e(s) -> str:
    return html.escape(str(s), quote=True)


def _pct(v):
    return "&ndash;" if v is None else f"{100 * v:.1f}%"


def _mm(v):
    return "&ndash;" if v is None else f"{v:.2f}"


def word_grid_svg(result: dict) -> str:
    """Rows: words; columns: targets x (before, after); colour: recognized / wrong word / rejected."""
    targets = [t["name"] for t in result["targets"]]
    words = result["words"]
    cw, ch, left, top = 22, 14, 110, 40
    W = left + cw * 2 * len(targets) + 10
    H = top + ch * len(words) + 10
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="10">']
    for k, name in enumerate(targets):
        x = left + k * 2 * cw
        out.append(f'<text x="{x + cw}" y="14" text-anchor="middle">{_e(name)}</text>')
        out.append(f'<text x="{x + cw / 2}" y="30" text-anchor="middle">B</text>')
        out.append(f'<text x="{x + 1.5 * cw}" y="30" text-anchor="middle">A</text>')
    for r, w in enumerate(words):
        y = top + r * ch
        out.append(f'<text x="{left - 6}" y="{y + ch - 3}" text-anchor="end">{_e(w["gloss"])}</text>')
        for k, name in enumerate(targets):
            res = w["results"].get(name, {})
            for m, when in enumerate(("before", "after")):
                d = res.get(when)
                if d is None:
                    col, tip = NONE, "not measured"
                elif d["word"] == w["gloss"]:
                    col, tip = OK, f"recognized (cost {d['cost']:.3f})"
                elif d["word"] is None:
                    col, tip = REJECTED, f"rejected (nearest {d['nearest']}, cost {d['cost']:.3f})"
                else:
                    col, tip = WRONG, f"read as {d['word']} (cost {d['cost']:.3f})"
                x = left + (2 * k + m) * cw
                out.append(f'<rect x="{x + 1}" y="{y + 1}" width="{cw - 2}" height="{ch - 2}" fill="{col}">'
                           f'<title>{_e(w["gloss"])} on {_e(name)}, {when}: {_e(tip)}</title></rect>')
    out.append("</svg>")
    return "".join(out)


def histogram_svg(title: str, before: dict, after: dict | None) -> str:
    """Bar chart of key-vector error counts per bin (share of contact frames), before grey, after blue."""
    edges = before["edges_mm"]
    labels = [f"{a:g}-{b:g}" for a, b in zip(edges[:-1], edges[1:])] + [f"&#8805;{edges[-1]:g}"]
    series = [("#9e9e9e", before["counts"])] + ([("#1565c0", after["counts"])] if after else [])
    W, H, left, bottom = 420, 180, 34, 40
    n = len(labels)
    bw = (W - left - 10) / n
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="9">',
           f'<text x="{W / 2}" y="12" text-anchor="middle" font-size="11">{_e(title)}</text>']
    plot_h = H - bottom - 20
    for frac in (0.0, 0.5, 1.0):
        y = 20 + plot_h * (1 - frac)
        out.append(f'<line x1="{left}" x2="{W - 10}" y1="{y}" y2="{y}" stroke="#ddd"/>'
                   f'<text x="{left - 3}" y="{y + 3}" text-anchor="end">{int(frac * 100)}%</text>')
    for s, (col, counts) in enumerate(series):
        total = max(sum(counts), 1)
        for i, c in enumerate(counts):
            h = plot_h * c / total
            x = left + i * bw + 2 + s * (bw - 4) / len(series)
            out.append(f'<rect x="{x:.1f}" y="{20 + plot_h - h:.1f}" width="{(bw - 4) / len(series):.1f}" '
                       f'height="{h:.1f}" fill="{col}"><title>{c} of {total}</title></rect>')
    for i, lab in enumerate(labels):
        x = left + (i + 0.5) * bw
        out.append(f'<text x="{x:.1f}" y="{H - bottom + 32}" text-anchor="end" '
                   f'transform="rotate(-40 {x:.1f} {H - bottom + 32})">{lab}</text>')
    out.append(f'<text x="{W - 10}" y="{H - 2}" text-anchor="end">key-vector error, mm</text></svg>')
    return "".join(out)


def f1_svg(result: dict) -> str:
    """Bars of contact F1 per kind and target, before (grey) and after (blue)."""
    from .contacts import KINDS
    T = result["targets"]
    kinds = ("all",) + KINDS
    bw, gap, H, top, left = 9, 14, 170, 20, 34
    W = left + len(T) * (len(kinds) * 2 * bw + gap) + 10
    plot = H - top - 40
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="9">']
    for frac in (0.0, 0.5, 1.0):
        y = top + plot * (1 - frac)
        out.append(f'<line x1="{left}" x2="{W - 10}" y1="{y}" y2="{y}" stroke="#ddd"/>'
                   f'<text x="{left - 3}" y="{y + 3}" text-anchor="end">{frac:g}</text>')
    for i, t in enumerate(T):
        x0 = left + i * (len(kinds) * 2 * bw + gap)
        out.append(f'<text x="{x0 + len(kinds) * bw}" y="{H - 4}" text-anchor="middle">{_e(t["name"])}</text>')
        for k, kind in enumerate(kinds):
            for m, (when, col) in enumerate((("before", "#9e9e9e"), ("after", "#1565c0"))):
                d = ((t.get(when) or {}).get("contacts") or {}).get("contact", {}).get(kind, {})
                f = d.get("f1")
                if f is None:
                    continue
                x = x0 + (2 * k + m) * bw
                out.append(f'<rect x="{x}" y="{top + plot * (1 - f):.1f}" width="{bw - 1}" height="{plot * f:.1f}" '
                           f'fill="{col}"><title>{_e(t["name"])}, {kind}, {when}: F1 {f:.3f}</title></rect>')
            out.append(f'<text x="{x0 + (2 * k + 1) * bw}" y="{top + plot + 12}" text-anchor="middle">'
                       f'{_e(kind.split("-")[-1][:5])}</text>')
    out.append("</svg>")
    return "".join(out)


def _f(digits):
    return lambda v: f"{v:.{digits}f}"


#: (label, before/after, path into the target's ``contacts`` statistics, format)
CONTACT_ROWS = (
    ("contact F1 before (all pairs)", "before", ("contact", "all", "f1"), _f(3)),
    ("contact F1 after (all pairs)", "after", ("contact", "all", "f1"), _f(3)),
    ("&nbsp; hand-head", "after", ("contact", "hand-head", "f1"), _f(3)),
    ("&nbsp; hand-hand", "after", ("contact", "hand-hand", "f1"), _f(3)),
    ("&nbsp; finger-finger", "after", ("contact", "finger-finger", "f1"), _f(3)),
    ("contact distance error p95 after, mm", "after", ("contact_distance_error", "p95_mm"), _f(2)),
    ("contact distance error max after, mm", "after", ("contact_distance_error", "max_mm"), _f(2)),
    ("frames with head penetration &gt; 5 mm after", "after", ("penetration", "head", "frames_over"), str),
    ("&nbsp; deeper than the source by 5 mm", "after", ("penetration", "head", "frames_over_source"), str),
    ("frames with torso penetration &gt; 5 mm after", "after", ("penetration", "torso", "frames_over"), str),
    ("&nbsp; deeper than the source by 5 mm", "after", ("penetration", "torso", "frames_over_source"), str),
    ("palm normal error p95 after, &deg;", "after", ("palm_normal_error_deg", "p95"), _f(1)),
    ("finger direction error p95 after, &deg;", "after", ("finger_direction_error_deg", "p95"), _f(1)),
    ("hand shape error without contact, max after, &deg;", "after", ("hand_shape_error_free_deg", "max"), _f(1)),
    ("peak wrist/fingertip acceleration after / direct copy", "after",
     ("peak_acceleration_m_s2", "ratio_to_direct_max"), _f(1)),
    ("body drift after, mm", "after", ("body_drift_max_mm",), _f(1)),
)


def _contact_cell(when, path, fmt):
    def cell(t):
        d = t[when]
        if d is None:
            return "n/a"
        d = d.get("contacts")
        for k in path:
            d = d.get(k) if isinstance(d, dict) else None
        return "&ndash;" if d is None else fmt(d)
    return cell


def _confusions(T) -> str:
    items = []
    for t in T:
        for when in ("before", "after"):
            for cc, d in sorted(((t[when] or {}).get("confusions") or {}).items()):
                words = ", ".join(f"{_e(g)} &rarr; {_e(w) if w else 'rejected'}" for g, w in sorted(d.items()))
                items.append(f"<li><b>{_e(t['name'])}</b>, {when}, {_e(cc)}: {words}</li>")
    return "<ul>" + "".join(items) + "</ul>" if items else "<p>None.</p>"


def html_report(result: dict, frames=None) -> str:
    """The HTML page (str) for an evaluation result; ``frames``: [(gloss, frame, png bytes)]."""
    T = result["targets"]
    head = "".join(f"<th>{_e(t['name'])}</th>" for t in T)

    def row(label, f):
        return f"<tr><th>{label}</th>" + "".join(f"<td>{f(t)}</td>" for t in T) + "</tr>"

    after = (lambda key, fmt: (lambda t: fmt(t["after"][key]) if t["after"] else "n/a"))
    rows = [row("B.R.R (before)", lambda t: _pct(t["before"]["recognition_rate"])),
            row("A.R.R (after)", after("recognition_rate", _pct)),
            row("median key error before, mm", lambda t: _mm(t["before"]["key_error_median_mm"])),
            row("median key error after, mm", after("key_error_median_mm", _mm)),
            row("p95 key error before, mm", lambda t: _mm(t["before"]["key_error_p95_mm"])),
            row("p95 key error after, mm", after("key_error_p95_mm", _mm)),
            row("same key pair after", after("same_pair_share", _pct)),
            row("limit violations after", after("limit_violations", str)),
            row("head penetration beyond source, after, mm", after("head_penetration_excess_max_mm", _mm)),
            row("peak arm acceleration after, rad/s&#178;", after("jitter_max_rad_s2", lambda v: f"{v:.0f}"))]
    rows += [row(label, _contact_cell(when, path, fmt)) for label, when, path, fmt in CONTACT_ROWS]
    classes = sorted({c for t in T for c in t["before"]["by_contact_class"]})
    crow = []
    for cc in classes:
        def cell(t, cc=cc):
            b = t["before"]["by_contact_class"].get(cc)
            a = t["after"]["by_contact_class"].get(cc) if t["after"] else None
            return f"{_pct(b['rate']) if b else '&ndash;'} &rarr; {_pct(a['rate']) if a else 'n/a'}"
        crow.append(f"<tr><th>{_e(cc)}</th>" + "".join(f"<td>{cell(t)}</td>" for t in T) + "</tr>")
    hists = "".join(histogram_svg(t["name"], t["before"]["error_histogram"],
                                  t["after"]["error_histogram"] if t["after"] else None) for t in T)
    note = "" if result["engine"]["available"] else f"<p class=warn>After retargeting: not measured &mdash; {_e(result['engine']['error'])}</p>"
    fr = ""
    if frames:
        fr = "<h2>Key frames: standard / without retargeting / retargeted</h2>" + "".join(
            f"<figure><img alt='{_e(g)} frame {f}' src='data:image/png;base64,"
            f"{base64.b64encode(png).decode('ascii')}'><figcaption>{_e(g)}, frame {f}</figcaption></figure>"
            for g, f, png in frames)
    s = result["settings"]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>SignRetarget evaluation</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:1100px}} table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}} th{{background:#f5f5f5}}
.warn{{color:#b71c1c}} figure{{display:inline-block;margin:8px}} svg{{margin:4px}}</style></head><body>
<h1>Evaluation of {_e(result['n_words'])} words from {_e(result['library'])}</h1>
<p>Standard clips on {_e(result['source'])}, judged by the automatic recognizer (a stand-in for a viewer
that measures whether contacts, hand shape and orientation survive; it is not a Deaf viewer's judgement).
Standard clips recognized: {_pct(result['standard_recognition_rate'])}. Contact frames: source key pair within
{s['influence_hand_lengths']} hand lengths. Recognizer reject cost {s['recognizer_reject']}.
Evaluation time {result['seconds']:.1f} s.</p>{note}
<h2>Recognition rate before and after retargeting (the paper's Table 2) and contact errors</h2>
<table><tr><th>model</th>{head}</tr>{''.join(rows)}</table>
<h2>Recognition by contact class (before &rarr; after)</h2>
<table><tr><th>class</th>{head}</tr>{''.join(crow)}</table>
<h2>Contact F1 per kind (grey: before, blue: after)</h2>{f1_svg(result)}
<h2>Confusions per contact class</h2>{_confusions(T)}
<h2>Per word</h2><p><span style="color:{OK}">&#9632;</span> recognized
<span style="color:{WRONG}">&#9632;</span> read as another word <span style="color:{REJECTED}">&#9632;</span> rejected
(B = before, A = after; hover for details)</p>{word_grid_svg(result)}
<h2>Key-vector error on contact frames (grey: before, blue: after)</h2>{hists}
{fr}
</body></html>
"""
