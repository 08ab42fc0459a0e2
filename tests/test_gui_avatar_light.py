"""The lighter mesh a large avatar is drawn with while playing (app/skinned_actor.py): the
full mesh paused, stepped and picked, the light one (a decimated copy on a subset of the
full vertices, skinned the same way) while playing; small avatars keep one mesh."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

pv = pytest.importorskip("pyvista")

from avatar_generator import PARENT, make_avatar  # noqa: E402

from core import formats  # noqa: E402
from core.model.characters import get_character  # noqa: E402
from core.model.kinematics import forward  # noqa: E402
from core.retarget import RetargetSettings, retarget  # noqa: E402

WORD = Path(__file__).resolve().parents[1] / "resources" / "library" / "cheek.sgclip"
BOUND = 0.002            # metres: the light mesh's largest distance from the full skinned surface


@pytest.fixture(scope="module")
def avatars(tmp_path_factory):
    """The benchmark's 30,720-triangle Lisa (detail 8), the same with a texture, and with
    weights blended towards the parent joint within 8 cm of each joint (a bending skin)."""
    d = tmp_path_factory.mktemp("light")
    plain = make_avatar(d / "lisa8.vrm", "Lisa", "vrm1", detail=8)
    textured = make_avatar(d / "lisa8t.vrm", "Lisa", "vrm1", detail=8, texture=True)
    blended = _blend_weights(plain, d / "lisa8b.vrm", 0.08)
    # blended, and bound in another pose than its rest (spine and right forearm turned): each
    # influence has its own rest position (core.model.skinning)
    bound = _blend_weights(make_avatar(d / "lisa8bt.vrm", "Lisa", "vrm1", detail=8,
                                       bind_turn={"vl1": 20.0, "r_elbow": 30.0}),
                           d / "lisa8bound.vrm", 0.08)
    return {"plain": plain, "textured": textured, "blended": blended, "bound": bound}


def _blend_weights(src, dst, reach):
    """``src`` with each vertex's weight shared with its joint's parent near the joint
    (half at the joint, none ``reach`` metres away)."""
    import pygltflib
    g = pygltflib.GLTF2().load_binary(str(src))
    blob = bytearray(g.binary_blob())
    prim = g.meshes[0].primitives[0]

    def view(acc, dtype, n):
        a = g.accessors[acc]
        off = g.bufferViews[a.bufferView].byteOffset + (a.byteOffset or 0)
        return np.frombuffer(blob, dtype, a.count * n, off).reshape(-1, n).copy(), off
    V, _ = view(prim.attributes.POSITION, np.float32, 3)
    J, jo = view(prim.attributes.JOINTS_0, np.uint16, 4)
    W, wo = view(prim.attributes.WEIGHTS_0, np.float32, 4)
    P = get_character("Lisa").rest_joint_positions()      # the vrm1 variant's file axes are ours
    own = J[:, 0].astype(int)
    par = np.array(PARENT)[own]
    w1 = np.where(par >= 0, 0.5 * np.clip(1 - np.linalg.norm(V - P[own], axis=1) / reach, 0, 1), 0)
    J[:, 1] = np.maximum(par, 0)
    W[:, 0], W[:, 1] = 1 - w1, w1
    blob[jo:jo + J.nbytes] = J.tobytes()
    blob[wo:wo + W.nbytes] = W.astype(np.float32).tobytes()
    g.set_binary_blob(bytes(blob))
    g.save_binary(str(dst))
    return dst


def _word_pose(target):
    clip = formats.load_motion(WORD).clip
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    return forward(target, res.clip.dof), res.clip.n_frames


def _visible(actors):
    return [bool(a.GetVisibility()) for a in actors]


def test_set_detailed_swaps_the_full_and_the_light_actors(avatars):
    from app.character_actor import CharacterActor
    from app.skinned_actor import LIGHT_ABOVE, AvatarBody
    target = get_character(str(avatars["plain"]))
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, target, 0)
        body = actor.body
        assert isinstance(body, AvatarBody) and body.light is not None
        n_full, n_light = body.mesh.n_cells, body.light.n_triangles
        assert n_full == 30720 > LIGHT_ABOVE and n_light <= 0.34 * n_full, (n_full, n_light)
        full, light = body.part_actors, body.light.part_actors
        assert actor.actors == full + light
        assert all(plotter.renderer.HasViewProp(a) for a in actor.actors)
        assert _visible(full) == [True] and _visible(light) == [False]
        actor.set_detailed(False)
        assert _visible(full) == [False] and _visible(light) == [True]
        assert body.drawn_actors == light and body.actor is full[0]     # picking: the full mesh
        actor.set_detailed(True)
        assert _visible(full) == [True] and _visible(light) == [False]
        # hidden stays hidden across a swap; shown again, only the mesh drawn now
        actor.set_detailed(False)
        actor.set_body_visible(False)
        assert not any(_visible(actor.actors))
        actor.set_detailed(True)
        assert not any(_visible(actor.actors))
        actor.set_body_visible(True)
        assert _visible(full) == [True] and _visible(light) == [False]
    finally:
        plotter.close()


def test_pausing_shows_the_full_mesh_at_the_current_frame(avatars):
    """While playing only the light mesh is skinned; set_detailed(True) (a pause) skins the
    full one at the last frame at once."""
    from app.character_actor import CharacterActor
    target = get_character(str(avatars["plain"]))
    pose, n = _word_pose(target)
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, target, 0)
        body = actor.body
        actor.set_pose(pose.rotations[0], pose.positions[0], pose.points[0])
        first = np.array(body._xyz)
        actor.set_detailed(False)
        light_first = np.array(body.light._xyz)
        np.testing.assert_allclose(light_first, first[body.light.ids], atol=1e-9)
        for f in (n // 3, n // 2):
            actor.set_pose(pose.rotations[f], pose.positions[f], pose.points[f])
            plotter.render()
        assert np.array_equal(body._xyz, first)                 # the hidden full mesh: not posed
        assert np.abs(body.light._xyz - light_first).max() > 0.01  # the light one moved
        actor.set_detailed(True)
        f = n // 2
        want = body.skinner.pose(body.joint_deltas(pose.rotations[f], pose.positions[f] - actor.offset))
        np.testing.assert_allclose(body._xyz, want, atol=1e-9)
        assert np.abs(body._xyz - first).max() > 0.01
        plotter.render()
    finally:
        plotter.close()


def test_a_small_avatar_keeps_one_mesh(tmp_path):
    from app.character_actor import CharacterActor
    p = make_avatar(tmp_path / "a.vrm", "Lisa", "vrm1")
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, get_character(str(p)), 0)
        body = actor.body
        assert body.mesh.n_cells < 12000 and body.light is None
        assert actor.actors == [body.actor]
        actor.set_detailed(False)
        assert _visible(actor.actors) == [True] and body.drawn_actors == [body.actor]
        target = actor.character
        pose, n = _word_pose(target)
        before = np.array(body._xyz)
        actor.set_pose(pose.rotations[n // 2], pose.positions[n // 2], pose.points[n // 2])
        assert np.abs(body._xyz - before).max() > 0.01              # playing, the one mesh moves
    finally:
        plotter.close()


def _largest_distance(a_pts, b_pts, b_faces) -> float:
    """Largest distance of the points ``a_pts`` from the triangle surface (b_pts, b_faces)."""
    surface = pv.PolyData(np.array(b_pts), b_faces)
    d = pv.PolyData(np.array(a_pts)).compute_implicit_distance(surface)["implicit_distance"]
    return float(np.abs(d).max())


@pytest.mark.parametrize("which", ["plain", "blended", "bound"])
def test_the_light_mesh_follows_the_full_one(avatars, which):
    """Over the word's frames the light skinned mesh stays within BOUND of the full skinned
    surface, both ways: its vertices (full vertices, skinned with the same weights) on the
    full surface, and every full vertex near the light surface."""
    from app.skinned_actor import AvatarBody
    p = avatars[which]
    target = get_character(str(p))
    pose, n = _word_pose(target)
    body = AvatarBody(target, str(p))
    light = body.light
    assert light is not None and light.n_triangles <= 0.4 * body.mesh.n_cells
    worst = 0.0
    for f in np.linspace(0, n - 1, 6).astype(int):
        body.pose(pose.rotations[f], pose.positions[f])            # full: detailed
        full = np.array(body._xyz)
        body.set_detailed(False)
        body.pose(pose.rotations[f], pose.positions[f])
        lv = np.array(light._xyz)
        body.set_detailed(True)
        assert np.abs(lv - full[light.ids]).max() < 1e-9
        worst = max(worst, _largest_distance(full, lv, light.mesh.faces),
                    _largest_distance(lv, full, body.mesh.faces))
    print(f"{which}: {body.mesh.n_cells} -> {light.n_triangles} triangles, "
          f"{light.pinned} kept whole, largest distance {worst * 1000:.2f} mm")
    assert worst < BOUND


def test_the_texture_is_drawn_while_playing(avatars):
    """The light mesh carries the texture coordinates and the texture: from the front its
    head shows the image's top colour, its chest the bottom one, as the full mesh does."""
    from avatar_generator import TEXTURE_BOTTOM, TEXTURE_TOP
    from test_gui_avatar import _front_render
    from app.skinned_actor import AvatarBody
    p = avatars["textured"]
    body = AvatarBody(get_character(str(p)), str(p))
    body.set_detailed(False)
    assert all(a.GetTexture() is not None for a in body.drawn_actors)
    assert body.light.mesh.GetPointData().GetTCoords() is not None
    assert _visible(body.part_actors) == [False]
    V = np.asarray(body.light.mesh.points)
    root = body.rest[body.hips]

    def hue(c):
        return c / max(c.sum(), 1.0)
    img, pixel, plotter = _front_render(body)
    try:
        for part, p3, want in (("head", [0.0, V[:, 1].max() - 0.1, 0.0], TEXTURE_TOP),
                               ("chest", [0.0, root[1] + 0.3, 0.0], TEXTURE_BOTTOM)):
            r, c = pixel(np.array(p3))
            got = img[r - 2:r + 3, c - 2:c + 3].reshape(-1, 3).mean(axis=0)
            assert np.abs(hue(got) - hue(np.array(want, float))).max() < 0.08, (part, got)
    finally:
        plotter.close()


