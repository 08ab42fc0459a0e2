"""An avatar drawn skinned in a pane (app/skinned_actor.py): the drawn mesh is the exported
animation's mesh, skinned by linear blend skinning, in our axes."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

pv = pytest.importorskip("pyvista")

from avatar_generator import make_avatar  # noqa: E402
from avatar_readback import animated_world  # noqa: E402

from core import formats  # noqa: E402
from core.formats.gltf.convert import build_rig, import_rig  # noqa: E402
from core.formats.gltf.reader import read_avatar  # noqa: E402
from core.model.characters import get_character  # noqa: E402
from core.model.kinematics import forward  # noqa: E402
from core.model.skinning import skin  # noqa: E402
from core.retarget import RetargetSettings, retarget  # noqa: E402

WORD = Path(__file__).resolve().parents[1] / "resources" / "library" / "cheek.sgclip"


@pytest.mark.parametrize("variant", ["vrm0", "gltf"])
def test_avatar_pane_draws_the_exported_skinned_mesh(tmp_path, variant):
    from app.character_actor import CharacterActor
    from app.skinned_actor import AvatarBody
    p = make_avatar(tmp_path / ("a.vrm" if variant == "vrm0" else "a.glb"), "Lisa", variant)
    target = formats.load_character(str(p))
    clip = formats.load_motion(WORD).clip
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    out = tmp_path / "o.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    _, W = animated_world(out)
    back = read_avatar(out)
    av = read_avatar(p)
    rig = build_rig(av)
    sk = import_rig(rig)
    hips = rig.bvh.rest_positions()[sk.idx["HumanoidRoot"]]
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, target, 0)
        assert isinstance(actor.body, AvatarBody) and actor.actors == [actor.body.actor]
        pose = forward(target, res.clip.dof)
        for f in (0, res.clip.n_frames // 2, res.clip.n_frames - 1):
            actor.set_pose(pose.rotations[f], pose.positions[f], pose.points[f])
            drawn = np.array(actor.body._xyz) + actor.offset
            V = skin(back, W[:, back.joints], frames=[f])[0]
            want = (V - hips) @ sk.axes.C.T + target.offsets[0]
            assert np.abs(drawn - want[actor.body.order]).max() < 1e-4
        plotter.render()
        # pose picking's vertex ranges cover the mesh, one run per project joint
        rng = actor.body.ranges
        assert rng[0][1] == 0 and rng[-1][2] == actor.body.mesh.n_points
        assert all(a[2] == b[1] for a, b in zip(rng, rng[1:]))
    finally:
        plotter.close()


def test_a_capsule_character_is_drawn_as_before(tmp_path):
    from app.character_actor import CharacterActor, SkinnedBody
    plotter = pv.Plotter(off_screen=True)
    try:
        assert isinstance(CharacterActor(plotter, get_character("Lisa"), 0).body, SkinnedBody)
    finally:
        plotter.close()


def test_file_open_avatar_makes_it_the_target_drawn_skinned(make_window, qtbot, tmp_path, monkeypatch):
    from PySide6.QtWidgets import QFileDialog
    from app.skinned_actor import AvatarBody
    p = make_avatar(tmp_path / "me.vrm", "Susan", "vrm1")
    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(lambda *a, **k: (str(p), "")))
    w = make_window()
    w.actions_by_name["open_avatar"].trigger()
    qtbot.waitUntil(lambda: w.target_picker.current_spec() == str(p), timeout=60000)
    for role in ("direct", "retargeted"):
        assert isinstance(w.viewport.actors[role].body, AvatarBody)
    assert w.viewport.actors["retargeted"].character.name == "me"
