"""The window warns about an implausible BVH file: a banner above the panes lists what the
plausibility checks found (issue 22); a good file or a word hides it again."""

import numpy as np
import pytest

from core.formats.bvh import reader as B
from core.model.characters import get_character
from skeleton_generator import SPECS, build

pytestmark = pytest.mark.gui
SPEC = {s.name: s for s in SPECS}


def _file(path, lib, jumps):
    c = lib.load("NOSE")
    bvh, _, _ = build(SPEC["vrm"], get_character("Joe"), c.dof[:16])
    if jumps:
        bvh.frames[3:8, 0] += np.array([1, -1, 1, -1, 1]) * 146000.0
    B.write_bvh(path, bvh, digits=10)
    return path


def test_the_banner_shows_the_warnings_of_an_implausible_file(make_window, open_file, qtbot,
                                                             small_library, lib, tmp_path):
    w = make_window()
    w.set_library(small_library)
    banner = w.plausibility_banner
    assert banner.isHidden()
    open_file(w, _file(tmp_path / "jumps.bvh", lib, True))
    qtbot.waitUntil(lambda: banner.isVisible(), timeout=20000)
    assert "jumps.bvh" in banner.text() and "jump" in banner.text()
    assert "clean --despike" in banner.toolTip()
    open_file(w, _file(tmp_path / "good.bvh", lib, False))
    qtbot.waitUntil(lambda: banner.isHidden(), timeout=20000)
    assert banner.warnings == []
