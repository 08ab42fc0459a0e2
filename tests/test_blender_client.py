"""Blender as a real client of what we write on a user's rig (issue 22): every rig output
is imported by Blender's own BVH importer (``blender -b --python tests/blender_stand.py``)
and stands on the ground: the lowest foot/toe point of every frame within 3 cm of the
floor, the hips at the rig's own height within 2 cm.  A displacement rig (its height in
OFFSET) is written its own way, which Blender shows too low, not judged, and with
``--root-convention absolute``, judged.  Synthetic layouts always; every real
rig when the real data is there (``SIGNRETARGET_REAL_DATA``).  Slow (Blender starts once,
about 10-40 s); skipped without /usr/bin/blender."""

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import real_data_dir
from core.errors import FormatError
from core.formats.bvh import reader as B
from core.formats.bvh.plausibility import check_file
from core.skeletons.model import import_skeleton
from core.skeletons.rig import root_convention
from blender.runner import needs_blender, run_blender
from test_bvh_semantics import _synthetic_rigs, _write_on
from test_bvh_semantics import src  # noqa: F401 -- the fixture: the same clip on every rig

SCRIPT = Path(__file__).with_name("blender_stand.py")
pytestmark = [pytest.mark.slow, needs_blender]


def _axes(sk):
    up = sk.axes.up.replace("+", "")
    forward = {"Y": "-Z", "-Y": "Z", "Z": "Y", "-Z": "-Y", "X": "-Z", "-X": "Z"}[up]
    return up, forward


def blender_measure(jobs, tmp_path) -> list:
    """Blender's reading of each job (see tests/blender_stand.py)."""
    jp, op = tmp_path / "jobs.json", tmp_path / "blender_out.json"
    jp.write_text(json.dumps(jobs))
    return run_blender(SCRIPT, [jp, op], op)


def _job(out, rig, conv=None):
    b = B.read_bvh(rig)
    sk = import_skeleton(b)
    up, fwd = _axes(sk)
    conv = conv or root_convention(b, sk)
    no_tail = [j.name for j in b.joints if j.end_site is not None and not np.any(j.end_site)]
    return ({"path": str(out), "scale": sk.scale, "up": up, "forward": fwd,
             "hips": b.names[sk.idx["HumanoidRoot"]], "no_tail": no_tail}, conv)


def _rigs(tmp_path):
    rigs = {name: p for name, (p, _) in _synthetic_rigs(tmp_path).items()}
    d = real_data_dir()
    for p in sorted((d / "real_bvh").glob("*/*.bvh")) if d else []:
        try:
            import_skeleton(B.read_bvh(p))
        except FormatError:
            continue
        rigs[f"{p.parent.name}/{p.name}"] = p
    return rigs


def test_every_rig_output_stands_on_the_ground_in_blender(src, tmp_path):
    jobs, convs, names, paths = [], [], [], []
    rigs = _rigs(tmp_path)
    for name, rig in rigs.items():
        out, _ = _write_on(rig, src, tmp_path / name.replace("/", "_"))
        job, conv = _job(out, rig)
        jobs.append(job)
        convs.append(conv)
        names.append(name)
        paths.append(rig)
        if conv["convention"] == "displacement":    # and written so that Blender sees it stand
            out, chosen = _write_on(rig, src, tmp_path / name.replace("/", "_"), "absolute")
            job, conv = _job(out, rig, chosen)
            jobs.append(job)
            convs.append(conv)
            names.append(f"{name} --root-convention absolute")
            paths.append(rig)
    assert any(n.endswith("absolute") for n in names)     # the displacement rig is judged
    got = blender_measure(jobs, tmp_path)
    lines, bad = [], []
    for name, rig, conv, g in zip(names, paths, convs, got):
        assert "error" not in g, (name, g.get("error"))
        low, hips = np.array(g["lowest"]), np.array(g["hips"])
        err = hips[0] - conv["hips_height_m"]
        lines.append(f"{name}: {conv['convention']}, hips {hips[0]:.3f} m (rig {conv['hips_height_m']:.3f}, "
                     f"error {err * 100:+.1f} cm), lowest point {low.min() * 100:+.1f}..{low.max() * 100:+.1f} cm")
        if conv["convention"] == "displacement":
            continue      # written as the rig keeps it: Blender replaces, the rig's tool adds
        if "upright" in {f.check for f in check_file(rig)}:
            lines[-1] += " [rig read lying: issue 22 item 1, not judged]"
            continue
        if abs(err) > 0.02 or np.abs(low).max() > 0.03:
            bad.append(lines[-1])
    print("\n".join(lines))
    assert not bad, "\n".join(bad)
