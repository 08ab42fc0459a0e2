"""The benchmarks and screenshot scripts are developer tools of the checkout (``tools/``),
not part of the installed packages; the commands that run them find them beside ``core``
and, where there is none (an installed wheel), say so in one line with exit status 2."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_setup_installs_no_developer_tools():
    from setuptools import find_packages
    setup_py = (ROOT / "setup.py").read_text()
    assert 'include=["core", "core.*", "app", "app.*", "resources", "resources.*"]' in setup_py
    found = find_packages(where=str(ROOT), include=["core", "core.*", "app", "app.*", "resources", "resources.*"])
    assert "tools" in find_packages(where=str(ROOT)) and not any(p.split(".")[0] == "tools" for p in found)
    for folder in ("core", "app"):      # no benchmark or screenshot script left in the product
        left = [p for p in (ROOT / folder).rglob("*.py")
                if p.name.startswith(("bench", "take_screenshot")) or p.name.endswith(("_bench.py", "screenshot.py"))]
        assert left == []


@pytest.mark.parametrize("command", [["bench", "--stream-frames", "5"], ["bench-engine"],
                                     ["bench-capture", "--duration", "1"]])
def test_bench_without_tools_says_so_in_one_line(tmp_path, command):
    shutil.copytree(ROOT / "core", tmp_path / "core", ignore=shutil.ignore_patterns("__pycache__"))
    r = subprocess.run([sys.executable, "-m", "core", *command], cwd=tmp_path, capture_output=True,
                       text=True, env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(tmp_path)}, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "tools/" in r.stderr and "Traceback" not in r.stderr
    assert r.stdout == ""


def test_bench_finds_the_tools_of_the_checkout():
    from core.cli.dev_tools import dev_tool
    mod = dev_tool("bench_engine", "signretarget bench")
    assert Path(mod.__file__).resolve() == ROOT / "tools" / "bench_engine.py"
