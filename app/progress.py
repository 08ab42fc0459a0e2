"""Progress bars that repaint sparingly.

``QProgressBar.setValue`` repaints at once; with software rendering and a loaded
machine one repaint took 10-20 ms, and a retargeting reports dozens of steps.
:func:`advance` moves a bar only by at least :data:`STEP` (or to its end, or back).
"""

from __future__ import annotations

STEP = 40   # of the bar's range (0..1000 here: 4 %)


def advance(bar, value: int) -> None:
    """Set ``bar`` to ``value`` when it moved by at least :data:`STEP`, went back or is done."""
    value = int(value)
    if value >= bar.maximum() or value < bar.value() or value - bar.value() >= STEP:
        bar.setValue(value)
