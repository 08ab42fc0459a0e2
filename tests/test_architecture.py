"""core/ must never import Qt, pyvista, vtk or the app package."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {"PySide6", "PyQt5", "PyQt6", "qtpy", "superqt", "pyvista", "pyvistaqt",
             "vtk", "vtkmodules", "app"}


def forbidden_imports(folder: Path):
    bad = []
    for f in sorted(folder.rglob("*.py")):
        tree = ast.parse(f.read_text(encoding="utf-8"), filename=str(f))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", ""))
                  in ("import_module", "__import__") and node.args
                  and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                names = [node.args[0].value]
            for n in names:
                if n.split(".")[0] in FORBIDDEN:
                    bad.append(f"{f.relative_to(ROOT)}:{node.lineno}: {n}")
    return bad


def test_core_has_no_gui_imports():
    assert forbidden_imports(ROOT / "core") == []


def test_scanner_catches_a_violation(tmp_path):
    (tmp_path / "m.py").write_text("import os\nfrom pyvista import Plotter\n", encoding="utf-8")
    global ROOT
    old = ROOT
    ROOT = tmp_path
    try:
        assert forbidden_imports(tmp_path) == ["m.py:2: pyvista"]
    finally:
        ROOT = old


def test_import_linter_contract():
    lint = Path(sys.executable).with_name("lint-imports")
    if not lint.exists():
        pytest.skip("import-linter not installed")
    r = subprocess.run([str(lint)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_importing_core_loads_no_gui_module():
    code = ("import sys, core, core.model.kinematics, core.model.character, core.model.clip, core.model.library, "
            "core.retarget, core.cli; "
            "bad = [m for m in sys.modules if m.split('.')[0] in %r]; print(bad); "
            "sys.exit(1 if bad else 0)" % sorted(FORBIDDEN))
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
