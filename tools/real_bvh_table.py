"""The real BVH files' table of docs/bvh.md (*Real files (issue 22)*), measured (not a test).

``python -m tools.real_bvh_table [--private DIR] [--json FILE] [--no-blender] [--frames N] [DIR]``

``DIR`` (default ``$SIGNRETARGET_REAL_DATA/real_bvh``): every ``*/*.bvh`` under it;
``--private DIR`` (e.g. ``/work/real_bvh_private``): a second folder of the same layout,
its rows marked "(private)".  For each file, with no import option:

* **mapping**: the name table (or ``tree``/mapping) that read it; a file the mapping
  refuses gets its one-line reason (the roles no joint was found for) and dashes;
* **upright**, **arms**: :func:`tests.real_layouts.judge` with ``wide=False`` (the
  character's own limits) and ``wide=True`` (limits opened); arms are the worst of the four
  segments: the largest mean and the largest max over the judged frames (``--frames``,
  default 25).  A root written as ``JOINT`` (bvhio refuses it) is judged on the file
  written back as the reader read it, as ``tests/test_skeleton_real_layouts.py`` does;
* **on the rig**: the clip of ``tests/test_bvh_semantics.py`` (``src``: NOSE, 18 frames,
  a 0.45 m walk and a 60 degree turn) retargeted from Joe onto the file taken as the
  user's rig and written on it (``_write_on``), measured by ``stand_report`` (the
  output's frame-0 hips as bvhio reads them against the rig's ``root_convention``, the
  lowest body point over the frames, our FK) and, unless ``--no-blender`` or Blender is
  absent, by Blender's own BVH importer (``tests/test_blender_client.py``: ``_job``,
  ``blender_measure``; Blender starts once for all files).

Prints the markdown table (columns of docs/bvh.md) and with ``--json FILE`` writes every
number (per-segment arms, the refusal's full message, timings).  The measuring code is
the tests' own, imported from ``tests/``; run from the repository root with the venv.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1] / "tests"


def _tests_on_path():
    # the tests' modules import each other by bare name (conftest, skeleton_generator)
    if str(TESTS) not in sys.path:
        sys.path.insert(0, str(TESTS))


#: roles of the refusal message -> the words of the table
_PART = {"HumanoidRoot": "hips", "vl1": "spine", "skullbase": "head", "l_shoulder": "arms",
         "l_elbow": "arms", "l_wrist": "arms", "r_shoulder": "arms", "r_elbow": "arms",
         "r_wrist": "arms"}


def refusal_summary(message: str) -> str:
    """``no head, arms`` from the mapping's refusal (what the doc's table shows); the
    table's ``(no hand joint)`` when an arm chain ends at the forearm."""
    m = re.search(r"no joint for ([^()]+?) \(", message)
    if not m:
        return message.splitlines()[0][:120]
    parts = []
    for role in [r.strip() for r in m.group(1).split(",")]:
        w = _PART.get(role, role)
        if w not in parts:
            parts.append(w)
    out = "no " + ", ".join(parts)
    if "no hand joint" in message:
        out += " (no hand joint)"
    return out


def _worst(arms: dict) -> tuple:
    return (max(m for m, _ in arms.values()), max(x for _, x in arms.values()))


def _z(x: float, nd: int) -> str:
    s = f"{x:.{nd}f}"
    return s[1:] if s.startswith("-") and float(s) == 0.0 else s


def measure_file(path: Path, src, tmp: Path, n_frames: int = 25) -> dict:
    """One row: see the module docstring.  ``src``: the clip put on the rig."""
    _tests_on_path()
    import numpy as np
    from core.errors import FormatError
    from core.formats.bvh import reader as B
    from core.formats.bvh.convert import clip_from_bvh
    from real_layouts import judge
    from test_bvh_semantics import _write_on, stand_report
    row: dict = {"path": str(path)}
    t0 = time.perf_counter()
    try:
        b = B.read_bvh(path)
    except FormatError as e:
        row.update(refused=str(e), refused_by="reader",
                   refused_summary="the reader: " + getattr(e, "message", str(e)).splitlines()[0][:120])
        return row
    try:
        clip_from_bvh(b)
    except FormatError as e:
        msg = str(e)
        row.update(refused=msg, refused_by="mapping", refused_summary=refusal_summary(msg))
        return row
    row["notes"] = list(b.notes)
    judged = path
    if b.notes:     # bvhio refuses a root written as JOINT: the file as the reader read it
        judged = tmp / f"{path.stem}_as_read.bvh"
        B.write_bvh(judged, b)
    limits = judge(judged, wide=False, n_frames=n_frames)
    wide = judge(judged, wide=True, n_frames=n_frames)
    row.update(mapping=limits["skeleton"], rest_from=limits["rest_from"],
               upright=limits["upright"], source_upright=limits["source_upright"],
               arms=limits["arms"], arms_worst=_worst(limits["arms"]),
               arms_wide=wide["arms"], arms_wide_worst=_worst(wide["arms"]),
               upright_wide=wide["upright"], finger_corr=limits["finger_corr"],
               turn=limits["turn"], walk=limits["walk"])
    rig_dir = tmp / re.sub(r"[^A-Za-z0-9_.-]", "_", f"{path.parent.name}_{path.stem}")
    rig_dir.mkdir(parents=True, exist_ok=True)
    out, conv = _write_on(path, src, rig_dir)
    hips_y, low = stand_report(out, path, conv)
    row.update(rig_out=str(out), convention=conv["convention"],
               rig_hips_m=float(conv["hips_height_m"]),
               hips_error_m=float(hips_y - conv["hips_height_m"]),
               lowest_m=(float(np.min(low)), float(np.max(low))), _conv=conv)
    row["seconds"] = time.perf_counter() - t0
    return row


