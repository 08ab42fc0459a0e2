"""Live capture in the GUI: a dockable capture panel with one QThread per device.

:class:`CapturePanel` is self-contained: it owns the devices (or the demo
emulators), shows their statistics and connection events, records takes and
emits live poses (``pose`` signal, ~60 Hz, DOF (70,) radians on Joe) for the
viewport and live retargeting.
"""

from .panel import CapturePanel
from .threads import DeviceThread

__all__ = ["CapturePanel", "DeviceThread"]
