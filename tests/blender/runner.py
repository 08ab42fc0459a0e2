"""Running Blender as a real client from a test: ``blender -b --factory-startup --python
SCRIPT -- ARGS...`` on one of the in-Blender scripts (this folder, tests/blender_stand.py),
which writes its readings as JSON; the test reads them back.  Tests that use it are slow
(Blender starts once, about 10-40 s) and skipped where Blender is not installed."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

BLENDER = shutil.which("blender") or ("/usr/bin/blender" if Path("/usr/bin/blender").exists()
                                      else None)
needs_blender = pytest.mark.skipif(BLENDER is None, reason="Blender is not installed")


def run_blender(script, args, out, timeout=600):
    """Run ``script`` in a background Blender with ``args`` after ``--``; the JSON it wrote
    to ``out``.  Fails the test with the tail of Blender's output when ``out`` is missing.
    SIGNRETARGET_NUMPY_DIR names the folder holding the test environment's numpy (Debian's
    Blender runs the system Python, which may lack it; Blender's glTF importer needs it)."""
    out = Path(out)
    env = dict(os.environ, SIGNRETARGET_NUMPY_DIR=str(Path(np.__file__).parents[1]))
    r = subprocess.run([BLENDER, "-b", "--factory-startup", "--python", str(script), "--",
                        *(str(a) for a in args)], env=env, capture_output=True, text=True,
                       timeout=timeout)
    assert out.is_file(), r.stdout[-2000:] + r.stderr[-2000:]
    return json.loads(out.read_text())