def test_the_window_plays_the_light_mesh_and_pauses_on_the_full_one(make_window, qtbot, avatars):
    """In the window: the timeline playing draws the light mesh in both avatar panes; the
    pause draws the full one at the frame shown."""
    from app.skinned_actor import AvatarBody
    spec = str(avatars["plain"])
    w = make_window()
    w.set_clip(formats.load_motion(WORD).clip)
    w.set_target(spec)
    qtbot.waitUntil(lambda: w.target_picker.current_spec() == spec and not w.runner.running,
                    timeout=60000)
    bodies = [w.viewport.actors[r].body for r in ("direct", "retargeted")]
    assert all(isinstance(b, AvatarBody) and b.light is not None for b in bodies)
    w.timeline.play()
    qtbot.waitUntil(lambda: w.timeline.frame >= 3, timeout=20000)
    assert w.viewport.playing
    for b in bodies:
        assert _visible(b.light.part_actors) == [True] and _visible(b.part_actors) == [False]
    w.timeline.pause()
    qtbot.waitUntil(lambda: not w.viewport.playing, timeout=5000)
    f = w.timeline.frame
    actor = w.viewport.actors["retargeted"]
    body = actor.body
    assert _visible(body.part_actors) == [True] and _visible(body.light.part_actors) == [False]
    pose = w.viewport.poses["retargeted"]
    want = body.skinner.pose(body.joint_deltas(pose.rotations[f], pose.positions[f] - actor.offset))
    np.testing.assert_allclose(body._xyz, want, atol=1e-6)


