"""convert takes the same --units as info and retarget: a unit name, cmu, or metres per unit."""

import numpy as np

from core.cli import main
from core.formats.bvh.reader import read_bvh
from core.model.clip import load_clip
from core.io.resources import library_dir


def test_convert_writes_and_reads_cmu_and_factors(tmp_path, capsys):
    src = library_dir() / "eye.sgclip"
    cmu, back = tmp_path / "eye.bvh", tmp_path / "back.sgclip"
    assert main(["convert", str(src), str(cmu), "--units", "cmu"]) == 0
    metres = tmp_path / "m.bvh"
    assert main(["convert", str(src), str(metres), "--units", "m"]) == 0
    a, b = read_bvh(cmu), read_bvh(metres)
    ratio = np.abs(b.joints[1].offset).max() / np.abs(a.joints[1].offset).max()
    assert abs(ratio - 0.0254 / 0.45) < 1e-6            # one CMU unit is 1/0.45 inch
    assert main(["convert", str(cmu), str(back), "--units", str(0.0254 / 0.45)]) == 0
    q0, q1 = load_clip(src).dof, load_clip(back).dof
    assert np.abs(q0 - q1).max() < 1e-4
    capsys.readouterr()
    try:
        main(["convert", str(cmu), str(back), "--units", "furlong"])
    except SystemExit as e:
        assert e.code == 2
    assert "invalid unit value: 'furlong'" in capsys.readouterr().err
