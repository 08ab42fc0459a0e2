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


def _front_render(body, size=(300, 450)):
    """``body``'s actors rendered off-screen from the front (+Z, our axes): the image
    (H, W, 3) and a function giving the pixel (row, column) of a drawn point."""
    plotter = pv.Plotter(off_screen=True, window_size=size)
    for a in body.actors:
        plotter.renderer.AddActor(a)
    plotter.view_xy()
    plotter.reset_camera()
    img = plotter.screenshot(None, return_img=True)
    ren = plotter.renderer

    def pixel(p):
        ren.SetWorldPoint(*p, 1.0)
        ren.WorldToDisplay()
        x, y, _ = ren.GetDisplayPoint()
        return int(round(size[1] - 1 - y)), int(round(x))
    return img, pixel, plotter


def test_a_textured_avatar_draws_its_base_colour_texture(tmp_path):
    """The texture's colours are drawn where its coordinates put them (top half of the
    image on the head, bottom half on the body: v is flipped the glTF way), not the base
    colour factor; without the texture the same pixels are the base colour."""
    from avatar_generator import TEXTURE_BOTTOM, TEXTURE_TOP
    from app.skinned_actor import AvatarBody
    plain = make_avatar(tmp_path / "plain.vrm", "Lisa", "vrm1")
    textured = make_avatar(tmp_path / "tex.vrm", "Lisa", "vrm1", texture=True)
    m = read_avatar(textured).meshes[0]
    assert m.texture == 0 and m.image[:4] == b"\x89PNG" and m.uv.shape == (len(m.vertices), 2)
    colours = {}
    for name, path in (("plain", plain), ("textured", textured)):
        body = AvatarBody(get_character(str(path)), str(path))
        assert body.textured == (name == "textured")
        if name == "textured":
            assert body.actor.GetTexture() is not None
            assert body.mesh.GetPointData().GetTCoords() is not None
        img, pixel, plotter = _front_render(body)
        try:
            # points on the mid-line (our axes: Y up, +Z front); from the front, the pixel
            # of each shows the surface in front of it: the head, and the chest
            V = np.asarray(body.mesh.points)
            root = body.rest[body.hips]
            head = np.array([0.0, V[:, 1].max() - 0.1, 0.0])
            chest = np.array([0.0, root[1] + 0.3, 0.0])
            got = {}
            for part, p in (("head", head), ("chest", chest)):
                r, c = pixel(p)
                got[part] = img[r - 2:r + 3, c - 2:c + 3].reshape(-1, 3).mean(axis=0)
            colours[name] = got
        finally:
            plotter.close()
    top, bottom = np.array(TEXTURE_TOP, float), np.array(TEXTURE_BOTTOM, float)

    def hue(c):
        return c / max(c.sum(), 1.0)
    tex = colours["textured"]
    # lit (a headlight), so compare the colour's proportions, not its brightness
    assert np.abs(hue(tex["head"]) - hue(top)).max() < 0.08, tex
    assert np.abs(hue(tex["chest"]) - hue(bottom)).max() < 0.08, tex
    base = hue(np.array([0.9, 0.7, 0.6]))                 # the plain avatar's base colour factor
    for part in ("head", "chest"):
        assert np.abs(hue(colours["plain"][part]) - base).max() < 0.05, colours["plain"]
        assert np.abs(hue(tex[part]) - base).max() > 0.2


def test_posing_updates_the_mapper_input_in_place(tmp_path):
    """A frame moves the points in the one VTK array the mapper draws (no new polydata,
    points, array, colours or texture coordinates), and marks it modified."""
    from app.character_actor import CharacterActor
    p = make_avatar(tmp_path / "a.vrm", "Lisa", "vrm1", texture=True)
    target = get_character(str(p))
    clip = formats.load_motion(WORD).clip
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    pose = forward(target, res.clip.dof)
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, target, 0)
        body = actor.body
        mapper = body.actor.GetMapper()

        def ids():
            poly = mapper.GetInput()
            pd = poly.GetPointData()
            return (poly.GetAddressAsString("vtkObject"),
                    poly.GetPoints().GetAddressAsString("vtkObject"),
                    poly.GetPoints().GetData().GetAddressAsString("vtkObject"),
                    pd.GetArray("rgb").GetAddressAsString("vtkObject"),
                    pd.GetTCoords().GetAddressAsString("vtkObject"),
                    poly.GetPolys().GetAddressAsString("vtkObject"))
        actor.set_pose(pose.rotations[0], pose.positions[0], pose.points[0])
        plotter.render()
        before, first = ids(), np.array(body._xyz)
        t0 = mapper.GetInput().GetPoints().GetMTime()
        polys_t = mapper.GetInput().GetPolys().GetMTime()
        f = res.clip.n_frames // 2
        actor.set_pose(pose.rotations[f], pose.positions[f], pose.points[f])
        plotter.render()
        assert ids() == before
        assert mapper.GetInput().GetPoints().GetMTime() > t0          # the upload is asked for
        assert mapper.GetInput().GetPolys().GetMTime() == polys_t     # the triangles are not
        drawn = np.asarray(mapper.GetInput().GetPoints().GetData())
        assert np.shares_memory(drawn, body._xyz) or np.array_equal(drawn, body._xyz)
        assert np.abs(drawn - first).max() > 0.01                     # it moved
    finally:
        plotter.close()


