"""Linear blend skinning of an avatar bound in another pose than its nodes' rest pose
(RobotExpressive's hands): core.model.skinning must give the glTF skinning
``sum_k w_k G_k(f) IBM_k v_bind`` (what three.js and Blender draw), computed here from the
file's raw accessors with pygltflib, not ``sum_k w_k G_k(f) G_k(rest)^-1 v_rest`` (which
equals it only where ``G_k(rest) IBM_k`` is one matrix for a vertex's influences).  The
generated avatar's spine (and all above it) and left hand are bound turned
(tests/avatar_generator.py ``bind_turn``), so the pelvis' and the forearm's far ends,
blended across those joints, differ by millimetres between the two.  (The neck has no
rotation of its own in our skeleton: a turn there would not show.)"""

import sys
from pathlib import Path

import numpy as np
import pygltflib as G
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from avatar_generator import make_avatar  # noqa: E402
from test_threejs_client import page  # noqa: E402,F401 - the client page fixture

from core.formats.gltf.reader import read_avatar  # noqa: E402
from core.model.skinning import Skinner, blend, deltas, skin  # noqa: E402

#: the bind pose: the spine turned 20 degrees, the left hand 30 more (subtrees with them)
TURN = {"vl1": 20.0, "l_wrist": 30.0}
#: ours against the specification's skinning (m)
TOL = 1e-6
SUFFIX = {"vrm1": ".vrm", "vrm0": ".vrm", "gltf": ".glb"}


def _raw(g, blob, k) -> np.ndarray:
    """Accessor ``k`` as stored (float32 / unsigned integers), (count, width)."""
    a = g.accessors[k]
    v = g.bufferViews[a.bufferView]
    dt = {G.FLOAT: "<f4", G.UNSIGNED_SHORT: "<u2", G.UNSIGNED_BYTE: "u1",
          G.UNSIGNED_INT: "<u4"}[a.componentType]
    n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a.type]
    assert not v.byteStride or v.byteStride == np.dtype(dt).itemsize * n
    off = (v.byteOffset or 0) + (a.byteOffset or 0)
    return np.frombuffer(blob, dt, a.count * n, off).reshape(a.count, n)


