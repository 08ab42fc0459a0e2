"""One frame numbering (issue 24.4): what a user types or reads counts frames from 1, as the
timeline; the program's indices count from 0 (core.model.frames)."""

import numpy as np
import pytest

from conftest import sweep_clip
from core.cli import main
from core.editing.filters import Recipe
from core.model.clip import load_clip
from core.model.frames import index, number, parse_range, span_text


def test_numbers_and_indices():
    assert (number(0), index(1), span_text(14, 26)) == (1, 0, "15-27")
    assert parse_range("1:10") == (0, 9)
    assert parse_range("5:-1") == (4, -1)
    assert parse_range("5:-1", 30) == (4, 29)
    assert parse_range("-10:-1", 30) == (20, 29)
    for bad in ("0:9", "3:0", "oops", "1:2:3"):
        with pytest.raises(ValueError):
            parse_range(bad)
    with pytest.raises(ValueError, match="1..30"):
        parse_range("20:31", 30)
    assert Recipe(trim=(4, 9)).steps()[0] == "trim 5:10"


def test_clean_trim_takes_frame_numbers_from_1(tmp_path, capsys):
    clip = sweep_clip(30)
    clip.save(tmp_path / "in.sgclip")
    clip = load_clip(tmp_path / "in.sgclip")
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "a.sgclip"),
                 "--trim", "1:10"]) == 0
    out = load_clip(tmp_path / "a.sgclip")
    assert out.n_frames == 10 and np.allclose(out.dof, clip.dof[:10], atol=1e-6)     # frames 1..10: indices 0..9
    assert "trim 1:10" in capsys.readouterr().out
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "b.sgclip"),
                 "--trim", "21:-1"]) == 0
    assert np.allclose(load_clip(tmp_path / "b.sgclip").dof, clip.dof[20:], atol=1e-6)
    capsys.readouterr()
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "c.sgclip"),
                 "--trim", "0:9"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "from 1" in err and not (tmp_path / "c.sgclip").exists()
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "c.sgclip"),
                 "--trim", "25:31"]) == 2
    assert "1..30" in capsys.readouterr().err