def blender_rows(rows: list, tmp: Path) -> None:
    """Blender's hips error at frame 1 and lowest point over the frames, added to the rows
    that have an output on their rig (one Blender run)."""
    _tests_on_path()
    import numpy as np
    from test_blender_client import _job, blender_measure
    todo = [r for r in rows if "rig_out" in r]
    jobs = [_job(r["rig_out"], r["path"])[0] for r in todo]
    got = blender_measure(jobs, tmp) if jobs else []
    for r, g in zip(todo, got):
        if "error" in g:
            r["blender_error"] = g["error"]
            continue
        low, hips = np.array(g["lowest"]), np.array(g["hips"])
        r["blender_hips_error_m"] = float(hips[0] - r["rig_hips_m"])
        r["blender_lowest_m"] = (float(low.min()), float(low.max()))


HEADER = ("| file | mapping | upright: ours (source) | arms: mean / max | arms, limits opened "
          "| rig hips height | hips error on the rig (bvhio) | lowest point (our FK) "
          "| Blender: hips error / lowest point |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def table_line(r: dict) -> str:
    name = f"`{r['name']}`" + (" (private)" if r.get("private") else "")
    if "error" in r:
        return f"| {name} | measuring failed: {r['error'][:120]} | — | — | — | — | — | — | — |"
    if "refused" in r:
        return f"| {name} | refused: {r['refused_summary']} | — | — | — | — | — | — | — |"
    mapping = f"`{r['mapping']}`"
    if r.get("notes") and any("JOINT" in n for n in r["notes"]):
        mapping += " (root written as `JOINT`, read as ROOT)"
    cm = lambda x: _z(100 * x, 1)  # noqa: E731
    am, ax = r["arms_worst"]
    wm, wx = r["arms_wide_worst"]
    lo, hi = r["lowest_m"]
    if "blender_hips_error_m" in r:
        blo, bhi = r["blender_lowest_m"]
        blender = f"{cm(r['blender_hips_error_m'])} cm / {cm(blo)} … {cm(bhi)} cm"
    else:
        blender = r.get("blender_error", "not run")
    return (f"| {name} | {mapping} | {r['upright']:.0f} ({r['source_upright']:.0f}) "
            f"| {am:.1f} / {ax:.0f} | {wm:.1f} / {wx:.0f} | {r['rig_hips_m']:.3f} m "
            f"| {cm(r['hips_error_m'])} cm | {cm(lo)} … {cm(hi)} cm | {blender} |")


def files_of(folder: Path) -> list:
    return sorted(folder.glob("*/*.bvh"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.real_bvh_table",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?", help="real_bvh folder (default $SIGNRETARGET_REAL_DATA/real_bvh)")
    ap.add_argument("--private", help="a second folder, its rows marked (private)")
    ap.add_argument("--json", help="write every number to this file")
    ap.add_argument("--no-blender", action="store_true", help="leave Blender's columns out")
    ap.add_argument("--frames", type=int, default=25, help="frames judged per file (default 25)")
    a = ap.parse_args(argv)
    if a.folder:
        folder = Path(a.folder)
    elif os.environ.get("SIGNRETARGET_REAL_DATA"):
        folder = Path(os.environ["SIGNRETARGET_REAL_DATA"]) / "real_bvh"
    else:
        print("real_bvh_table: give the real_bvh folder or set SIGNRETARGET_REAL_DATA", file=sys.stderr)
        return 2
    sets = [(folder, False)] + ([(Path(a.private), True)] if a.private else [])
    for d, _ in sets:
        if not d.is_dir():
            print(f"real_bvh_table: {d}: no such folder", file=sys.stderr)
            return 2
    _tests_on_path()
    from core.model.library import bundled_library
    import test_bvh_semantics
    make_src = getattr(test_bvh_semantics.src, "__wrapped__", test_bvh_semantics.src)
    src = make_src(bundled_library())
    rows = []
    with tempfile.TemporaryDirectory(prefix="real_bvh_table_") as td:
        tmp = Path(td)
        for d, private in sets:
            for p in files_of(d):
                name = f"{p.parent.name}/{p.name}"
                print(f"... {name}", file=sys.stderr, flush=True)
                try:
                    r = measure_file(p, src, tmp, a.frames)
                except Exception as e:  # noqa: BLE001 -- one file's failure is its row
                    r = {"path": str(p), "error": f"{type(e).__name__}: {e}"}
                r.update(name=name, private=private)
                rows.append(r)
        blender = shutil.which("blender")
        if not a.no_blender and blender:
            print("... Blender", file=sys.stderr, flush=True)
            blender_rows(rows, tmp)
        for r in rows:
            r.pop("_conv", None)
            r.pop("rig_out", None)
    print(HEADER)
    for r in rows:
        print(table_line(r))
    if a.json:
        Path(a.json).write_text(json.dumps({"folders": [str(d) for d, _ in sets], "files": rows},
                                           indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
