"""Developer tools of a source checkout: benchmarks and the docs' screenshot scripts.

Not part of the product: ``setup.py`` installs only ``core``, ``app`` and ``resources``,
so the wheel does not carry this folder (``signretarget bench`` and ``bench-capture``
say so and exit 2 there).  Run them from the checkout's root, e.g.
``python -m tools.bench_playback`` or ``xvfb-run -a python tools/screenshot_guide.py``.

* ``bench_engine*`` -- ``signretarget bench``: the engine's throughput, streaming
  latency, an ikpy peer, scale and batch rows;
* ``bench_capture`` -- ``signretarget bench-capture``: capture latency and lost records;
* ``bench_playback``, ``bench_open``, ``bench_editing``, ``bench_pose`` -- the window's
  frame rate and stalls, File > Open, one key edit, one IK drag step (need a display);
* ``screenshot_*`` -- the pictures of ``docs/`` and the user guide (need a display).

(The *published benchmark* -- ``signretarget benchmark export|score``, a data set and
its scorer -- is a product feature and lives in ``core/benchmark``.)
"""

from __future__ import annotations

import os
from pathlib import Path

#: the checkout's root (the folder holding ``core``, ``app`` and ``tools``)
ROOT = Path(__file__).resolve().parent.parent


def env_with_root(first=None) -> dict:
    """``os.environ`` with ``PYTHONPATH`` starting with ``first`` (if given) and then
    :data:`ROOT`, for a subprocess that imports ``tools`` (and, from ``first`` when it
    has them, ``core`` and ``app``)."""
    paths = [str(Path(first).resolve())] if first else []
    paths += [str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])
    return dict(os.environ, PYTHONPATH=os.pathsep.join(paths))