def test_back_faces_are_culled_unless_the_material_is_double_sided(tmp_path):
    """glTF's rule: a single-sided material's back faces are not drawn (and the closed
    generated avatar looks the same either way); doubleSided keeps them."""
    import pygltflib
    from app.skinned_actor import AvatarBody
    p = make_avatar(tmp_path / "a.vrm", "Lisa", "vrm1")
    body = AvatarBody(get_character(str(p)), str(p))
    assert all(a.GetProperty().GetBackfaceCulling() for a in body.actors)
    img, _, plotter = _front_render(body)
    plotter.close()
    for a in body.actors:
        a.GetProperty().BackfaceCullingOff()
    img2, _, plotter = _front_render(body)
    plotter.close()
    assert (img != 255).any() and np.abs(img.astype(int) - img2).max() <= 8
    g = pygltflib.GLTF2().load_binary(str(p))
    g.materials[0].doubleSided = True
    q = tmp_path / "two.vrm"
    g.save_binary(str(q))
    assert read_avatar(q).meshes[0].double_sided
    body2 = AvatarBody(get_character(str(q)), str(q))
    assert not any(a.GetProperty().GetBackfaceCulling() for a in body2.actors)


def test_real_cesium_man_is_drawn_with_its_texture(tmp_path):
    """CesiumMan (a real glTF sample, white base colour factor times a texture): drawn
    textured, and its drawn colours are the texture's (many hues), not a flat white."""
    import shutil
    from conftest import real_data_dir
    from app.skinned_actor import AvatarBody
    real = real_data_dir()
    src = None if real is None else real / "real_avatars" / "cesium_man" / "CesiumMan.glb"
    if src is None or not src.is_file():
        pytest.skip("real avatar data absent (set SIGNRETARGET_REAL_DATA)")
    shutil.copy(src, tmp_path)
    shutil.copy(Path(__file__).parent / "data" / "real_avatars" / "cesium_man" / "CesiumMan.mapping.json",
                tmp_path)
    p = tmp_path / "CesiumMan.glb"
    body = AvatarBody(get_character(str(p)), str(p))
    assert body.textured and body.actor.GetTexture() is not None and body.culled
    img, _, plotter = _front_render(body)
    plotter.close()
    drawn = img[(img != 255).any(axis=2)].astype(int)
    assert len(drawn) > 1000
    # the texture's blue and green bands: pixels whose blue or green channel clearly leads
    blue = (drawn[:, 2] > drawn[:, 0] + 40).mean()
    green = (drawn[:, 1] > drawn[:, 0] + 40).mean()
    assert blue > 0.05 and green > 0.05, (blue, green)


def test_wound_outward_tells_an_inside_out_mesh():
    """Culling needs front faces outward: an inside-out part (its triangles reversed) is
    found, whether the part's vertices are welded or not."""
    from avatar_generator import _box, subdivide
    from app.skinned_actor import wound_outward
    parts = []
    for k in range(3):
        v, t = _box(np.array([0.3 * k, 0.0, 0.0]), np.array([0.3 * k, 0.4, 0.1]), 0.1)
        parts.append(subdivide(v, t, 3))                      # not welded: one patch per face
    V = np.concatenate([v for v, _ in parts])
    base = np.cumsum([0] + [len(v) for v, _ in parts])
    T = [t + b for (_, t), b in zip(parts, base)]
    label = np.concatenate([np.full(len(v), k) for k, (v, _) in enumerate(parts)])
    assert wound_outward(V, np.concatenate(T), label)
    T[1] = T[1][:, ::-1]                                      # one part inside out
    assert not wound_outward(V, np.concatenate(T), label)


def test_a_textured_and_an_untextured_part_share_one_skinned_set_of_points(tmp_path):
    """Two primitives, one textured and one with a plain material: one actor each (the
    texture on one only), both drawing the one set of points that a frame moves."""
    import copy
    import pygltflib
    from app.character_actor import CharacterActor
    p = make_avatar(tmp_path / "a.vrm", "Lisa", "vrm1", texture=True)
    g = pygltflib.GLTF2().load_binary(str(p))
    plain = copy.deepcopy(g.meshes[0].primitives[0])
    plain.material = 1
    plain.attributes.TEXCOORD_0 = None
    g.meshes[0].primitives.append(plain)
    g.materials.append(pygltflib.Material(name="plain", pbrMetallicRoughness=pygltflib.PbrMetallicRoughness(
        baseColorFactor=[0.2, 0.8, 0.2, 1.0])))
    q = tmp_path / "two.vrm"
    g.save_binary(str(q))
    target = get_character(str(q))
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, target, 0)
        body = actor.body
        assert len(body.actors) == 2 and len(read_avatar(q).meshes) == 2
        assert [a.GetTexture() is not None for a in body.actors].count(True) == 1
        inputs = [a.GetMapper().GetInput() for a in body.actors]
        assert len({x.GetPoints().GetAddressAsString("vtkObject") for x in inputs}) == 1
        assert sum(x.GetNumberOfCells() for x in inputs) == body.mesh.n_cells
        clip = formats.load_motion(WORD).clip
        res = retarget(clip, get_character(clip.character), target, RetargetSettings())
        pose = forward(target, res.clip.dof)
        t0 = [x.GetMTime() for x in inputs]
        f = res.clip.n_frames // 2
        actor.set_pose(pose.rotations[f], pose.positions[f], pose.points[f])
        assert all(x.GetMTime() > t for x, t in zip(inputs, t0))
        plotter.render()
    finally:
        plotter.close()
