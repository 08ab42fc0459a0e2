"""SignRetarget engine: model, kinematics, retargeting, evaluation, capture, IO.

Pure numpy/scipy/pyserial; never imports Qt, pyvista, vtk or the ``app`` package
(enforced by ``tests/test_architecture.py``).
"""

from .version import __version__  # noqa: F401  (one version: core/version.py)
