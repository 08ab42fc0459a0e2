"""The wheel carries everything: built from the sdist, installed into a fresh virtual
environment outside the checkout, it lists the characters, evaluates, finds its guide
and passes the window's self-test.

The fresh environment sees the shared environment's third-party packages through a
``.pth`` line (installing PySide6 and VTK from PyPI would take minutes and need the
network) but not its editable SignRetarget: the test proves that ``core``, ``app`` and
``resources`` are imported from the new environment and run from a folder outside the
checkout, so any module or data file missing from the wheel fails here.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from core.version import __version__

ROOT = Path(__file__).resolve().parent.parent
pytestmark = [pytest.mark.slow, pytest.mark.gui]
IGNORE = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__",
                                ".pytest_cache", ".hypothesis", "out", "*.pyc")


def _run(cmd, cwd, env=None, timeout=300):
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                       timeout=timeout)
    assert r.returncode == 0, f"{cmd}: exit {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv folder, environment, work folder) with only the built wheel of SignRetarget."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=IGNORE)          # build from a copy: the checkout stays clean
    _run([sys.executable, "-m", "build", "--no-isolation", "--outdir", tmp / "dist", src], cwd=tmp)
    (wheel,) = (tmp / "dist").glob("signretarget-*.whl")
    assert (tmp / "dist" / f"signretarget-{__version__}.tar.gz").is_file()
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "--no-index", "-q", wheel],
         cwd=tmp)
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp).strip())
    (site / "zz_shared_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["QT_API"] = "pyside6"
    work = tmp / "work"
    work.mkdir()
    return venv, env, work


def test_imports_come_from_the_wheel(installed):
    venv, env, work = installed
    out = _run([venv / "bin" / "python", "-c",
                "import core, app, resources, os; from app.help import guide_dir; "
                "print(core.__file__, app.__file__, resources.__file__, guide_dir(), os.getcwd())"],
               cwd=work, env=env)
    *modules, guide, cwd = out.split()
    for path in modules + [guide]:
        assert Path(path).is_relative_to(venv), path
    assert Path(guide).name == "guide" and (Path(guide) / "images").is_dir()
    assert not Path(cwd).is_relative_to(ROOT)


def test_version_characters_and_evaluate(installed):
    venv, env, work = installed
    exe = venv / "bin" / "signretarget"
    assert _run([exe, "--version"], cwd=work, env=env).strip() == f"signretarget {__version__}"
    chars = _run([exe, "characters"], cwd=work, env=env)
    for name in ("Joe", "Lisa", "Jali", "YuXin", "Susan", "Lili"):
        assert name in chars
    report = _run([exe, "evaluate", "--targets", "Lisa", "--quiet", "--json", work / "eval.json"],
                  cwd=work, env=env)
    words = re.search(r"^(\d+) words", report, re.M)
    assert "A.R.R (after retargeting)" in report and words and int(words.group(1)) > 0
    assert json.loads((work / "eval.json").read_text())


def test_window_self_test(installed):
    venv, env, work = installed
    out = _run([venv / "bin" / "signretarget", "--self-test", work / "frame.png"], cwd=work, env=env)
    assert out.strip().splitlines()[-1] == "self-test passed"
    assert (work / "frame.png").stat().st_size > 10_000


def test_the_wheel_has_no_developer_tools(installed):
    """Benchmarks and screenshot scripts (tools/) stay in the checkout: the wheel has none,
    and ``signretarget bench`` says so in one line with exit status 2."""
    venv, env, work = installed
    site = Path(_run([venv / "bin" / "python", "-c", "import core, os; print(os.path.dirname(os.path.dirname(core.__file__)))"],
                     cwd=work, env=env).strip())
    assert not (site / "tools").exists()
    (record,) = site.glob("signretarget-*.dist-info/RECORD")
    files = [line.split(",")[0] for line in record.read_text().splitlines()]
    assert "core/cli/cmd_bench_engine.py" in files        # the command ships, its tools do not
    assert not [f for f in files if f.startswith("tools/") or "screenshot" in f
                or Path(f).name.startswith("bench_")]
    r = subprocess.run([str(venv / "bin" / "signretarget"), "bench"], cwd=work, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "tools/" in r.stderr, r.stderr
