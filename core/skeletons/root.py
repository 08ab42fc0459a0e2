"""Moved to :mod:`core.model.root` (root motion is model data).

Kept only for ``core.retarget`` (``carry_root``), which another change of issue 21
restructures; that change imports :mod:`core.model.root` and deletes this module.
"""

from ..model.root import (STILL, apply_root, carry_root, hip_height, root_from_world,  # noqa: F401
                          root_summary, root_transform)
