"""First-start benchmark (not a test): seconds from launch to the first retargeted word.

``python -m tools.bench_first_start [--json FILE] [--runs N] [--warm] [--timeout S]``

Starts the app as ``signretarget`` does (:func:`app.main_window.run`) in a fresh
subprocess with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new temporary
folder), fresh settings, user data and recovery folders, so the bundled library opens on
its first word and retargets it on Lisa, as on a new user's first start.  The child
reports when the window is shown, each status-bar message, when the first retargeting
result reaches the session (with the child's own CPU time then, a number that depends
less on what else the machine runs, and the load average at launch) and when the
compiled kernels took over; the times are seconds since the child process was started
(measured by this script).  ``--warm``
keeps one cache folder for all runs after a first run that fills it (the second start).

Needs a display (``xvfb-run -a`` or an X server).  Prints one line per run and the
JSON of all runs (also to ``--json``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
T0 = float(sys.argv[1])
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication
from app import settings
app = QApplication(["signretarget"])
app.setOrganizationName(settings.ORGANISATION)
app.setApplicationName(settings.APPLICATION)
out = {"messages": []}
def now():
    return round(time.time() - T0, 3)
def poll():
    from app.main_window import MainWindow
    from core.retarget import kernel_base
    for w in app.topLevelWidgets():
        if isinstance(w, MainWindow) and w.isVisible():
            if "shown_s" not in out:
                out["shown_s"] = now()
                w.statusBar().messageChanged.connect(
                    lambda m: m and out["messages"].append([now(), m]))
            r = w.session.result
            if r is not None and "first_result_s" not in out:
                out["first_result_s"] = now()
                out["word"] = w.session.clip.gloss
                out["target"] = w.session.target.name
                out["backend_at_first_result"] = kernel_base.backend()
                out["cpu_s_at_first_result"] = round(time.process_time(), 3)
                from PySide6.QtWidgets import QLabel
                lab = w.findChild(QLabel, "kernelStatus")
                out["kernel_status_at_first_result"] = lab.text() if lab is not None and lab.isVisible() else ""
            if kernel_base.backend() == "numba" and "numba_s" not in out:
                out["numba_s"] = now()
            if "first_result_s" in out and (out.get("numba_s") or now() > out["first_result_s"] + LINGER):
                out["backend_at_end"] = kernel_base.backend()
                print("RESULT " + json.dumps(out), flush=True)
                w.close()
                app.quit()
                return
    QTimer.singleShot(20, poll)
LINGER = float(sys.argv[2])
QTimer.singleShot(0, poll)
from app.main_window import run
sys.exit(run([]))
"""


def one_run(cache: str, timeout: float, linger: float) -> dict:
    with tempfile.TemporaryDirectory(prefix="first-start-") as home:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, HOME=home,
                   XDG_CONFIG_HOME=f"{home}/config", XDG_DATA_HOME=f"{home}/data",
                   XDG_CACHE_HOME=f"{home}/cache",
                   SIGNRETARGET_DATA_DIR=f"{home}/userdata",
                   SIGNRETARGET_RECOVERY_DIR=f"{home}/recovery",
                   PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
                   QT_API="pyside6")
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        t0 = time.time()
        p = subprocess.run([sys.executable, "-c", CHILD, repr(t0), str(linger)], env=env,
                           capture_output=True, text=True, timeout=timeout, cwd=home)
        for line in p.stdout.splitlines():
            if line.startswith("RESULT "):
                r = json.loads(line[7:])
                r["exit"] = p.returncode
                r["load_at_launch"] = load
                return r
        raise SystemExit(f"the app gave no result (exit {p.returncode}): {p.stderr[-2000:]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--warm", action="store_true", help="the second start: a filled cache")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds a run may take")
    ap.add_argument("--linger", type=float, default=300.0,
                    help="after the first result, wait this long for the compiled kernels")
    a = ap.parse_args(argv)
    runs = []
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as shared:
        if a.warm:
            one_run(shared, a.timeout, a.linger)
        for _ in range(a.runs):
            if a.warm:
                r = one_run(shared, a.timeout, a.linger)
            else:
                with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
                    r = one_run(cache, a.timeout, a.linger)
            runs.append(r)
            print(f"first retargeted word ({r.get('word')} on {r.get('target')}) "
                  f"{r['first_result_s']:.1f} s after launch (window shown {r['shown_s']:.1f} s, "
                  f"{r['backend_at_first_result']} kernels, {r['cpu_s_at_first_result']:.1f} s CPU, "
                  f"load {r['load_at_launch']}; compiled kernels in use at "
                  f"{r.get('numba_s', float('nan')):.1f} s)", flush=True)
    res = {"cache": "warm" if a.warm else "empty", "cpus": os.cpu_count(), "runs": runs,
           "first_result_s": [r["first_result_s"] for r in runs]}
    text = json.dumps(res, indent=1)
    print(text)
    if a.json:
        Path(a.json).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