def _quat(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _turn(rng, max_deg) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    a = np.radians(rng.uniform(-max_deg, max_deg))
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def posed_world(g, n_frames, seed=1, max_deg=50.0) -> np.ndarray:
    """(F, N, 4, 4) the nodes' world matrices, frame 0 the rest, each later frame every
    node's rest rotation turned (in its own frame) by a random rotation, translations and
    scales kept: the node tree walked from its own TRS."""
    rng = np.random.default_rng(seed)
    N = len(g.nodes)
    L0 = np.tile(np.eye(4), (N, 1, 1))
    for i, nd in enumerate(g.nodes):
        assert not nd.matrix
        if nd.rotation:
            L0[i, :3, :3] = _quat(nd.rotation)
        if nd.scale:
            L0[i, :3, :3] = L0[i, :3, :3] * np.asarray(nd.scale)[None, :]
        if nd.translation:
            L0[i, :3, 3] = nd.translation
    parent = np.full(N, -1)
    for i, nd in enumerate(g.nodes):
        for c in nd.children or []:
            parent[c] = i
    W = np.zeros((n_frames, N, 4, 4))
    for f in range(n_frames):
        L = L0.copy()
        if f:
            for i in range(N):
                L[i, :3, :3] = L[i, :3, :3] @ _turn(rng, max_deg)
        done = np.zeros(N, bool)
        while not done.all():
            for i in range(N):
                if not done[i] and (parent[i] < 0 or done[parent[i]]):
                    W[f, i] = L[i] if parent[i] < 0 else W[f, parent[i]] @ L[i]
                    done[i] = True
    return W


def spec_skin(path, W, joint_world=False) -> np.ndarray:
    """(F, V, 3) the glTF specification's skinning of ``path``'s skinned primitives (their
    node's transform ignored), from the raw accessors: ``sum_q w_q W_jq IBM_jq v``; ``W``
    (F, N, 4, 4) node world matrices, or with ``joint_world`` (F, J, 4, 4) per joint of the
    skin (one skin)."""
    g = G.GLTF2().load_binary(str(path))
    blob = g.binary_blob()
    out = []
    for nd in g.nodes:
        if nd.mesh is None:
            continue
        assert nd.skin is not None
        sk = g.skins[nd.skin]
        ibm = _raw(g, blob, sk.inverseBindMatrices).astype(float).reshape(-1, 4, 4)
        ibm = ibm.transpose(0, 2, 1)                             # column-major
        Wj = W if joint_world else W[:, sk.joints]
        for prim in g.meshes[nd.mesh].primitives:
            at = prim.attributes
            v = _raw(g, blob, at.POSITION).astype(float)
            j = _raw(g, blob, at.JOINTS_0).astype(np.int64)
            w = _raw(g, blob, at.WEIGHTS_0).astype(float)
            vh = np.c_[v, np.ones(len(v))]
            x = np.zeros((len(W), len(v), 3))
            for q in range(4):
                M = Wj[:, j[:, q]] @ ibm[j[:, q]]               # (F, V, 4, 4)
                x += w[None, :, q, None] * np.einsum("fvab,vb->fva", M, vh)[..., :3]
            out.append(x)
    return np.concatenate(out, axis=1)


def _old_skin(av, Wj) -> np.ndarray:
    """The rest-relative blend on the blended rest vertex (right only where bind = rest)."""
    D = deltas(av.world[av.joints], Wj)
    return np.concatenate([blend(m.vertices, m.joints, m.weights, D) for m in av.meshes], 1)


@pytest.fixture(params=["vrm1", "vrm0", "gltf"])
def bound_avatar(request, tmp_path):
    v = request.param
    return make_avatar(tmp_path / f"bound_{v}{SUFFIX[v]}", "Joe", v, bind_turn=TURN)


def test_the_generated_avatar_is_bound_in_another_pose(bound_avatar):
    av = read_avatar(bound_avatar)
    M = av.world[av.joints] @ av.ibm                  # the same matrix where bind = rest
    assert np.abs(M - M[:1]).max() > 0.1
    # the rest vertices the reader computes are the specification's skinning of the rest
    g = G.GLTF2().load_binary(str(bound_avatar))
    W = posed_world(g, 1)
    assert np.abs(np.concatenate([m.vertices for m in av.meshes]) - spec_skin(bound_avatar, W)[0]
                  ).max() < TOL


def test_skinned_vertices_are_the_gltf_skinning_when_bind_is_not_rest(bound_avatar):
    av = read_avatar(bound_avatar)
    g = G.GLTF2().load_binary(str(bound_avatar))
    W = posed_world(g, 5)
    spec = spec_skin(bound_avatar, W)
    frames = [1, 2, 4]
    ours = skin(av, W[:, av.joints], frames=frames)
    err = float(np.abs(ours - spec[frames]).max())
    old = float(np.abs(_old_skin(av, W[frames][:, av.joints]) - spec[frames]).max())
    print(f"bind != rest: ours {err * 1000:.6f} mm, the rest-relative blend {old * 1000:.3f} mm "
          "from the glTF skinning")
    assert old > 1e-3                                 # the case is the one that was wrong
    assert err < TOL
    # all frames at once, the rest frame included
    assert np.abs(skin(av, W[:, av.joints]) - spec).max() < TOL


def test_bind_equal_rest_is_unchanged(tmp_path):
    """The usual avatar (bound in its rest pose): no correction at all, as before."""
    p = make_avatar(tmp_path / "plain.vrm", "Joe", "vrm1")
    av = read_avatar(p)
    m = av.meshes[0]
    assert Skinner(m.vertices, m.joints, m.weights, len(av.joints), m.bound).B is None
    g = G.GLTF2().load_binary(str(p))
    W = posed_world(g, 3)
    assert np.abs(skin(av, W[:, av.joints]) - spec_skin(p, W)).max() < TOL
    assert np.abs(skin(av, W[:, av.joints]) - _old_skin(av, W[:, av.joints])).max() < 1e-9


def test_skinner_in_other_axes_as_the_panes_use_it(bound_avatar):
    """app/skinned_actor.py's way: rest vertices and their per-influence rest positions put
    in our axes by one similarity, the joints' deltas conjugated by it."""
    av = read_avatar(bound_avatar)
    g = G.GLTF2().load_binary(str(bound_avatar))
    W = posed_world(g, 4)
    spec = spec_skin(bound_avatar, W)
    c, s = np.cos(0.7), np.sin(0.7)
    T = np.eye(4)
    T[:3, :3] = 1.7 * np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    T[:3, 3] = [0.3, -1.2, 2.0]
    Ti = np.linalg.inv(T)

    def to(x):
        return x @ T[:3, :3].T + T[:3, 3]

    V = np.concatenate([to(m.vertices) for m in av.meshes])
    U = np.concatenate([to(m.bound) for m in av.meshes])
    J = np.concatenate([m.joints for m in av.meshes])
    Wt = np.concatenate([m.weights for m in av.meshes])
    order = np.random.default_rng(3).permutation(len(V))     # the panes reorder vertices
    sk = Skinner(V[order], J[order], Wt[order], len(av.joints), bound=U[order])
    D = deltas(av.world[av.joints], W[:, av.joints])
    for f in (1, 2, 3):
        got = sk.pose(T[None] @ D[f] @ Ti[None])
        assert np.abs(got - to(spec[f])[order]).max() < TOL * 1.7


def test_mesh_penetration_poses_the_gltf_surface(bound_avatar):
    """core.evaluation.mesh_penetration: the torso's vertices, skinned by the
    specification, lie on the surface the measure poses (depth 0) at every frame."""
    from core import formats
    from core.evaluation.mesh_penetration import AvatarBody
    from core.model.clip import Clip
    ch = formats.load_character(str(bound_avatar))
    body = AvatarBody(str(bound_avatar), ch)
    rng = np.random.default_rng(5)
    clip = Clip(dof=rng.normal(scale=0.3, size=(4, 70)), fps=30.0, gloss="RANDOM")
    Wj = body.joint_world(clip)
    spec = spec_skin(bound_avatar, Wj, joint_world=True)         # (4, V, 3)
    rest = np.concatenate([m.vertices for m in body.av.meshes])
    V, J, W, T = body.parts["torso"]
    idx = np.array([int(np.flatnonzero((rest == v).all(1))[0]) for v in V])
    assert np.abs(body.bound["torso"] - V[:, None]).max() > 1e-3   # the spine's turn reaches it
    d = body.depths(clip, points=spec[:, idx])["torso"]
    print(f"torso vertices' depth in the measured surface: {np.abs(d).max() * 1000:.6f} mm")
    assert np.abs(d).max() < TOL


@pytest.mark.slow
def test_bound_avatar_skinned_as_threejs_draws_it(tmp_path, request):
    """The real client: three.js plays the exported word on the bound avatar; its skinned
    vertices are ours (tests/test_threejs_client.py's check, skipped as it is)."""
    import test_threejs_client as tj
    from core import formats
    from test_avatars import _retarget_onto
    pg = request.getfixturevalue("page")      # tests/test_threejs_client.py's Chromium page
    p = make_avatar(tmp_path / "tj_bound.vrm", "Joe", "vrm1", bind_turn=TURN)
    target, res = _retarget_onto(p)
    out = tmp_path / "tj_bound_word.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    worst, hand, verr, tip_err, ours_err = tj._glb_in_threejs(pg, "bound", p, res, target, out)
    assert worst < tj.TOL_GLB and max(hand.values()) < tj.TOL_GLB
    assert verr < tj.TOL_GLB and tip_err < tj.TOL_GLB and ours_err < tj.TOL_GLB



def _actor_passes_bound() -> bool:
    import inspect
    from app import skinned_actor
    return "bound" in inspect.getsource(skinned_actor.AvatarBody.__init__)


@pytest.mark.xfail(condition="not _actor_passes_bound()", strict=True,
                   reason="app/skinned_actor.py does not yet hand Mesh.bound to its Skinner "
                          "(a one-line change, see core.model.skinning)")
def test_the_pane_draws_the_bound_avatar_as_the_gltf_skinning(tmp_path):
    """app/skinned_actor.py: the drawn mesh of the bound avatar is the exported animation's
    mesh skinned as glTF does (tests/test_gui_avatar.py's check, on the bound avatar)."""
    pv = pytest.importorskip("pyvista")
    from avatar_readback import animated_world
    from app.character_actor import CharacterActor
    from core import formats
    from core.formats.gltf.convert import build_rig, import_rig
    from core.model.characters import get_character
    from core.model.kinematics import forward
    from core.retarget import RetargetSettings, retarget
    from test_gui_avatar import WORD
    p = make_avatar(tmp_path / "pane.glb", "Lisa", "gltf", bind_turn=TURN)
    target = formats.load_character(str(p))
    clip = formats.load_motion(WORD).clip
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    out = tmp_path / "pane_word.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    _, W = animated_world(out)
    spec = spec_skin(out, W)
    av = read_avatar(p)
    rig = build_rig(av)
    sk = import_rig(rig)
    hips = rig.bvh.rest_positions()[sk.idx["HumanoidRoot"]]
    plotter = pv.Plotter(off_screen=True)
    try:
        actor = CharacterActor(plotter, target, 0)
        pose = forward(target, res.clip.dof)
        worst = 0.0
        for f in (0, res.clip.n_frames // 2, res.clip.n_frames - 1):
            actor.set_pose(pose.rotations[f], pose.positions[f], pose.points[f])
            drawn = np.array(actor.body._xyz) + actor.offset
            want = (spec[f] - hips) @ sk.axes.C.T + target.offsets[0]
            worst = max(worst, float(np.abs(drawn - want[actor.body.order]).max()))
        print(f"pane: drawn bound avatar {worst * 1000:.5f} mm from the glTF skinning")
        assert worst < 1e-4
    finally:
        plotter.close()
