"""Every compiled kernel releases the GIL while it runs (``nogil=True``): the window
retargets and opens files in worker threads, and a kernel holding the GIL for a long
clip froze the GUI thread for 1.4-1.7 s (forward kinematics of a 20,000-frame BVH)."""

import importlib

import pytest

pytest.importorskip("numba")
from numba.core.registry import CPUDispatcher  # noqa: E402

MODULES = ["core.retarget.kernel", "core.retarget.kernel_fk", "core.retarget.kernel_body",
           "core.retarget.kernel_finger", "core.evaluation.dtw_kernel", "core.evaluation.kernels"]


@pytest.mark.parametrize("name", MODULES)
def test_every_kernel_of_the_module_releases_the_gil(name):
    module = importlib.import_module(name)
    kernels = {k: v for k, v in vars(module).items()
               if isinstance(v, CPUDispatcher) and v.py_func.__module__ == name}
    assert kernels, f"{name} has no compiled kernels"
    holding = sorted(k for k, v in kernels.items() if not v.targetoptions.get("nogil"))
    assert holding == [], f"{name}: kernels holding the GIL: {holding}"


def test_the_list_names_every_module_with_kernels():
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1] / "core"
    found = sorted(".".join(p.relative_to(root.parent).with_suffix("").parts)
                   for p in root.rglob("*.py") if "\n@njit(" in p.read_text())
    assert found == sorted(MODULES)