def test_choosing_a_large_avatar_prepares_its_meshes_off_the_gui_thread(make_window, qtbot, tmp_path):
    """Choosing a 30,720-triangle avatar as the target: its mesh preparation and light mesh
    (reading, skin, order, textures, decimation) run in the target's loading worker, once
    for both panes; the GUI thread only makes the VTK meshes and actors.  The longest
    stall of the GUI thread meanwhile (a 5 ms heartbeat, :mod:`tools.bench_playback`) is
    compared with the preparation of another avatar of that size (Susan: its own light
    mesh) done on the GUI thread in the same test (what the window did before): well
    under half of it."""
    import threading
    import time
    from app.skinned_actor import AvatarBody, AvatarPrep
    from tools.bench_playback import Heartbeat
    p = make_avatar(tmp_path / "chosen.vrm", "Lisa", "vrm1", detail=8)
    q = make_avatar(tmp_path / "peer.vrm", "Susan", "vrm1", detail=8)   # its own light mesh
    t0 = time.perf_counter()
    AvatarPrep(get_character(str(q)), str(q))                      # the peer, on this thread
    peer_ms = (time.perf_counter() - t0) * 1000.0
    w = make_window()
    beat = Heartbeat()
    beat.start()
    w.target_picker.targetChosen.emit(str(p))
    qtbot.waitUntil(lambda: w.target_picker.current_spec() == str(p), timeout=60000)
    qtbot.wait(300)                                                # the renders that follow
    beat.stop()
    bodies = [w.viewport.actors[r].body for r in ("direct", "retargeted")]
    assert all(isinstance(b, AvatarBody) and b.light is not None for b in bodies)
    assert bodies[0].mesh.n_cells == 30720 and bodies[0].prep is bodies[1].prep
    prep = bodies[0].prep
    assert prep.thread != threading.main_thread().ident            # made in the loading worker
    assert bodies[0].light.skinner is prep.light_skinner
    # the colours stay each pane's own (pose picking tints one pane's mesh in place)
    first = np.asarray(bodies[1].mesh.point_data["rgb"]).copy()
    bodies[0].mesh.point_data["rgb"][:10] = (255, 0, 0)
    assert np.array_equal(np.asarray(bodies[1].mesh.point_data["rgb"]), first)
    assert np.array_equal(prep.rgb[:10], first[:10])
    # the GUI side of a pane: a small part of the preparation it no longer does
    assert max(b.build_seconds for b in bodies) < 0.5 * prep.seconds, \
        ([b.build_seconds for b in bodies], prep.seconds)
    assert beat.ticks > 0 and beat.worst < 0.5 * peer_ms, (beat.worst, peer_ms)


def test_a_later_avatar_choice_wins_over_one_still_preparing(make_window, qtbot, tmp_path):
    """A large avatar chosen, then at once a small one: the small one is the target in both
    panes; the large one's load, ending later, is dropped."""
    from app.skinned_actor import AvatarBody
    big = make_avatar(tmp_path / "big.vrm", "Lisa", "vrm1", detail=8)
    small = make_avatar(tmp_path / "small.vrm", "Lisa", "vrm1", detail=4)
    w = make_window()
    w.target_picker.targetChosen.emit(str(big))
    worker = w._loading_target
    ended = []
    worker.finished.connect(lambda: ended.append(True))
    w.target_picker.targetChosen.emit(str(small))                  # the later choice
    qtbot.waitUntil(lambda: bool(ended) and w.target_picker.current_spec() == str(small),
                    timeout=60000)
    qtbot.wait(50)                                                 # the dropped result delivered
    assert w.target_picker.current_spec() == str(small) and w.target.name == "small"
    for r in ("direct", "retargeted"):
        body = w.viewport.actors[r].body
        assert isinstance(body, AvatarBody) and body.mesh.n_cells == 7680 and body.light is None
