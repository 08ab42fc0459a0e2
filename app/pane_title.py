"""The title of a viewport pane, and the room the camera framing leaves for it.

A title is a VTK text actor centred at the top of its pane, at a fixed size in
logical pixels (:data:`FONT_PX`; VTK scales text by the render window's DPI, so at
``QT_SCALE_FACTOR=2`` it is drawn with twice the device pixels and looks the same).
pyvista's ``upper_edge`` annotation grew with the pane's area in device pixels and
with the DPI, and at scale 2 (or in the small panes at 1280x720) it covered the heads.
The preset framings keep the characters' heads below the title's band:
:func:`least_half_height` gives the half height of the view (metres) that does so.
"""

from __future__ import annotations

from vtkmodules.vtkRenderingCore import vtkTextActor

FONT_PX = 15          # title size, logical pixels (points at VTK's 72 DPI)
TOP_GAP = 0.012       # gap above the title, share of the pane's height
BAND_PX = 24          # height of the title's band at the top of a pane, logical pixels
#: room the preset regions (``app.viewport.CAMERAS``) leave above the heads, metres:
#: the title's band may cover this much of it
HEADROOM = 0.06


def make_title(renderer, color) -> vtkTextActor:
    """An empty title at the top centre of ``renderer``'s pane, added to it."""
    actor = vtkTextActor()
    actor.SetInput(" ")
    prop = actor.GetTextProperty()
    prop.SetFontSize(FONT_PX)
    prop.SetColor(*color)
    prop.SetJustificationToCentered()
    prop.SetVerticalJustificationToTop()
    coord = actor.GetPositionCoordinate()
    coord.SetCoordinateSystemToNormalizedViewport()
    coord.SetValue(0.5, 1.0 - TOP_GAP)
    actor.SetPickable(False)
    renderer.AddViewProp(actor)
    return actor


def least_half_height(region_half_height: float, pane_height_px: float) -> float:
    """The least half height (metres) of a view centred on a preset region of half height
    ``region_half_height`` (metres) that keeps the region's top, less :data:`HEADROOM`,
    below the title's band, in a pane ``pane_height_px`` logical pixels high."""
    free = 1.0 - 2.0 * BAND_PX / max(pane_height_px, 4.0 * BAND_PX)
    return (region_half_height - HEADROOM) / free
