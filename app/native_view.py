"""A pyvista plotter in a native-window Qt widget (VTK renders straight into it).

pyvistaqt's ``QtInteractor`` is a ``QOpenGLWidget``: VTK renders into a frame
buffer object that Qt then blits and composes, with the rest of the window, into
the top-level window on every frame.  In software OpenGL (Mesa llvmpipe, Xvfb) that
compositing of the whole 1600x1000 window cost more than the 3D render itself
(21 of 37 ms of CPU per shown frame).  :class:`NativeInteractor` is VTK's own
``QVTKRenderWindowInteractor`` (a plain ``QWidget`` with a native window that the
``vtkRenderWindow`` draws into and swaps itself) combined with pyvista's
``BasePlotter``, so the viewport code keeps pyvista's API (``subplot``,
``add_mesh``, ``renderers``, ``iren``, ``screenshot``).

Qt cannot grab what OpenGL drew into a native child window: :func:`grab_window`
grabs a top-level widget and paints each native viewport's own rendered image over
it (for screenshots of the whole window).
"""

from __future__ import annotations

import contextlib
import os

import numpy as np
from pyvista.plotting import BasePlotter
from pyvista.plotting.render_window_interactor import RenderWindowInteractor
from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QImage, QPainter, QPixmap
from PySide6.QtWidgets import QApplication, QWidget
from vtkmodules.qt import QVTKRenderWindowInteractor as _qvtk
from vtkmodules.vtkRenderingCore import vtkRenderWindow

_QVTK = _qvtk.QVTKRenderWindowInteractor


@contextlib.contextmanager
def _no_base_plotter_init():
    """Qt's cooperative ``__init__`` chain would call ``BasePlotter.__init__`` with no
    arguments from inside ``QWidget.__init__``: make that call a no-op meanwhile."""
    init = BasePlotter.__init__
    BasePlotter.__init__ = lambda *args, **kwargs: None
    try:
        yield
    finally:
        BasePlotter.__init__ = init


def _render_window():
    """A VTK render window for a native Qt window.

    On X11 it is a ``vtkXOpenGLRenderWindow`` drawing through Qt's own X connection:
    VTK's generic factory would first open (and keep until exit) an X connection of
    its own to probe the display, which fails the process with an X I/O error when
    the X server goes first (as a test run's Xvfb does).
    """
    app = QApplication.instance()
    if app.platformName() != "xcb":
        return vtkRenderWindow()
    from vtkmodules.vtkRenderingOpenGL2 import vtkXOpenGLRenderWindow
    rw = vtkXOpenGLRenderWindow()
    rw.SetDisplayId(f"_{int(app.nativeInterface().display()):x}_p_void")
    return rw


class NativeInteractor(_QVTK, BasePlotter):
    """A pyvista plotter drawn by VTK into a native child window.

    Parameters
    ----------
    parent : QWidget
    multi_samples : int
        OpenGL multisampling (1: none; the cheapest in software OpenGL).
    **kwargs
        Passed to :class:`pyvista.plotting.BasePlotter` (``shape``, ``border``,
        ``lighting``, ...).

    Rendering is synchronous on the GUI thread (:meth:`render`); a Qt paint (expose,
    resize) renders too.
    """

    def __init__(self, parent: QWidget | None = None, multi_samples: int = 1, **kwargs):
        QApplication.setAttribute(Qt.AA_DontCreateNativeWidgetSiblings)
        rw = _render_window()
        with _no_base_plotter_init():
            _QVTK.__init__(self, parent=parent, rw=rw)
        BasePlotter.__init__(self, **kwargs)
        self.interactor = self
        iren = self._Iren
        if BasePlotter.render_window.fset is not None:   # pyvista >= 0.50
            self.render_window = rw
        else:
            self.ren_win = rw
        rw.SetMultiSamples(int(multi_samples))
        for renderer in self.renderers:
            rw.AddRenderer(renderer)
        self._off_screen = False
        self.iren = RenderWindowInteractor(self, interactor=iren)
        self.iren.interactor.RemoveObservers("MouseMoveEvent")
        self.iren.initialize()
        self.enable_trackball_style()
        self._observers = {}
        self.iren.add_observer("KeyPressEvent", self.key_press_event)
        self.reset_key_events()
        self._first_time = False      # BasePlotter: this plotter renders (no show() call)
        self._closed = False

    def render(self) -> None:
        """Render the scene now (VTK draws into the native window and swaps)."""
        if self._closed or self.render_window is None:
            return
        self._rendered = True
        BasePlotter.render(self)

    def paintEvent(self, ev):
        if not self._closed:
            super().paintEvent(ev)

    def resizeEvent(self, ev):
        if not self._closed:
            super().resizeEvent(ev)

    def close(self) -> None:
        """Release the render window (pyvista's ``close``) and the widget."""
        if self._closed:
            return
        self._closed = True
        BasePlotter.close(self)     # finalizes the render window
        # delete the render window now, while the X server is surely there (not when
        # Python exits, which may be after the server has gone)
        self._Iren.SetRenderWindow(None)
        self._RenderWindow = None
        QWidget.close(self)

    def closeEvent(self, ev):
        ev.accept()

    def rendered_image(self) -> np.ndarray:
        """The last frame rendered, RGB (H, W, 3) uint8 in device pixels."""
        return self.screenshot(None, return_img=True)


#: Qt platforms where VTK can draw into a native child window
NATIVE_PLATFORMS = ("xcb", "windows", "cocoa")
#: environment variable: ``qopengl`` uses pyvistaqt's QOpenGLWidget interactor instead
WIDGET_ENV = "SIGNRETARGET_GL_WIDGET"


def make_interactor(parent: QWidget, **kwargs):
    """The plotter widget of a viewport: a :class:`NativeInteractor` where VTK can draw
    into a native window (X11, Windows, macOS), else (Wayland, or ``SIGNRETARGET_GL_WIDGET
    =qopengl``) pyvistaqt's ``QtInteractor``, composed by Qt.  ``kwargs`` as for
    :class:`NativeInteractor`."""
    platform = QApplication.instance().platformName()
    if platform in NATIVE_PLATFORMS and os.environ.get(WIDGET_ENV, "").lower() != "qopengl":
        return NativeInteractor(parent, **kwargs)
    from pyvistaqt import QtInteractor
    return QtInteractor(parent, auto_update=False, **kwargs)


def grab_window(widget: QWidget) -> QPixmap:
    """``widget.grab()`` with every :class:`NativeInteractor` inside it painted from its
    own render (Qt cannot read what OpenGL drew into a native window)."""
    pix = widget.grab()
    painter = QPainter(pix)
    for view in widget.findChildren(NativeInteractor):
        if not view.isVisible() or view._closed:
            continue
        img = np.ascontiguousarray(view.rendered_image())
        q = QImage(img.data, img.shape[1], img.shape[0], img.strides[0], QImage.Format_RGB888)
        q.setDevicePixelRatio(pix.devicePixelRatio())
        painter.drawImage(view.mapTo(widget, QPoint(0, 0)), q)
    painter.end()
    return pix


__all__ = ["NativeInteractor", "grab_window", "make_interactor"]
