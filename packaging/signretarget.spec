# PyInstaller spec of the SignRetarget desktop application: one folder, dist/SignRetarget/.
# Build with packaging/build-frozen.sh (which runs the frozen --self-test afterwards).
#
# Size: only the Qt and VTK modules the application uses are collected.  Qt: QtCore,
# QtGui, QtWidgets, QtOpenGL(Widgets) and QtSvg(Widgets) (the icon, the review report's
# plot); every other PySide6 module is excluded.  VTK: the modules whose names start with
# KEEP_VTK (what pyvista and the viewport load: measured with sys.modules after the GUI
# tests, the guide screenshots and `evaluate --render-frames`, plus the filter and IO
# families they are drawn from); the other ~100 are excluded.  VTK's and llvmlite's
# libraries are stripped (STRIP).  Development tools and packages the code never names
# (dask, imageio_ffmpeg, ...) are excluded too.  tests/test_packaging_frozen.py fails when
# the application loads a Qt or VTK module excluded here.
import pkgutil
import re
import shutil
import subprocess
from pathlib import Path

import PySide6
import vtkmodules
from PyInstaller.utils.hooks import collect_data_files, collect_submodules

ROOT = Path(SPECPATH).resolve().parent

KEEP_QT = {"QtCore", "QtGui", "QtWidgets", "QtOpenGL", "QtOpenGLWidgets", "QtSvg", "QtSvgWidgets"}
KEEP_VTK = ("vtkCommon", "vtkFiltersCore", "vtkFiltersGeneral", "vtkFiltersGeometry", "vtkFiltersSources",
            "vtkFiltersModeling", "vtkFiltersExtraction", "vtkFiltersTexture", "vtkFiltersPython",
            "vtkRenderingCore", "vtkRenderingOpenGL2", "vtkRenderingFreeType", "vtkRenderingAnnotation",
            "vtkRenderingLabel", "vtkRenderingUI", "vtkRenderingContext", "vtkRenderingVolume",
            "vtkRenderingHyperTreeGrid", "vtkRenderingMatplotlib", "vtkInteraction", "vtkIOCore",
            "vtkIOImage", "vtkIOXML", "vtkIOLegacy", "vtkIOGeometry", "vtkImagingCore", "vtkImagingMath",
            "vtkImagingSources", "vtkImagingGeneral", "vtkChartsCore", "vtkViewsCore", "vtkViewsContext2D",
            "vtkPythonContext2D", "vtkParallelCore")
#: never needed by the application (test and build tools, notebooks, other GUI toolkits)
TOOLS = ["tkinter", "_tkinter", "IPython", "ipykernel", "jupyter_client", "notebook", "trame", "trame_vtk",
         "pytest", "_pytest", "hypothesis", "bvhio", "ikpy", "importlinter", "grimp", "build", "PyInstaller",
         "PyQt5", "PyQt6", "matplotlib.backends.backend_tkagg", "matplotlib.backends._backend_tk"]
#: optional packages: excluded unless core/ or app/ imports them
OPTIONAL = ["dask", "distributed", "imageio_ffmpeg", "pyqtgraph", "pympi", "statsmodels", "dtaidistance",
            "numba", "jsonschema"]


def _imported_by_the_code(name: str) -> bool:
    pattern = re.compile(rf"^\s*(from|import)\s+{name}\b", re.M)
    return any(pattern.search(p.read_text(errors="replace"))
               for folder in ("core", "app") for p in (ROOT / folder).rglob("*.py"))


#: libraries stripped of their symbol tables (VTK's: -25%); the auditwheel-repaired ones
#: (numpy.libs, scipy.libs, ...) break when stripped and are left alone
STRIP = ("/vtkmodules/", "/llvmlite/")


def stripped(binaries, folder: Path):
    """``binaries`` (PyInstaller TOC) with the STRIP libraries replaced by stripped copies."""
    strip, out = shutil.which("strip"), []
    for dest, src, kind in binaries:
        if strip and any(part in src for part in STRIP):
            target = folder / dest
            target.parent.mkdir(parents=True, exist_ok=True)
            subprocess.run([strip, "--strip-unneeded", "-o", str(target), src], check=True)
            src = str(target)
        out.append((dest, src, kind))
    return out


qt_excludes = [f"PySide6.{m.name}" for m in pkgutil.iter_modules(PySide6.__path__)
               if m.name.startswith("Qt") and m.name not in KEEP_QT]
vtk_excludes = [f"vtkmodules.{m.name}" for m in pkgutil.iter_modules(vtkmodules.__path__)
                if m.name.startswith("vtk") and not m.name.startswith(KEEP_VTK)]
optional_excludes = [n for n in OPTIONAL if not _imported_by_the_code(n)]

a = Analysis(
    [str(ROOT / "packaging" / "frozen_main.py")],
    pathex=[str(ROOT)],
    binaries=[],
    # the bundled resources, the guide, and the data files inside the packages (schemas, conventions)
    datas=[(str(ROOT / "resources"), "resources"), (str(ROOT / "docs" / "guide"), "resources/guide")]
    + collect_data_files("core") + collect_data_files("app"),
    hiddenimports=collect_submodules("core") + collect_submodules("app") + ["PySide6.QtSvg"],
    excludes=TOOLS + qt_excludes + vtk_excludes + optional_excludes,
    noarchive=False,
)
pyz = PYZ(a.pure)
exe = EXE(pyz, a.scripts, [], exclude_binaries=True, name="signretarget", console=True)
coll = COLLECT(exe, stripped(a.binaries, Path(workpath) / "stripped"), a.datas, name="SignRetarget")
