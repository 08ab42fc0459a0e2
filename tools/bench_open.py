"""File > Open benchmark (not a test): the longest GUI-thread stall while a file opens.

``python -m tools.bench_open [--json FILE] [--frames N] [--words N] [--peer DIR]``

For each file -- the largest third-party BVH file of ``shared/data/third_party_bvh``
(when present), a long BVH made from it (``--frames``, default 20,000: a few minutes
of motion capture), and a library folder of ``--words`` words (default 3,000) -- the
window (1600x1000, Xvfb) opens it with ``open_path`` and a 5 ms ``QTimer`` heartbeat
records the largest gap of the GUI thread (:class:`tools.bench_playback.Heartbeat`):

* ``stall_ms_to_shown`` / ``seconds_to_shown``: until the file is on show;
* ``stall_ms_retarget``: from then until the clip's retargeting is done and drawn.

``--peer DIR`` first runs this same script with another checkout's code (``DIR``, e.g.
the code before a change, where File > Open read on the GUI thread) in a subprocess,
then this one, and prints both: numbers of the same minutes, which on a loaded
machine compare where the absolute ones do not.  Needs a display (``xvfb-run -a``).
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

THIRD_PARTY = "shared/data/third_party_bvh"   # under the project's parent folder


def third_party() -> Path | None:
    """The largest BVH file of the shared third-party folder, or None."""
    here = Path(__file__).resolve()
    for base in [*here.parents[:3], Path("/work")]:
        folder = base / THIRD_PARTY
        files = sorted(folder.glob("*.bvh"), key=lambda p: p.stat().st_size) if folder.is_dir() else []
        if files:
            return files[-1]
    return None


def long_bvh(src: Path, frames: int, out: Path) -> Path:
    """``src``'s motion repeated to ``frames`` frames, written to ``out``."""
    import numpy as np
    from dataclasses import replace
    from core.formats.bvh import reader as B
    b = B.read_bvh(src)
    reps = -(-frames // b.n_frames)
    B.write_bvh(out, replace(b, frames=np.concatenate([b.frames] * reps)[:frames]), digits=5)
    return out


def big_library(words: int, out: Path) -> Path:
    """A library folder of ``words`` entries (all the same short clip file)."""
    from core.model.library import write_library
    from app.demo_clip import demo_clip
    lib = write_library(out, [demo_clip().copy(gloss="W0")], name="big", character="Joe")
    index = lib.folder / "library.json"
    d = json.loads(index.read_text())
    d["entries"] = [dict(d["entries"][0], gloss=f"W{k}") for k in range(words)]
    index.write_text(json.dumps(d))
    return lib.folder


def measure(qapp, w, path: Path, retarget: bool) -> dict:
    """Open ``path`` in ``w``: the longest stalls until shown and until retargeted."""
    from tools.bench_playback import Heartbeat, _wait
    beat = Heartbeat()
    beat.start()
    t0 = time.perf_counter()
    w.open_path(path)
    _wait(qapp, lambda: not w.opening(), 600.0)
    shown_s = time.perf_counter() - t0
    _wait(qapp, lambda: time.perf_counter() - t0 > shown_s + 0.2, 1.0)   # the renders that follow
    beat.stop()
    out = {"file": path.name, "stall_ms_to_shown": round(beat.worst, 1), "seconds_to_shown": round(shown_s, 2)}
    if retarget:
        beat = Heartbeat()
        beat.start()
        t1 = time.perf_counter()
        _wait(qapp, lambda: not w.runner.running, 600.0)
        took = time.perf_counter() - t1
        _wait(qapp, lambda: time.perf_counter() - t1 > took + 0.3, 1.0)
        beat.stop()
        out.update(stall_ms_retarget=round(beat.worst, 1), seconds_retarget=round(took, 2))
    return out


def run(frames: int, words: int) -> dict:
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srbench-settings-"))
    qapp = QApplication.instance() or QApplication(["bench"])
    from tools.bench_playback import _wait
    from app.main_window import MainWindow
    tmp = Path(tempfile.mkdtemp(prefix="srbench-open-"))
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    _wait(qapp, w.prewarmed, 30.0)
    rows = {}
    src = third_party()
    if src is not None:
        rows["third_party_bvh"] = measure(qapp, w, src, True)
        rows["long_bvh"] = dict(measure(qapp, w, long_bvh(src, frames, tmp / f"long{frames}.bvh"), True),
                                frames=frames)
    rows["library"] = dict(measure(qapp, w, big_library(words, tmp / "big"), False), words=words)
    w.close()
    rows["load_average"] = list(os.getloadavg())
    return rows


def run_peer(folder: str, frames: int, words: int) -> dict:
    """This script's numbers with the code of the checkout ``folder`` (a subprocess)."""
    with tempfile.TemporaryDirectory(prefix="srbench-peer-") as tmp:
        out = os.path.join(tmp, "peer.json")
        from tools import env_with_root
        env = env_with_root(folder)   # the peer's core and app; this tools package if it has none
        subprocess.run([sys.executable, os.path.abspath(__file__), "--json", out, "--frames", str(frames),
                        "--words", str(words)], cwd=os.path.abspath(folder), env=env, check=True,
                       stdout=subprocess.DEVNULL)
        with open(out, encoding="utf-8") as f:
            return json.load(f)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.bench_open", description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    ap.add_argument("--frames", type=int, default=20000, help="frames of the long BVH file")
    ap.add_argument("--words", type=int, default=3000, help="words of the library folder")
    ap.add_argument("--peer", metavar="DIR", help="first run this benchmark with the checkout DIR's code")
    args = ap.parse_args(argv)
    peer = run_peer(args.peer, args.frames, args.words) if args.peer else None
    out = run(args.frames, args.words)
    if peer is not None:
        out["peer"] = peer
    print(json.dumps(out, indent=2))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":  # pragma: no cover
    os.environ.setdefault("QT_API", "pyside6")
    sys.exit(main())
