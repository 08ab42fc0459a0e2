"""The title of a viewport pane, and the room the camera framing leaves for it.

A title (:class:`PaneTitle`) is a VTK text actor centred at the top of its pane, at a
fixed size in logical pixels (:data:`FONT_PX`; VTK scales text by the render window's
DPI, so at ``QT_SCALE_FACTOR=2`` it is drawn with twice the device pixels and looks the
same); a title too long for its pane is drawn smaller, then cut short.
pyvista's ``upper_edge`` annotation grew with the pane's area in device pixels and
with the DPI, and at scale 2 (or in the small panes at 1280x720) it covered the heads.
The preset framings keep the characters' heads below the title's band:
:func:`least_half_height` gives the half height of the view (metres) that does so.
"""

from __future__ import annotations

from vtkmodules.vtkRenderingCore import vtkTextActor

FONT_PX = 15          # title size, logical pixels (points at VTK's 72 DPI)
MIN_FONT_PX = 10      # a long title shrinks down to this size, then is cut short with "..."
WIDTH = 0.96          # share of the pane's width a title may take
TOP_GAP = 0.012       # gap above the title, share of the pane's height
BAND_PX = 24          # height of the title's band at the top of a pane, logical pixels
#: room the preset regions (``app.viewport.CAMERAS``) leave above the heads, metres:
#: the title's band may cover this much of it
HEADROOM = 0.06


class PaneTitle:
    """The title of one pane: a text actor at the top centre of ``renderer``'s pane.

    ``text`` is the whole title; what is drawn fits the pane's width (shrunk to
    :data:`MIN_FONT_PX`, then cut short).
    """

    def __init__(self, renderer, color):
        self.renderer = renderer
        self.text = ""
        self._fitted = None          # (text, pane size) the drawn title was fitted for
        self.actor = vtkTextActor()
        self.actor.SetInput(" ")
        prop = self.actor.GetTextProperty()
        prop.SetFontSize(FONT_PX)
        prop.SetColor(*color)
        prop.SetJustificationToCentered()
        prop.SetVerticalJustificationToTop()
        coord = self.actor.GetPositionCoordinate()
        coord.SetCoordinateSystemToNormalizedViewport()
        coord.SetValue(0.5, 1.0 - TOP_GAP)
        self.actor.SetPickable(False)
        renderer.AddViewProp(self.actor)

    def set(self, text: str) -> None:
        """Show ``text`` (fitted to the pane)."""
        self.text = text
        self.fit()

    def fit(self) -> None:
        """Draw the title at :data:`FONT_PX`, or smaller, or cut short, to fit the pane
        (call again when the pane's size changes)."""
        size = tuple(self.renderer.GetSize())
        self._fitted = (self.text, size)
        room = WIDTH * size[0]
        prop = self.actor.GetTextProperty()
        prop.SetFontSize(FONT_PX)
        self.actor.SetInput(self.text or " ")
        width = self._width()
        if width <= room or room <= 0:
            return
        prop.SetFontSize(max(MIN_FONT_PX, int(FONT_PX * room / width)))
        width = self._width()
        if width > room:   # still too long at the smallest size: keep what fits, and "..."
            keep = max(int(len(self.text) * room / width) - 3, 1)
            self.actor.SetInput(self.text[:keep].rstrip() + "...")

    def refit(self) -> None:
        """Fit again if the pane's size changed since the last fit (called before each
        render: the render window learns its size after Qt's resize event, so a title
        fitted at the first show was cut short to "Standard:..." for good)."""
        if self._fitted != (self.text, tuple(self.renderer.GetSize())):
            self.fit()

    def _width(self) -> float:
        box = [0.0] * 4
        self.actor.GetBoundingBox(self.renderer, box)
        return box[1] - box[0]


def least_half_height(region_half_height: float, pane_height_px: float) -> float:
    """The least half height (metres) of a view centred on a preset region of half height
    ``region_half_height`` (metres) that keeps the region's top, less :data:`HEADROOM`,
    below the title's band, in a pane ``pane_height_px`` logical pixels high."""
    free = 1.0 - 2.0 * BAND_PX / max(pane_height_px, 4.0 * BAND_PX)
    return (region_half_height - HEADROOM) / free
