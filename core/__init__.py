"""SignRetarget engine: model, kinematics, retargeting, evaluation, capture, IO.

Pure numpy/scipy/pyserial; never imports Qt, pyvista, vtk or the ``app`` package
(enforced by ``tests/test_architecture.py``).
"""

__version__ = "0.1.0"
