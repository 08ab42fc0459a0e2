"""The compiled kernels import in any order and take the body constants from their one home.

Each kernel module is imported first, alone, in a fresh interpreter (an import
circle that works only by import order fails there), and the kernel modules'
own imports among themselves form no cycle.
"""

import ast
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
KERNELS = ["core.retarget.kernel_base", "core.retarget.kernel", "core.retarget.kernel_body",
           "core.retarget.kernel_fk", "core.retarget.kernel_finger", "core.retarget.guards",
           "core.evaluation.kernels", "core.evaluation.dtw_kernel"]


@pytest.mark.parametrize("name", KERNELS)
def test_each_kernel_imports_first(name):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    code = f"import {name}, sys; assert {name!r} in sys.modules"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]


def _imports(mod):
    """Modules of core.retarget / core.evaluation that ``mod`` imports anywhere in its file."""
    path = ROOT / (mod.replace(".", "/") + ".py")
    pkg = mod.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = pkg if node.level == 1 else ("core" if node.level == 2 else "")
            target = ".".join(p for p in (base, node.module or "") if p) if node.level else node.module
            out.add(target)
            out.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m in KERNELS and m != mod}


def test_kernel_imports_are_acyclic():
    graph = {m: _imports(m) for m in KERNELS}
    state = {}

    def visit(m, path):
        if state.get(m) == "done":
            return
        assert state.get(m) != "open", "import cycle: " + " -> ".join(path + [m])
        state[m] = "open"
        for n in sorted(graph[m]):
            visit(n, path + [m])
        state[m] = "done"

    for m in KERNELS:
        visit(m, [])
    assert graph["core.retarget.kernel_base"] == set()


def test_rounded_box_constants_from_volumes():
    from core.model import volumes
    from core.retarget import guards, kernel
    assert kernel._E_BOX == 2.0 / volumes.ROUNDNESS
    assert kernel._S_BOX == volumes.ROUNDNESS / 2.0
    assert kernel._FORE is volumes.FOREARM_SAMPLES is guards.FOREARM_SAMPLES
    src = (ROOT / "core/retarget/kernel.py").read_text()
    assert "0.55" not in src, "the box roundness is copied into kernel.py"
