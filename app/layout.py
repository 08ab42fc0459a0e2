"""Window layout: fit the screen, the default dock arrangement, the View menu's panels.

The window opens within the available geometry of its screen (never larger
than it, at most :data:`DEFAULT_SIZE`), and a saved geometry or dock layout that no
longer fits (another monitor, another scale) is shrunk back onto the screen.  Every
dock -- also those other modules add later -- is listed in *View > Panels*,
and *View > Reset layout* brings all docks back to their default places.

The window stays on a 1280x720 screen with every panel open (issue 24.2): each
dock's content sits in a scroll area (:func:`contain_docks`), so a panel wider or
taller than its share scrolls instead of growing the window (a dock's minimum size
is what Qt grows the window to); after a restored layout and *Reset layout*
:func:`keep_on_screen` brings the window back inside the screen.
"""

from __future__ import annotations

from PySide6.QtCore import QRect, Qt
from PySide6.QtWidgets import QDockWidget, QFrame, QScrollArea

DEFAULT_SIZE = (1500, 900)   # logical pixels, when the screen is larger
SCREEN_SHARE = 0.95          # of the available geometry, when the screen is smaller
LEFT_DOCK_SHARE = 0.22       # of the window width
BOTTOM_DOCK_SHARE = 0.26     # of the window height


def available_geometry(window) -> QRect:
    """The available geometry (logical pixels, without panels and taskbars) of the window's
    screen; a rectangle of :data:`DEFAULT_SIZE` when there is no screen."""
    from PySide6.QtGui import QGuiApplication
    forced = getattr(window, "_layout_screen", None)
    if forced is not None:
        return QRect(forced)
    screen = window.screen() or QGuiApplication.primaryScreen()
    return screen.availableGeometry() if screen is not None else QRect(0, 0, *DEFAULT_SIZE)


def fit_to_screen(window, avail: QRect | None = None, keep_size: bool = False) -> None:
    """Size and place ``window`` inside ``avail`` (default: its screen's available geometry).

    ``keep_size``: keep the current size where it fits (a restored geometry);
    else use :data:`DEFAULT_SIZE`, shrunk to :data:`SCREEN_SHARE` of a smaller screen.
    An ``avail`` given is the window's screen from then on (:func:`keep_on_screen` keeps the
    window inside it: scripts and tests that stand for another screen).
    """
    if avail is not None:
        window._layout_screen = QRect(avail)
    avail = avail or available_geometry(window)
    frame_w = max(window.frameGeometry().width() - window.width(), 0)
    frame_h = max(window.frameGeometry().height() - window.height(), 0)
    max_w, max_h = avail.width() - frame_w, avail.height() - frame_h
    if keep_size:
        w, h = window.width(), window.height()
    else:
        w, h = DEFAULT_SIZE
        if w > max_w or h > max_h:
            w, h = int(avail.width() * SCREEN_SHARE), int(avail.height() * SCREEN_SHARE)
    w, h = min(w, max_w), min(h, max_h)
    window.resize(w, h)
    x = min(max(window.x(), avail.left()), avail.right() - w - frame_w)
    y = min(max(window.y(), avail.top()), avail.bottom() - h - frame_h)
    if not keep_size:
        x = avail.left() + (avail.width() - w - frame_w) // 2
        y = avail.top() + (avail.height() - h - frame_h) // 2
    window.move(max(x, avail.left()), max(y, avail.top()))
    size_docks(window)


def fits(window, avail: QRect | None = None) -> bool:
    """Whether the window's frame lies inside ``avail`` (default: its screen's available
    geometry)."""
    avail = avail or available_geometry(window)
    return avail.contains(window.frameGeometry().adjusted(1, 1, -1, -1))


def keep_on_screen(window, avail: QRect | None = None) -> None:
    """Bring the window back inside the screen when a dock (or a restored layout) made it
    larger than the screen or moved it off: shrunk and moved, the docks given their shares."""
    if window.isFullScreen() or window.isMaximized() or fits(window, avail):
        return
    fit_to_screen(window, avail, keep_size=True)


class DockScroll(QScrollArea):
    """A dock's content in a frameless scroll area: the dock's minimum size is the scroll
    area's (small), not the panel's, so showing the panel never widens the window."""

    def __init__(self, content, dock):
        super().__init__(dock)
        self.setObjectName(dock.objectName() + "Scroll")
        self.setFrameShape(QFrame.NoFrame)
        self.setWidgetResizable(True)
        self.setWidget(content)


def contain_docks(window) -> None:
    """Put every dock's content in a :class:`DockScroll` (once): showing, tabbing or docking
    a panel then never grows the window past the screen."""
    for d in docks(window):
        content = d.widget()
        if content is None or isinstance(content, DockScroll):
            continue
        d.setWidget(DockScroll(content, d))
        d.setProperty("defaultArea", int(window.dockWidgetArea(d).value))   # where it was made


def size_docks(window) -> None:
    """Give the side and bottom docks their default share of the window."""
    left = [d for d in docks(window) if window.dockWidgetArea(d) == Qt.LeftDockWidgetArea and d.isVisible()]
    bottom = [d for d in docks(window) if window.dockWidgetArea(d) == Qt.BottomDockWidgetArea and d.isVisible()]
    if left:
        window.resizeDocks(left[:1], [max(220, int(window.width() * LEFT_DOCK_SHARE))], Qt.Horizontal)
    if bottom:
        window.resizeDocks(bottom[:1], [max(150, int(window.height() * BOTTOM_DOCK_SHARE))], Qt.Vertical)


def docks(window) -> list[QDockWidget]:
    """Every dock of the window, in creation order."""
    return [d for d in window.findChildren(QDockWidget) if d.parent() is window]


def reset_layout(window) -> None:
    """Every dock docked and shown at its default place: library and capture tabbed on
    the left, diagnostics and the editing panels tabbed at the bottom; docks added by other
    modules go back to the area they were made in (tabbed with the others there), and the
    window stays on the screen."""
    contain_docks(window)
    home = {Qt.LeftDockWidgetArea: window.library_dock, Qt.BottomDockWidgetArea: window.diagnostics_dock}
    for d in docks(window):
        d.setFloating(False)
        d.show()
    for area, d in home.items():               # the first of each area, then the others tabbed on it
        window.addDockWidget(area, d)
    for d in docks(window):
        if d in home.values():
            continue
        area = d.property("defaultArea")
        area = Qt.DockWidgetArea(area) if area is not None else window.dockWidgetArea(d)
        window.addDockWidget(area, d)
        first = home.setdefault(area, d)
        if first is not d:
            window.tabifyDockWidget(first, d)
    window.library_dock.raise_()
    window.diagnostics_dock.raise_()
    window.toolbar.show()
    contain_docks(window)
    size_docks(window)
    keep_on_screen(window)


def install_view_menu(window, view_menu) -> None:
    """Add *Panels* (every dock, checkable, rebuilt each time it opens) and *Reset layout*."""
    view_menu.addSeparator()
    panels = view_menu.addMenu("&Panels")
    panels.setObjectName("panelsMenu")

    def fill():
        panels.clear()
        for d in docks(window):
            panels.addAction(d.toggleViewAction())
        panels.addAction(window.toolbar.toggleViewAction())
    panels.aboutToShow.connect(fill)
    fill()
    window.panels_menu = panels
    a = view_menu.addAction("Reset &layout")
    a.setObjectName("action_reset_layout")
    a.setToolTip("Bring every panel back, docked at its default place")
    a.triggered.connect(lambda: reset_layout(window))
    window.actions_by_name["reset_layout"] = a
